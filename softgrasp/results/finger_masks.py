"""The finger masks' vocabulary, shared by the experiments that train and score the finger
classifiers (``experiments.finger_classifier``, ``experiments.mask_ablation``) and the figures
that draw them (``viz.inhand``): the depth labels of the training views, the masks of the ablation,
and the records of a training view and of a held-out evaluation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..io import Frame
from ..params import SENSOR

#: Depth labels (metres along the optical axis) of the training views: with the hand held
#: ``ARM.present_distance`` (0.45 m) in front of the sensor, fingers read 0.40-0.50 m (the
#: palm and wrist are nearer than the sensor's 0.4 m minimum range: no reading), while the
#: nearest table pixel anywhere in the image is 0.555 m away (the bottom image row's ray).
LABEL_NEAR = (SENSOR.min_range, 0.52)
LABEL_FAR_FROM = 0.56

#: The masks of the ablation: none, the trained classifier, the simulator's finger links (oracle).
MASKS = ("none", "classifier", "oracle")


@dataclass
class TrainingView:
    """A training frame, its depth labels, the (scoring-only) finger truth and what was shown."""

    frame: Frame
    positive: np.ndarray
    negative: np.ndarray
    truth: np.ndarray
    what: str


@dataclass
class MaskEvaluation:
    """Scores of the finger mask on one held-out frame, and what the frame showed."""

    seed: int
    turn_deg: float
    colour: str
    light: str
    scores: object  # hand_classifier.MaskScores
    frame: Frame | None = None
