"""Hand benchmark: the soft finger and Baxter's gripper measured against their component sources.

    .venv/bin/python benchmarks/bench_hands.py [--grasps 50] [--quick] [--noise-only]

A floating hand (no arm) and one brick (``softgrasp.sim.hand_rig``), each hand at its own
simulation settings (params: ``time_step``, ``solver_iterations``, ``constraint_solver``; printed
first), single-threaded. Prints, each beside its source:
  * soft finger: free-bending angle against pressure (model tau/k per joint vs the chain),
    blocked tip force at 100 kPa (SoMo: 0.75 N), tip stiffness in and across the bending plane
    (SoMo / Abondance 2020: 6.1 and 29 N/m);
  * hard gripper: opening from its slot, grip force, the torque about the jaws' axis at which a held
    brick starts to turn (against the contact-patch model), the pull-out force, the tilt under a
    5 N press 10 mm off-centre, and the drift in the jaws over arm-like carries with pose noise;
  * the soft grasp on the brick: where the fingertips meet it, the loads at which it turns, and the
    drift of bricks held off-centre through a 46 deg wrist turn, with the pads' patch torsion and
    without it (Bullet's pivoting solver alone, the baseline);
  * CPU time (``time.process_time``) per simulated second for each hand over the noise draws, in
    free-space motion and while closing on, holding and carrying the brick, and the number of
    hand-brick contact points while holding (Bullet solves 3-4 rows per point: normal, two
    friction directions, torsion where the pair has torsional friction).
The measurements are ``softgrasp.experiments.hand_validation``'s; the hands notebook
(``notebooks/05_hands.ipynb``, run by ``make reproduce``) draws their figures.
"""

from __future__ import annotations

import argparse

import numpy as np

