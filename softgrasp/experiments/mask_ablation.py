"""The erasing-mask ablation of Algorithm 2: one seeded grasp under pose noise, then in-hand
localization on the same frame with no mask, the trained finger classifier and the simulator's
finger links (the oracle), each scored against simulator truth.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..calibration import load_calibration
from ..perception.hand_classifier import HandClassifier
from ..results.finger_masks import MASKS
from ..sim.robot_world import RobotWorld
from ..trial.grasp import execute_grasp
from ..trial.inhand import load_hand_classifier, present_and_render, score_in_hand


@dataclass
class MaskAblation:
    """One seeded grasp under pose noise and Algorithm 2 on its frame with every mask of ``MASKS``
    (``records`` by mask name; empty when the grasp failed)."""

    hand_kind: str
    noise: object  # geometry.PlanarNoise
    grasp_outcome: str
    records: dict = field(default_factory=dict)
    grasp_ms: float = 0.0
    X_EO_planned: np.ndarray | None = None
    model: object = None


def ablate_masks(
    hand_kind: str,
    noise,
    scene_seed: int = 0,
    classifier: HandClassifier | None = None,
    X_WC: np.ndarray | None = None,
    variants: dict | None = None,
) -> MaskAblation:
    """Grasp the first block of scene ``scene_seed`` at its true pose perturbed by ``noise`` (Eq. 1-2),
    present it, and run Algorithm 2 on the one frame with no mask, the classifier and the oracle;
    ``variants`` (name -> ``InHandParams``) adds classifier-mask runs with other settings."""
    classifier = load_hand_classifier(hand_kind) if classifier is None else classifier
    X_WC = load_calibration() if X_WC is None else X_WC
    t0 = time.perf_counter()
    with RobotWorld(hand_kind, seed=scene_seed) as world:
        block = world.blocks[0]
        g = execute_grasp(world, block, noise.apply(world.X_WO(block)))
        ablation = MaskAblation(
            hand_kind,
            noise,
            g.outcome,
            grasp_ms=(time.perf_counter() - t0) * 1e3,
            X_EO_planned=g.X_EO_planned,
            model=block.model,
        )
        if not g.grasped:
            return ablation
        p = present_and_render(world, block, g.X_EO_planned)
    predicted = classifier.predict(p.frame.rgb)
    hands = {"none": None, "classifier": classifier, "oracle": p.finger_truth}
    for name in MASKS:
        ablation.records[name] = score_in_hand(
            p, block.model, g.X_EO_planned, hands[name], X_WC, predicted
        )
    for name, params in (variants or {}).items():
        ablation.records[name] = score_in_hand(
            p, block.model, g.X_EO_planned, classifier, X_WC, predicted, params
        )
    return ablation
