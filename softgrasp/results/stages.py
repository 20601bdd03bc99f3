"""Stages of in-air results rows (``trial.inair.STAGES``), read the same way by table 3 and its
figures."""

from __future__ import annotations


def reached(row: dict, stage: str) -> bool:
    """Whether an in-air row reached ``stage``: "grasped" is the row's grasp, every later stage its
    ``reached_<stage>`` column."""
    return bool(row["grasped"]) if stage == "grasped" else bool(row[f"reached_{stage}"])