from softgrasp.experiments.hand_validation import (
    WRIST_TURN_CASES,
    blocked_force,
    draws,
    free_bending,
    grasp_spread,
    hard_grasp_rig,
    noise_trials,
    onset,
    press_tilt,
    rect_mean_radius,
    soft_grasp_rig,
    tip_stiffness,
    wrist_turns,
)
from softgrasp.geometry import invert
from softgrasp.params import BRICK, HARD_GRIPPER, SOFT_HAND
from softgrasp.sim.hands import free_bending_angle, slot_for


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--grasps", type=int, default=50)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument(
        "--noise-only",
        action="store_true",
        help="only the noise comparison of both hands over the same --grasps draws",
    )
    ap.add_argument(
        "--sigma-t",
        type=float,
        default=20.0,
        help="pose noise of --noise-only, mm in x and y (sigma_r at the paper's 1 deg per mm; "
        "default the paper's 20)",
    )
    args = ap.parse_args()
    n_draws = 3 if args.quick else args.grasps
    rows = []

    def row(name, value, target, unit, ok=None):
        rows.append((name, value, target, unit))
        print(f"  {name:58s} {value:>10.4g} {unit:6s} target {target}", flush=True)

    for name, hp in (("soft hand", SOFT_HAND), ("hard gripper", HARD_GRIPPER)):
        print(
            f"Simulation of the {name}: step {hp.time_step * 1e3:.3f} ms, "
            f"{hp.solver_iterations} solver iterations, {hp.constraint_solver} constraint solver"
        )
    if args.noise_only:
        compare_noise(n_draws, row, args.sigma_t)
        return

    print("Soft finger (one finger of the hand, gravity off)")
    p = SOFT_HAND
    print(
        f"  segments {p.n_segments}, bending k {p.stiffness:.4f} N m/rad, off-axis k {p.lateral_stiffness:.4f} "
        f"N m/rad (ratio {p.lateral_ratio:.2f}; SoMo 4.7), tau {p.torque_per_kpa * 1e3:.3f} mN m/kPa"
    )
    pressures = [0, 20, 40, 60, p.max_pressure_kpa, 100]
    angles, shapes = free_bending(pressures)
    for kpa, a in zip(pressures, angles):
        model = free_bending_angle(kpa)
        row(
            f"free bending at {kpa:5.1f} kPa (sim / pseudo-rigid model)",
            np.degrees(a),
            f"{np.degrees(model):.1f} deg (model)",
            "deg",
        )
    print(
        "  PneuNets free-bending curve (Mosadegh 2014): no digitized points of it ship with the project;"
        " torque/kPa is set from the blocked force instead (see params.SoftHandParams)."
    )
    kb = tip_stiffness(0)
    kl = tip_stiffness(1)
    fb = blocked_force(100.0)
    row("tip stiffness in the bending plane", kb, "6.1 N/m x/÷ 1.5 (SoMo)", "N/m")
    row("tip stiffness across the bending plane", kl, "29 N/m x/÷ 1.5 (SoMo)", "N/m")
    row("blocked tip force at 100 kPa", fb, "0.75 N x/÷ 1.5 (SoMo)", "N")
    print(f"  ratios: {kb / 6.1:.2f}, {kl / 29:.2f}, {fb / 0.75:.2f}")

    print("Hard gripper (Baxter electric gripper, baxter_description geometry)")
    h = HARD_GRIPPER
    row("slot chosen for the 31.7 mm brick", slot_for(BRICK.width), "2 (16.0-57.7 mm)", "")
    row("opening, open", h.open_span * 1e3, "57.7 mm (slot 2 + 41.7 mm stroke)", "mm")
    rig = hard_grasp_rig()
    row("opening on the brick", rig.hand.opening() * 1e3, f"{BRICK.width * 1e3:.1f} mm", "mm")
    grip = sum(pt[9] for pt in rig.client.getContactPoints(rig.body, rig.brick_id)) / 2
    row("grip force per jaw", grip, "20 N (effort limit)", "N")
    zc = 0.0192 - 0.008
    r_mean = rect_mean_radius(h.tip_size[1], zc)
    patch = 2 * h.lateral_friction * 20.0 * r_mean
    row(
        "patch model: slip torque about the jaws' axis, 2 mu N r_mean",
        patch,
        f"r_mean {r_mean * 1e3:.2f} mm",
        "N m",
    )
    slip = onset(rig, "torque", 0, rate=0.2, limit=1.0)
    row(
        "measured torque about the jaws' axis at which the brick turns",
        slip or np.nan,
        f"{patch:.3f} N m (patch model)",
        "N m",
    )
    rig.close()
    rig = hard_grasp_rig()
    tilt = press_tilt(rig)
    row("tilt under a 5 N press 10 mm off-centre", tilt, "< 0.5 deg (no creep)", "deg")
    rig.close()
    for ax_i, name in ((1, "E's y (brick's long axis)"), (2, "E's z (vertical)")):
        rig = hard_grasp_rig()
        t = onset(rig, "torque", ax_i, rate=0.2, limit=1.0)
        row(f"torque about {name} at which the brick turns", t or np.nan, "", "N m")
        rig.close()
    rig = hard_grasp_rig()
    pull = onset(rig, "force", 2, rate=10.0, limit=60.0)
    row(
        "pull-out force along the fingers",
        pull or np.nan,
        f"{2 * h.lateral_friction * 20:.1f} N (2 mu F)",
        "N",
    )
    rig.close()

    rows_h = noise_trials("hard", draws(n_draws))
    report_noise("hard", rows_h, row)

    print("Soft hand on the brick (floating hand, splayed fingers, post on the studs)")
    print(
        f"  root radius {p.root_radius * 1e3:.2f} mm, splay {np.degrees(p.mount_splay):.1f} deg, "
        f"seat at {np.degrees(2 * p.mount_splay):.1f} deg of curl "
        f"({2 * p.mount_splay / (p.n_segments * p.torque_per_kpa / p.stiffness):.0f} kPa), "
        f"grasp height {p.grasp_height * 1e3:.1f} mm, post foot {p.post_bottom_above_E * 1e3:.1f} mm above E"
    )
    rig = soft_grasp_rig()
    contacts = rig.client.getContactPoints(rig.body, rig.brick_id)
    fingers = set(int(v) for v in rig.hand.segment_links().ravel())
    on_faces = [pt for pt in contacts if pt[3] in fingers]
    X_WO = rig.X_WO()
    local = [invert(X_WO) @ np.r_[pt[6], 1.0] for pt in on_faces]
    side = [abs(abs(q[1]) - BRICK.width / 2) < 0.002 for q in local]
    row("soft: finger contacts on the brick's side faces", sum(side), f"all {len(on_faces)}", "")
    row(
        "soft: finger grip force (sum of normal forces)",
        sum(pt[9] for pt in on_faces),
        "",
        "N",
    )
    rig.close()
    rig = soft_grasp_rig()
    pull = onset(rig, "force", 2, rate=2.0, limit=10.0)
    row("soft: pull-out force along the fingers", pull or np.nan, "> brick weight 0.157 N", "N")
    rig.close()
    for ax_i, name in ((0, "E's x (closing direction)"), (1, "E's y (long axis)"), (2, "E's z")):
        rig = soft_grasp_rig()
        t = onset(rig, "torque", ax_i, rate=0.05, limit=0.3)
        row(f"soft: torque about {name} at which the brick turns", t or np.nan, "", "N m")
        rig.close()
    report_wrist_turns(WRIST_TURN_CASES[::6] if args.quick else WRIST_TURN_CASES, row)
    rows_s = noise_trials("soft", draws(n_draws))
    report_noise("soft", rows_s, row)
    report_difference(rows_h, rows_s, row)


