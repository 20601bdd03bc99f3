"""Summaries of results rows as Markdown: the paper's Tables 1 and 2 with our numbers beside the
paper's, the noise sweep, the paper's orderings and the in-hand motion (outcome classes and rates:
``results.outcomes``)."""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

from ..results import paper_numbers as paper
from ..results.outcomes import by_config, off_by_studs, outcome_class, rates


def _head() -> str:
    """The header of a table with a column per configuration, in the paper's order."""
    return (
        "| measure | "
        + " | ".join(paper.CONFIGS)
        + " |\n|---|"
        + "---|" * len(paper.CONFIGS)
        + "\n"
    )


def table1(rows: Iterable[dict]) -> str:
    """Table 1 (noise experiment) as Markdown: counts and rates, ours [95% CI] | paper."""
    groups = by_config(rows, "noise")
    head = _head()
    lines = []
    for label, key in (
        ("# of failure", "failure"),
        ("# of grasping only", "grasp_only"),
        ("# of assembly", "assembly"),
    ):
        cells = []
        for c in paper.CONFIGS:
            k = sum(1 for r in groups.get(c, []) if outcome_class(r) == key)
            cells.append(
                f"{k} / {len(groups.get(c, []))} · paper {paper.TABLE1_COUNTS[c][key]} / {paper.TABLE1_TRIALS}"
            )
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    lines.append(_off_by_studs_row(groups))
    for label, key in (("successful grasping", "grasp"), ("successful assembly", "assembly")):
        cells = []
        for c in paper.CONFIGS:
            counts = paper.TABLE1_COUNTS[c]
            k_paper = counts["assembly"] + (counts["grasp_only"] if key == "grasp" else 0)
            cells.append(
                f"{rates(groups.get(c, []))[key]} · paper {100 * k_paper / paper.TABLE1_TRIALS:.0f}%"
            )
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return head + "\n".join(lines) + "\n"


def _off_by_studs_row(groups: dict[str, list[dict]]) -> str:
    """The row beside the assembly: trials whose bricks rose together with the upper one clutched
    one stud pitch or more from the intended place (counted as grasping only, not as assembly)."""
    cells = [off_by_studs(groups.get(c, [])) or "0" for c in paper.CONFIGS]
    return "| of grasping only: assembled off by N studs | " + " | ".join(cells) + " |"


def table2(rows: Iterable[dict]) -> str:
    """Table 2 (complete system) as Markdown: rates, ours [95% CI] | paper, and the trials
    assembled off by N studs (not counted as assembly)."""
    groups = by_config(rows, "complete")
    head = _head()
    lines = []
    for label, key in (("successful grasping", "grasp"), ("successful assembly", "assembly")):
        cells = [
            f"{rates(groups.get(c, []))[key]} · paper {100 * paper.TABLE2_RATES[c][key]:.0f}%"
            for c in paper.CONFIGS
        ]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    lines.append(_off_by_studs_row(groups))
    return head + "\n".join(lines) + "\n"


def sweep_table(rows: Iterable[dict]) -> str:
    """The noise sweep as Markdown: per noise level (sigma_t mm), grasp and assembly success of each
    configuration, ours [95% Wilson CI]."""
    groups = {c: rs for c, rs in by_config(rows, "sweep").items() if rs}
    levels = sorted({r["sigma_t_mm"] for rs in groups.values() for r in rs})
    head = (
        "| sigma_t [mm] | "
        + " | ".join(f"{c} grasp | {c} assembly" for c in groups)
        + " |\n|---|"
        + "---|" * 2 * len(groups)
        + "\n"
    )
    lines = []
    for t in levels:
        cells = []
        for rs in groups.values():
            r = rates([x for x in rs if x["sigma_t_mm"] == t])
            cells += [f"{r['grasp']} ({r['grasp'].n})", f"{r['assembly']}"]
        lines.append(f"| {t:g} | " + " | ".join(cells) + " |")
    return head + "\n".join(lines) + "\n"


