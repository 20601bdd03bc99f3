"""Outcomes of results rows: a row's outcome class, rows by configuration, and grasp and assembly
success with Wilson intervals."""

from __future__ import annotations

from collections.abc import Iterable

from . import paper_numbers as paper
from .stats import Rate, wilson


def outcome_class(row: dict) -> str:
    """'assembly', 'grasp_only' or 'failure', as in the paper's Table 1 and Fig. 5."""
    if row["assembled"]:
        return "assembly"
    return "grasp_only" if row["grasped"] else "failure"


def by_config(rows: Iterable[dict], experiment: str) -> dict[str, list[dict]]:
    """Rows of one experiment grouped by configuration, in the paper's order."""
    out: dict[str, list[dict]] = {c: [] for c in paper.CONFIGS}
    for r in rows:
        if r["experiment"] == experiment:
            out.setdefault(r["config"], []).append(r)
    return out


def rates(rows: list[dict]) -> dict[str, Rate]:
    """Grasp and assembly success (the paper counts an assembly as a grasp too)."""
    n = len(rows)
    return {
        "grasp": wilson(sum(1 for r in rows if r["grasped"]), n),
        "assembly": wilson(sum(1 for r in rows if r["assembled"]), n),
    }
