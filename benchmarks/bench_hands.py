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
  * the soft grasp on the brick: where the fingertips meet it;
  * CPU time (``time.process_time``) per simulated second for each hand over the noise draws, in
    free-space motion and while closing on, holding and carrying the brick, and the number of
    hand-brick contact points while holding (Bullet solves 3-4 rows per point: normal, two
    friction directions, torsion where the pair has torsional friction).
Writes figures/soft_finger_curl_at_pressures.png, figures/hard_gripper_grasp_front_and_side.png,
figures/soft_hand_closed_on_brick_front_and_side.png.
"""

from __future__ import annotations

import argparse

import numpy as np
from scipy.spatial.transform import Rotation

from softgrasp.geometry import invert, se3
from softgrasp.params import BRICK, HARD_GRIPPER, SOFT_HAND, TABLE
from softgrasp.paths import figures_dir
from softgrasp.sim.hand_rig import R_DOWN, Rig, carry, grasp, held, pose_change
from softgrasp.sim.hands import free_bending_angle, slot_for


def rect_mean_radius(a: float, b: float, n: int = 201) -> float:
    """Mean distance from the centre over an a x b rectangle (m): the lever of uniform-pressure
    torsional friction."""
    x, y = np.meshgrid(np.linspace(-a / 2, a / 2, n), np.linspace(-b / 2, b / 2, n))
    return float(np.hypot(x, y).mean())


# --- soft finger ---------------------------------------------------------------------------


def _finger_rig():
    rig = Rig("soft", gravity=False, brick=False)
    rig.set_hand(
        se3(R_DOWN, (TABLE.centre_xy[0], TABLE.centre_xy[1], TABLE.top_height + 0.25)),
        teleport=True,
    )
    return rig


def _root_frame(rig, f=0):
    """The finger's root frame in the world (z along the unbent finger, x radially outwards): the
    splayed mount, not E, is what the finger's stiffness and force are measured against."""
    link = int(rig.hand.segment_links()[f, 0])
    s = rig.client.getLinkState(rig.body, link, computeForwardKinematics=True)
    X = np.eye(4)
    X[:3, :3] = np.array(rig.client.getMatrixFromQuaternion(s[5])).reshape(3, 3)
    return X


def _tip(rig, f=0):
    segs = rig.hand.segment_links()
    s = rig.client.getLinkState(rig.body, int(segs[f, -1]), computeForwardKinematics=True)
    R = np.array(rig.client.getMatrixFromQuaternion(s[5])).reshape(3, 3)
    return np.array(s[4]) + R[:, 2] * SOFT_HAND.segment_length, R


def free_bending(pressures):
    """Simulated tip angle (rad, tip direction against root direction) at each pressure."""
    rig = _finger_rig()
    out, shapes = [], []
    rig.wait(0.05)
    root_z = _root_frame(rig)[:3, 2]
    try:
        for kpa in pressures:
            rig.hand.set_pressure(kpa)
            rig.wait(0.6 + SOFT_HAND.inflate_time * kpa / SOFT_HAND.max_pressure_kpa)
            _, R = _tip(rig)
            root = root_z
            out.append(float(np.arccos(np.clip(R[:, 2] @ root, -1, 1))))
            segs = rig.hand.segment_links()[0]
            pts = [
                rig.client.getLinkState(rig.body, int(l), computeForwardKinematics=True)[4]
                for l in segs
            ]
            pts.append(_tip(rig)[0])
            shapes.append(np.array(pts))
    finally:
        rig.close()
    return np.array(out), shapes


def tip_stiffness(axis: int, force: float = 0.02) -> float:
    """N/m: a small force at the unpressurised fingertip along E's x (axis 0, in the bending plane)
    or y (1, across it), over the displacement it causes."""
    rig = _finger_rig()
    try:
        rig.wait(0.3)
        p0 = _tip(rig)[0]
        link = int(rig.hand.segment_links()[0, -1])
        X = _root_frame(rig)
        F = X[:3, axis] * force

        def push():
            rig.client.applyExternalForce(
                rig.body, link, F.tolist(), _tip(rig)[0].tolist(), rig.client.WORLD_FRAME
            )

        rig.wait(1.5, push)
        d = (_tip(rig)[0] - p0) @ X[:3, axis]
        return float(force / abs(d))
    finally:
        rig.close()


def blocked_force(kpa: float = 100.0) -> float:
    """N: the straight finger's tip pressing on a fixed plate just inside it at ``kpa``."""
    rig = _finger_rig()
    try:
        c = rig.client
        rig.wait(0.2)
        tip, R = _tip(rig)
        X = _root_frame(rig)
        inward = -X[:3, 0]  # finger 0 sits at +x of E: it curls towards -x
        half = [0.005, 0.02, 0.003]
        centre = (
            tip - X[:3, 2] * 0.003 + inward * (SOFT_HAND.finger_thickness / 2 + half[0] + 0.0002)
        )
        plate = c.createMultiBody(
            0,
            c.createCollisionShape(c.GEOM_BOX, halfExtents=half),
            -1,
            centre.tolist(),
            Rotation.from_matrix(X[:3, :3]).as_quat().tolist(),
        )
        rig.hand.set_pressure(kpa)
        rig.wait(1.5)
        return float(sum(pt[9] for pt in c.getContactPoints(rig.body, plate)))
    finally:
        rig.close()


