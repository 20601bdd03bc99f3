"""Small statistics for success rates."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.stats import norm


@dataclass(frozen=True)
class Rate:
    """k successes out of n trials with a Wilson score interval."""

    k: int
    n: int
    low: float
    high: float

    @property
    def value(self) -> float:
        return self.k / self.n if self.n else float("nan")

    def __str__(self) -> str:
        return f"{100 * self.value:.0f}% [{100 * self.low:.0f}, {100 * self.high:.0f}]"


def wilson(k: int, n: int, confidence: float = 0.95) -> Rate:
    """Wilson score interval for a binomial proportion (Wilson 1927); well-behaved at 0 and n."""
    if not 0 <= k <= n:
        raise ValueError(f"need 0 <= k <= n, got k={k}, n={n}")
    if n == 0:
        return Rate(0, 0, 0.0, 1.0)
    z = norm.ppf(0.5 + confidence / 2)
    p = k / n
    denom = 1 + z**2 / n
    centre = (p + z**2 / (2 * n)) / denom
    half = z * np.sqrt(p * (1 - p) / n + z**2 / (4 * n**2)) / denom
    # Clipped to hold p: at k = n (or 0) rounding leaves centre + half a hair below 1 (above 0).
    low, high = min(max(0.0, centre - half), p), max(min(1.0, centre + half), p)
    return Rate(k, n, float(low), float(high))