def orderings(rows: list[dict], experiment: str) -> dict[str, bool | None]:
    """The paper's orderings of success rates, checked on our rows (None when a configuration is missing):
    assembly SI > S and HI > H (in-hand localization helps), S > H and SI > HI (soft helps), and
    under noise, soft grasps more often than hard."""
    groups = by_config(rows, experiment)

    def rate(c, key):
        rs = groups.get(c, [])
        if not rs:
            return None
        if key == "assembled":  # the intended assembly only
            return sum(outcome_class(r) == "assembly" for r in rs) / len(rs)
        return sum(r[key] for r in rs) / len(rs)

    def gt(a, b, key="assembled"):
        ra, rb = rate(a, key), rate(b, key)
        return None if ra is None or rb is None else ra > rb

    out = {
        "assembly SI > S": gt("SI", "S"),
        "assembly HI > H": gt("HI", "H"),
        "assembly S > H": gt("S", "H"),
        "assembly SI > HI": gt("SI", "HI"),
    }
    if experiment == "noise":
        out["grasp S > H"] = gt("S", "H", "grasped")
    return out


def carry_drift_table(rows: Iterable[dict], experiment: str, motion: str = "carry_drift") -> str:
    """An in-hand motion of the grasped rows as Markdown: per configuration the median and the 95th
    percentile, mm and deg. ``motion``: "carry_drift" (how far the brick moved in the hand from the
    last look to the insertion's first contact) or "contact_yield" (from there to where the guarded
    descent stopped); rows without its columns (older files) give an empty table."""
    head = "| config | trials | median [mm] | p95 [mm] | median [deg] | p95 [deg] |\n|---|---|---|---|---|---|\n"
    lines = []
    for c, rs in by_config(rows, experiment).items():
        pairs = [
            (r.get(f"{motion}_mm", math.nan), r.get(f"{motion}_deg", math.nan))
            for r in rs
            if r["grasped"]
        ]
        mm, deg = ([v[k] for v in pairs if math.isfinite(v[0])] for k in (0, 1))
        if not mm:
            continue
        (m50, m95), (d50, d95) = np.percentile(mm, (50, 95)), np.percentile(deg, (50, 95))
        lines.append(f"| {c} | {len(mm)} | {m50:.2f} | {m95:.2f} | {d50:.2f} | {d95:.2f} |")
    return head + "\n".join(lines) + "\n"


def paper_assembly(scenario: str) -> dict[str, float]:
    """The paper's assembly rates (%) by configuration: Table 1 ("noise") or Table 2 ("complete")."""
    if scenario == "noise":
        return {
            c: 100.0 * n["assembly"] / paper.TABLE1_TRIALS for c, n in paper.TABLE1_COUNTS.items()
        }
    return {c: 100.0 * r["assembly"] for c, r in paper.TABLE2_RATES.items()}


def inhand_gain_table(
    runs: list[tuple[str | None, float, dict[str, list[dict]]]], scenario: str
) -> str:
    """Markdown: what in-hand localization adds, HI - H and SI - S in assembly points, for every run
    of one scenario of the arm's sensitivity study (``sensitivity.sensitivity_runs(..., "arm")``
    of ``scenario``: (parameter, factor, rows by configuration)), beside the paper's table."""
    ours = paper_assembly(scenario)
    lines = [
        "| parameter | factor | H | HI | S | SI | HI - H | SI - S |",
        "|---|---|---|---|---|---|---|---|",
    ]

    def pct(rs: list[dict]) -> float:
        return 100.0 * sum(outcome_class(r) == "assembly" for r in rs) / len(rs) if rs else math.nan

    def row(what: str, h: float, hi: float, s: float, si: float) -> str:
        return (
            f"| {what} | {h:.0f} | {hi:.0f} | {s:.0f} | {si:.0f} | {hi - h:+.0f} | {si - s:+.0f} |"
        )

    for name, f, group in runs:
        what = "(default) | 1" if name is None else f"{name} | {f:g}"
        lines.append(row(what, *(pct(group.get(c, [])) for c in ("H", "HI", "S", "SI"))))
    table = "Table 1" if scenario == "noise" else "Table 2"
    lines.append(row(f"paper ({table}) |", *(ours[c] for c in ("H", "HI", "S", "SI"))))
    return "\n".join(lines) + "\n"