# --- grasps ------------------------------------------------------------------------------


def hard_grasp_rig(offset=(0.0, 0.0, 0.0)):
    rig = Rig("hard", brick_xy_yaw=offset)
    grasp(rig)
    return rig


def onset(
    rig, load: str, axis: int, rate: float, limit: float, moved_mm=0.5, moved_deg=1.0
) -> float | None:
    """The torque (N m) or force (N) along E's ``axis`` ramped at ``rate``/s at which the held brick
    moves ``moved_mm`` / turns ``moved_deg`` in the hand; None if not by ``limit``."""
    c = rig.client
    X0 = rig.X_EO()
    value = 0.0
    while value < limit:
        value += rate * rig.dt
        v = rig.true_tool_pose()[:3, axis] * value
        if load == "torque":
            c.applyExternalTorque(rig.brick_id, -1, v.tolist(), c.WORLD_FRAME)
        else:
            pos = c.getBasePositionAndOrientation(rig.brick_id)[0]
            c.applyExternalForce(rig.brick_id, -1, v.tolist(), pos, c.WORLD_FRAME)
        rig.step(1)
        mm, deg = pose_change(X0, rig.X_EO())
        if (load == "torque" and deg > moved_deg) or (load == "force" and mm > moved_mm):
            return value
    return None


def press_tilt(rig, force: float = 5.0, offset: float = 0.010, seconds: float = 0.5) -> float:
    """deg the held brick turns in the hand under ``force`` N pushing up on its bottom ``offset`` m
    off-centre along its long axis (the insertion's guarded-stop force, off the studs' centre)."""
    c = rig.client
    X0 = rig.X_EO()
    X_WO = rig.X_WO()
    long_axis = X_WO[:3, 0]

    def push():
        X = rig.X_WO()
        at = X[:3, 3] + X[:3, 0] * offset - X[:3, 2] * (BRICK.height / 2)
        c.applyExternalForce(rig.brick_id, -1, [0, 0, force], at.tolist(), c.WORLD_FRAME)

    rig.wait(seconds, push)
    del long_axis
    return pose_change(X0, rig.X_EO())[1]


