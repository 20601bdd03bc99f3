"""``softgrasp trial``: one block-assembly trial in the physics simulation, as text or JSON.

The trial's machinery is imported when the verb runs, so ``softgrasp --help`` stays quick."""

from __future__ import annotations

import argparse
import math

from ..configs import CONFIGS, SCENARIOS


def add_parser(sub) -> None:
    p = sub.add_parser(
        "trial",
        help="run one block-assembly trial (H, HI, S or SI) in simulation",
        description="One trial of the paper's Sec. 3 on the Baxter-like arm: pre-grasp pose (noise "
        "scenario: the mean of repeated localizations of two fixed blocks, perturbed by "
        "--noise, Eq. 1-2 in the block's frame; complete scenario: Algorithm 1 on one "
        "noisy frame of a random scene from --seed, a random block picked), grasp with "
        "the hard gripper (H, HI) or the soft hand (S, SI), in-hand localization (HI, SI), "
        "insertion on the other block, lift. Physics decides the outcome: assembly (both "
        "blocks rise together), grasp_only (grasped, not assembled), failure (not "
        "grasped), knocked_off (a block left the table) or unreachable (no arm motion).",
    )
    p.add_argument(
        "--config",
        required=True,
        choices=list(CONFIGS),
        help="H, HI (hard gripper without / with in-hand localization), S or SI (soft hand)",
    )
    p.add_argument(
        "--seed",
        type=int,
        required=True,
        help="trial seed: sensor noise and pick (and, in the complete scenario, the block placement)",
    )
    p.add_argument(
        "--noise",
        nargs=3,
        type=_finite,
        metavar=("DX_MM", "DY_MM", "DTHETA_DEG"),
        default=None,
        help="pose noise added to the picked block's pre-grasp pose (noise scenario; default none)",
    )
    p.add_argument(
        "--sigma-t",
        type=_finite,
        default=None,
        metavar="MM",
        help="the noise level --noise was drawn at, which in-hand localization trusts the plan by "
        "(noise scenario; default 20, the paper's, with --noise; a sweep row's sigma_t_mm)",
    )
    p.add_argument(
        "--scenario",
        default="noise",
        choices=list(SCENARIOS),
        help="noise (Sec. 3.1, default) or complete (Sec. 3.2)",
    )
    p.add_argument("--gui", action="store_true", help="watch in a pybullet window")
    p.add_argument("--json", action="store_true", help="print the trial record as JSON")
    p.set_defaults(func=run)


def _finite(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
    return value


def run(args) -> int:
    from ..experiments.repeatability import scenario_beliefs
    from ..trial.run import run_trial

    record = run_trial(
        args.config,
        args.seed,
        args.scenario,
        args.noise,
        gui=args.gui,
        X_bar=scenario_beliefs(args.scenario),
        sigma_t_mm=args.sigma_t,
    )
    if args.json:
        print(record.to_json())
        return 0
    noise = record.noise
    where = (
        ""
        if noise is None
        else f" noise ({noise['dx_mm']:g} mm, {noise['dy_mm']:g} mm, {noise['dtheta_deg']:g} deg)"
    )
    parts = [f"{args.config} {args.scenario} seed {args.seed}{where}: {record.outcome}"]
    for err, label in (
        (record.inhand_error_before, "in-hand error"),
        (record.inhand_error_after, "after IOL"),
    ):
        if err:
            parts.append(f"{label} {err['mm']:.1f} mm {err['deg']:.1f} deg")
    if record.reason:
        parts.append(record.reason)
    parts.append(f"{record.timings_ms['total']:.0f} ms")
    print(", ".join(parts))
    return 0
