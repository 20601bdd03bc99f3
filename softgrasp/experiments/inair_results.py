"""Table 3 and the in-air study's summaries, from the rows of ``experiments.inair`` (kept apart
from it, so that how the results are shown never changes the rows' fingerprint)."""

from __future__ import annotations

import math

import numpy as np

from ..configs import CONFIGS
from ..results.stats import wilson
from ..trial.inair import OFFSET_KEYS, STAGES
from .inair import SCENARIOS


def inair_table(rows: list[dict]) -> str:
    """Table 3: per scenario and configuration, the share of trials that reached each stage
    (ours [95% Wilson CI]), the failures by outcome, and the relative pose error before the press
    (RMS of the truth against the intended place; and of the belief against the truth)."""
    head = ["scenario", "config", "n"] + list(STAGES) + ["failures", "relative RMS", "belief RMS"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for scenario in SCENARIOS:
        for config in CONFIGS:
            rs = [r for r in rows if r["experiment"] == scenario and r["config"] == config]
            if not rs:
                continue
            n = len(rs)
            cells = []
            for stage in STAGES:
                k = sum(_reached(r, stage) for r in rs)
                w = wilson(k, n)
                cells.append(f"{100 * w.value:.0f}% [{100 * w.low:.0f}, {100 * w.high:.0f}]")
            fails = {}
            for r in rs:
                if r["outcome"] != "held":
                    fails[r["outcome"]] = fails.get(r["outcome"], 0) + 1
            failures = ", ".join(f"{k} {v}" for k, v in sorted(fails.items())) or "-"
            lines.append(
                f"| {scenario} | {config} | {n} | "
                + " | ".join(cells)
                + f" | {failures} | {_rms(rs, 'relative')} | {_rms(rs, 'belief')} |"
            )
    return "\n".join(lines)


def _reached(row: dict, stage: str) -> bool:
    return bool(row["grasped"]) if stage == "grasped" else bool(row[f"reached_{stage}"])


def _rms(rows: list[dict], kind: str) -> str:
    """'x / y mm, yaw / tilt deg' RMS over the rows that measured it."""
    vals = [
        [r[f"{kind}_{k}"] for k in OFFSET_KEYS]
        for r in rows
        if not any(math.isnan(r[f"{kind}_{k}"]) for k in OFFSET_KEYS)
    ]
    if not vals:
        return "-"
    x, y, yaw, tilt = np.sqrt(np.mean(np.square(vals), axis=0))
    return f"{x:.1f} / {y:.1f} mm, {yaw:.1f} / {tilt:.1f} deg ({len(vals)})"