def render(rig, name: str, target, path):
    import matplotlib.pyplot as plt

    c = rig.client
    views = []
    for yaw in (0, 90):
        view = c.computeViewMatrixFromYawPitchRoll(list(target), 0.16, yaw, -10, 0, 2)
        proj = c.computeProjectionMatrixFOV(40, 1.0, 0.01, 2.0)
        img = c.getCameraImage(320, 320, view, proj, renderer=c.ER_TINY_RENDERER)[2]
        views.append(np.reshape(img, (320, 320, 4))[:, :, :3])
    fig, ax = plt.subplots(1, 2, figsize=(8, 4))
    for a, v, t in zip(ax, views, ("along the brick's long axis", "across it")):
        a.imshow(v)
        a.set_title(f"{name}: {t}", fontsize=9)
        a.axis("off")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--grasps", type=int, default=50)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument(
        "--noise-only",
        action="store_true",
        help="only the noise comparison of both hands over the same --grasps draws",
    )
    args = ap.parse_args()
    n_draws = 3 if args.quick else args.grasps
    figs = figures_dir()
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
        compare_noise(n_draws, row)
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
        "  PneuNets free-bending curve (Mosadegh 2014): its digitized points are not in this workplace;"
        " torque/kPa is set from the blocked force instead (see params.SoftHandParams)."
    )
    kb = tip_stiffness(0)
    kl = tip_stiffness(1)
    fb = blocked_force(100.0)
    row("tip stiffness in the bending plane", kb, "6.1 N/m x/÷ 1.5 (SoMo)", "N/m")
    row("tip stiffness across the bending plane", kl, "29 N/m x/÷ 1.5 (SoMo)", "N/m")
    row("blocked tip force at 100 kPa", fb, "0.75 N x/÷ 1.5 (SoMo)", "N")
    print(f"  ratios: {kb / 6.1:.2f}, {kl / 29:.2f}, {fb / 0.75:.2f}")

    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(4.5, 5))
    for kpa, s in zip(pressures, shapes):
        X = np.linalg.inv(
            se3(R_DOWN, (TABLE.centre_xy[0], TABLE.centre_xy[1], TABLE.top_height + 0.25))
        )
        loc = (X[:3, :3] @ s.T).T + X[:3, 3]
        ax.plot(loc[:, 0] * 1e3, -loc[:, 2] * 1e3, "o-", ms=3, label=f"{kpa:.0f} kPa")
    ax.set_aspect("equal")
    ax.set_xlabel("x in E (mm)")
    ax.set_ylabel("height above the open tips (mm)")
    ax.set_title("Soft finger: free curl against pressure", fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(figs / "soft_finger_curl_at_pressures.png", dpi=110)
    plt.close(fig)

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
    render(rig, "hard gripper", rig.X_WO()[:3, 3], figs / "hard_gripper_grasp_front_and_side.png")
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
    render(
        rig, "soft hand", rig.X_WO()[:3, 3], figs / "soft_hand_closed_on_brick_front_and_side.png"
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
    rows_s = noise_trials("soft", draws(n_draws))
    report_noise("soft", rows_s, row)
    report_difference(rows_h, rows_s, row)


def report_difference(rows_h, rows_s, row):
    gh = sum(r[0] for r in rows_h) / len(rows_h)
    gs = sum(r[0] for r in rows_s) / len(rows_s)
    row(
        "grasp success under noise, soft minus hard (points)",
        100 * (gs - gh),
        ">= 15 (paper: 78 vs 46-54 %)",
        "pts",
    )


def compare_noise(n: int, row):
    """Both hands over the same ``n`` draws of the paper's pose noise, one line per draw."""
    offsets = draws(n)
    rows = {}
    for kind in ("hard", "soft"):
        rows[kind] = noise_trials(kind, offsets, verbose=True)
        report_noise(kind, rows[kind], row)
    report_difference(rows["hard"], rows["soft"], row)


def draws(n: int, seed: int = 2016):
    """The paper's pose noise (sigma_t 20 mm in x and y, sigma_r 20 deg in yaw), the same draws for
    both hands."""
    rng = np.random.default_rng(seed)
    return [(*rng.normal(0, 0.020, 2), rng.normal(0, np.radians(20))) for _ in range(n)]


def soft_grasp_rig(offset=(0.0, 0.0, 0.0)):
    rig = Rig("soft", brick_xy_yaw=offset)
    grasp(rig)
    return rig


def noise_trials(kind: str, offsets, verbose: bool = False, hand_params=None):
    """Per draw: (grasped, in-hand pose after closing relative to the centred brick's
    [dx, dy, dz mm, yaw, tilt deg], carry drift (mm, deg) or None, {phase: (CPU s, simulated s)},
    (hand-brick contact points, of them on the post) while held)."""
    out = []
    for i, off in enumerate(offsets):
        rig = Rig(kind, brick_xy_yaw=off, hand_params=hand_params)
        nominal = rig.X_WO()
        nominal[:2, 3] = TABLE.centre_xy
        nominal[:3, :3] = Rotation.from_euler("z", np.pi / 2).as_matrix()
        ok = grasp(rig, lift=0.0)
        X_EO0 = invert(rig.true_tool_pose()) @ nominal
        X = invert(X_EO0) @ rig.X_EO()
        euler = Rotation.from_matrix(X[:3, :3])
        yaw = np.degrees(euler.as_euler("zyx")[0])
        tilt = np.degrees(np.arccos(np.clip(X[2, 2], -1, 1)))
        pose = [*(X[:3, 3] * 1e3), yaw, tilt]
        rig.move(rig.X_WE @ se3(None, (0, 0, -0.10)), 0.05, accel=0.5)
        rig.wait(0.2)
        drift = None
        n_contacts = (0, 0)
        if ok and held(rig):
            X0 = rig.X_EO()
            pts = rig.client.getContactPoints(rig.body, rig.brick_id)
            post = getattr(rig.hand, "post_link", None)
            n_contacts = (len(pts), sum(pt[3] == post for pt in pts))
            carry(rig)
            drift = pose_change(X0, rig.X_EO()) if held(rig) else None
        costs = {ph: rig.cost(ph) for ph in ("free", "hold")}
        out.append((ok and drift is not None, pose, drift, costs, n_contacts))
        rig.close()
        if verbose:
            d = "dropped" if drift is None else f"drift {drift[0]:.3f} mm {drift[1]:.3f} deg"
            per = ", ".join(f"{ph} {c / t:.2f}" for ph, (c, t) in costs.items() if t > 0)
            print(
                f"  {kind} draw {i:2d}: dx {off[0] * 1e3:6.1f} mm dy {off[1] * 1e3:6.1f} mm "
                f"yaw {np.degrees(off[2]):6.1f} deg: closed {ok}, {d}, "
                f"{n_contacts[0]} contacts ({n_contacts[1]} post), CPU s/s {per}",
                flush=True,
            )
    return out


def report_noise(kind, rows_, row, hand_params=None):
    n = len(rows_)
    g = sum(r[0] for r in rows_)
    row(f"{kind}: grasped and carried under the paper's noise", 100 * g / n, f"of {n} draws", "%")
    poses = np.array([r[1] for r in rows_ if r[0]])
    if len(poses):
        for i, name in enumerate(("dx mm", "dy mm", "dz mm", "yaw deg", "tilt deg")):
            v = poses[:, i]
            print(
                f"  {kind}: in-hand pose after closing, {name:8s} median {np.median(v):8.3f} "
                f"sd {v.std():7.3f}  5-95 % [{np.percentile(v, 5):8.3f}, {np.percentile(v, 95):8.3f}]"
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
    hp = hand_params or (SOFT_HAND if kind == "soft" else HARD_GRIPPER)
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
