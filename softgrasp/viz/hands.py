"""Figures of the hands' component measurements (``experiments.hand_validation``)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from ..geometry import se3
from ..params import TABLE
from ..sim.hand_rig import R_DOWN


def curl_figure(pressures, shapes, angles=None, model_angles=None):
    """The free finger's curl at each pressure (kPa): its joints and tip in E's x-z plane (mm), and,
    given ``angles`` and ``model_angles`` (rad), the tip angle against pressure beside the model."""
    panels = 1 if angles is None else 2
    fig, axes = plt.subplots(1, panels, figsize=(4.5 * panels, 5), squeeze=False)
    ax = axes[0, 0]
    X = np.linalg.inv(
        se3(R_DOWN, (TABLE.centre_xy[0], TABLE.centre_xy[1], TABLE.top_height + 0.25))
    )
    for kpa, s in zip(pressures, shapes):
        loc = (X[:3, :3] @ np.asarray(s).T).T + X[:3, 3]
        ax.plot(loc[:, 0] * 1e3, -loc[:, 2] * 1e3, "o-", ms=3, label=f"{kpa:.0f} kPa")
    ax.set_aspect("equal")
    ax.set_xlabel("x in E (mm)")
    ax.set_ylabel("height above the open tips (mm)")
    ax.set_title("Soft finger: free curl against pressure", fontsize=9)
    ax.legend(fontsize=7)
    if angles is not None:
        ax = axes[0, 1]
        ax.plot(pressures, np.degrees(angles), "o-", label="simulated chain")
        if model_angles is not None:
            ax.plot(
                pressures, np.degrees(model_angles), "k--", label="pseudo-rigid model n tau / k"
            )
        ax.set_xlabel("pressure (kPa)")
        ax.set_ylabel("tip angle against the root (deg)")
        ax.set_title("Free bending against pressure", fontsize=9)
        ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def views_figure(views, name: str):
    """Two pictures of a hand on the brick (``hand_validation.two_views``), titled by ``name``."""
    fig, ax = plt.subplots(1, 2, figsize=(8, 4))
    for a, v, t in zip(ax, views, ("along the brick's long axis", "across it")):
        a.imshow(v)
        a.set_title(f"{name}: {t}", fontsize=9)
        a.axis("off")
    fig.tight_layout()
    return fig