def report_wrist_turns(cases, row):
    """The held brick through a 46 deg wrist turn, with the pads' patch torsion and, as the
    baseline, under Bullet's pivoting solver alone (which drops the torsional rows)."""
    with_patch = np.array([d for d in wrist_turns(cases) if d is not None])
    without = np.array([d for d in wrist_turns(cases, patch_torsion=False) if d is not None])
    n = len(cases)
    for name, i, unit in (("mm", 0, "mm"), ("deg", 1, "deg")):
        for stat, f in (("median", np.median), ("max", np.max)):
            a, b = f(with_patch[:, i]), f(without[:, i])
            row(
                f"soft: wrist-turn drift {stat} ({name}, {len(with_patch)} of {n} held)",
                a,
                f"MLCP alone {b:.3g} {unit} ({b / a:.1f}x)",
                unit,
            )


def report_difference(rows_h, rows_s, row):
    gh = sum(r[0] for r in rows_h) / len(rows_h)
    gs = sum(r[0] for r in rows_s) / len(rows_s)
    row(
        "grasp success under noise, soft minus hard (points)",
        100 * (gs - gh),
        ">= 15 (paper: 78 vs 46-54 %)",
        "pts",
    )


def compare_noise(n: int, row, sigma_t_mm: float = 20.0):
    """Both hands over the same ``n`` draws of pose noise (sigma_t mm, sigma_r at the paper's ratio;
    default the paper's), one line per draw."""
    print(f"Pose noise: sigma_t {sigma_t_mm:g} mm, sigma_r {sigma_t_mm:g} deg")
    offsets = draws(n, sigma_t_mm=sigma_t_mm, sigma_r_deg=sigma_t_mm)
    rows = {}
    for kind in ("hard", "soft"):
        rows[kind] = noise_trials(kind, offsets, verbose=True)
        report_noise(kind, rows[kind], row)
    report_difference(rows["hard"], rows["soft"], row)


def report_noise(kind, rows_, row, hand_params=None):
    n = len(rows_)
    g = sum(r[0] for r in rows_)
    row(f"{kind}: grasped and carried under the pose noise", 100 * g / n, f"of {n} draws", "%")
    poses = np.array([r[1] for r in rows_ if r[0]])
    if len(poses):
        for i, name in enumerate(("dx mm", "dy mm", "dz mm", "yaw deg", "tilt deg")):
            v = poses[:, i]
            print(
                f"  {kind}: in-hand pose after closing, {name:8s} median {np.median(v):8.3f} "
                f"sd {v.std():7.3f}  5-95 % [{np.percentile(v, 5):8.3f}, {np.percentile(v, 95):8.3f}]"
            )
    hp = hand_params or (SOFT_HAND if kind == "soft" else HARD_GRIPPER)
    if g:
        t, r = grasp_spread(rows_)
        print(
            f"  {kind}: grasp spread on the rig (RMS against the plan, O's x y z) {np.round(t, 2)} "
            f"mm, {np.round(r, 2)} deg; Algorithm 2's prior (median on the robot at its in-hand "
            f"frame, bench_inhand_prior.py): {hp.grasp_spread_t_mm} mm, {hp.grasp_spread_r_deg} deg"
        )
    d = np.array([r[2] for r in rows_ if r[2] is not None])
    if len(d):
        row(f"{kind}: carry drift median (mm)", np.median(d[:, 0]), "<= 0.5 mm", "mm")
        row(f"{kind}: carry drift median (deg)", np.median(d[:, 1]), "<= 0.5 deg", "deg")
        row(
            f"{kind}: carry drift 95th percentile (mm)", np.percentile(d[:, 0], 95), "<= 2 mm", "mm"
        )
        row(
            f"{kind}: carry drift 95th percentile (deg)",
            np.percentile(d[:, 1], 95),
            "<= 2 deg",
            "deg",
        )
    setting = f"{hp.time_step * 1e3:.2f} ms, {hp.solver_iterations} it., {hp.constraint_solver}"
    for ph, what in (("free", "free-space motion"), ("hold", "closing, holding, carrying")):
        cpu = sum(r[3][ph][0] for r in rows_)
        sim = sum(r[3][ph][1] for r in rows_)
        target = "<= 0.3 s/s" if kind == "soft" and ph == "hold" else ""
        row(f"{kind}: CPU s per simulated s, {what} ({setting})", cpu / sim, target, "s/s")
    held_rows = [r[4] for r in rows_ if r[4][0]]
    if held_rows:
        row(
            f"{kind}: hand-brick contact points while held (median; on the post)",
            float(np.median([h[0] for h in held_rows])),
            f"post {np.median([h[1] for h in held_rows]):.0f}",
            "",
        )


if __name__ == "__main__":
    main()
