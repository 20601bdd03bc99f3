"""The record of one assembly trial, and its one conversion to JSON (``softgrasp trial --json``)
and to the columns of a results CSV row.

Errors are against simulator truth (scoring only): ``{"mm": translation, "deg": rotation}``, the
symmetry-aware ``geometry.pose_error``. Noise is (x mm, y mm, theta deg) in the picked block's frame.
The layout is documented in ``docs/contracts.md``.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field

from ..geometry import PoseError


def error_dict(err: PoseError | None) -> dict | None:
    """A pose error as the record's ``{"mm", "deg"}`` (3 decimals), None stays None."""
    return None if err is None else {"mm": round(err.mm, 3), "deg": round(err.deg, 3)}


@dataclass
class TrialRecord:
    """What one trial did. ``outcome`` is one of ``configs.OUTCOMES``; ``grasp_outcome`` the grasp's
    own (``trial.grasp.GRASP_OUTCOMES``, None before a grasp ran); in-hand errors are before (FK x
    planned grasp) and after in-hand localization; ``carry_drift`` how far the brick's true pose in
    the hand (X_EO) moved from the in-hand frame (HI, SI) or the grasp's end (H, S) to the
    insertion's first contact with the lower brick (its last pose in free air, at the guard's last
    check before the contact); ``contact_yield`` how far it moved from there to where the guarded
    descent stopped (the touch, and the hand yielding to the push); ``lower_moved`` how far the
    other brick, the one to insert on, moved on the table from the scene to the end of the carry,
    before the insertion touches it (the hand knocked it: the robot's belief of it is stale);
    ``stack_offset_mm`` is how far from X_bar_1^0 an assembled upper brick sits; ``final_X_WO`` the
    bricks' true final poses (determinism checks); ``timings_ms`` per stage, ``total`` covering them
    all."""

    config: str
    seed: int
    scenario: str
    noise: dict | None = None  # {"dx_mm", "dy_mm", "dtheta_deg"}
    grasped: bool = False
    assembled: bool = False
    outcome: str = "failure"
    grasp_outcome: str | None = None
    inhand_error_before: dict | None = None
    inhand_error_after: dict | None = None
    finger_mask_iou: float | None = None
    inhand_likelihood: float | None = None
    carry_drift: dict | None = None
    contact_yield: dict | None = None
    lower_moved: dict | None = None
    stack_offset_mm: float | None = None
    reason: str | None = None
    final_X_WO: list = field(default_factory=list)
    timings_ms: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """The JSON layout of ``softgrasp trial --json`` (plain lists, numbers and strings)."""
        return asdict(self)

    def to_json(self) -> str:
        return json.dumps(self.to_dict())

    def csv_fields(self) -> dict:
        """The record's columns of a results row (``experiments.runner.COLUMNS``): NaN for an error,
        IoU, drift or motion the trial did not measure."""

        def err(e: dict | None, unit: str) -> float:
            return math.nan if e is None or e.get(unit) is None else float(e[unit])

        before, after = self.inhand_error_before, self.inhand_error_after
        return {
            "outcome": str(self.outcome),
            "grasped": int(bool(self.grasped)),
            "assembled": int(bool(self.assembled)),
            "inhand_before_mm": err(before, "mm"),
            "inhand_before_deg": err(before, "deg"),
            "inhand_after_mm": err(after, "mm"),
            "inhand_after_deg": err(after, "deg"),
            "finger_mask_iou": math.nan
            if self.finger_mask_iou is None
            else float(self.finger_mask_iou),
            "carry_drift_mm": err(self.carry_drift, "mm"),
            "carry_drift_deg": err(self.carry_drift, "deg"),
            "contact_yield_mm": err(self.contact_yield, "mm"),
            "contact_yield_deg": err(self.contact_yield, "deg"),
            "lower_moved_mm": err(self.lower_moved, "mm"),
        }
