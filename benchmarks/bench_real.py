"""Algorithm 1 on the real set's frames (640x480, real clutter), one model at a time, against the
pipeline a user would otherwise write with Open3D, on the same frames, in the same run.

    .venv/bin/python benchmarks/bench_real.py [--images N] [--methods ours upright 0.15.0 open3d]

Each (image, model) pair runs in a fresh process, so that every time below includes the model's
preparation (the first call in a process; the disk cache of prepared models is off):
  ours:   softgrasp.perception.pregrasp.localize(frame, [model]) on default settings (every resting
          pose of the mesh searched);
  upright: the same with ``LocalizeParams(all_rests=False)`` (``localize --upright``: the file's z up
          only), the baseline the resting poses' extra cost is measured against;
  0.15.0: ``ours`` with the package as it was at release 0.15.0 (``--baseline-ref``, a commit,
          unpacked from git into a scratch folder), the baseline the speed-ups are measured against;
  Open3D: the frame's points (5 mm voxels), plane RANSAC ``segment_plane``, the points above the plane
          clustered with ``cluster_dbscan``, and per cluster of a plausible size FPFH features +
          ``registration_ransac_based_on_feature_matching``, refined by point-to-plane
          ``registration_icp``; the cluster of highest ICP fitness is its first detection.
Accuracy: ADD-S (and ADD) of the first detection against the ground truth, as a share of the model's
diameter; right when ADD-S < 0.1 d (``experiments.real_set``). Import time is not counted for either.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one core: Open3D and BLAS single-threaded
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ["SOFTGRASP_CACHE_DIR"] = ""  # no disk cache: preparation is paid in every call

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

METHODS = ("ours", "upright", "0.15.0", "open3d")
#: The commit of release 0.15.0 (the last before the speed-ups of issue 28's item 4).
BASELINE_REF = "38d789a"
VOXEL = 0.005  # m, the Open3D pipeline's voxel size (FPFH radius 5 voxels, normals 2)


def _pairs(limit=None):
    from softgrasp import bop
    from softgrasp.experiments.real_set import dataset_dirs

    out = []
    for ds in dataset_dirs():
        for im in bop.load_dataset(ds)[:limit]:
            for obj_id in sorted({g.obj_id for g in im.objects}):
                out.append((str(ds), im.scene_id, im.im_id, obj_id))
    return out


def open3d_pipeline(frame, model, seed: int = 0):
    """The first detection (X_CO 4x4, or None) of the Open3D pipeline described above."""
    import open3d as o3d

    o3d.utility.random.seed(seed)
    reg = o3d.pipelines.registration
    H, W = frame.depth.shape
    v, u = np.nonzero(np.isfinite(frame.depth))
    z = frame.depth[v, u].astype(float)
    K = frame.K
    pts = np.column_stack([(u - K[0, 2]) * z / K[0, 0], (v - K[1, 2]) * z / K[1, 1], z])
    scene = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts)).voxel_down_sample(VOXEL)
    plane, inliers = scene.segment_plane(VOXEL * 2, 3, 300)
    n, d = np.asarray(plane[:3]), plane[3]
    if d < 0:  # normal towards the camera (the origin)
        n, d = -n, -d
    rest = np.asarray(scene.points)
    height = rest @ n + d
    above = rest[(height > VOXEL) & (height < 0.3)]
    objs = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(above))
    labels = np.asarray(objs.cluster_dbscan(eps=2 * VOXEL, min_points=10))
    src = o3d.geometry.PointCloud(
        o3d.utility.Vector3dVector(model.sample_surface(4000, seed)[0])
    ).voxel_down_sample(VOXEL)
    feat = reg.compute_fpfh_feature
    param_n = o3d.geometry.KDTreeSearchParamHybrid(radius=2 * VOXEL, max_nn=30)
    param_f = o3d.geometry.KDTreeSearchParamHybrid(radius=5 * VOXEL, max_nn=100)
    src.estimate_normals(param_n)
    f_src = feat(src, param_f)
    size = float(np.ptp(model.vertices, axis=0).max())
    best = (-1.0, None)
    for lab in range(labels.max() + 1 if len(labels) else 0):
        c = above[labels == lab]
        if len(c) < 30 or np.ptp(c, axis=0).max() > 1.5 * size:
            continue
        tgt = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(c))
        tgt.estimate_normals(param_n)
        tgt.orient_normals_towards_camera_location(np.zeros(3))
        f_tgt = feat(tgt, param_f)
        ransac = reg.registration_ransac_based_on_feature_matching(
            src,
            tgt,
            f_src,
            f_tgt,
            True,
            1.5 * VOXEL,
            reg.TransformationEstimationPointToPoint(False),
            3,
            [reg.CorrespondenceCheckerBasedOnDistance(1.5 * VOXEL)],
            reg.RANSACConvergenceCriteria(100000, 0.999),
        )
        icp = reg.registration_icp(
            src, tgt, VOXEL, ransac.transformation, reg.TransformationEstimationPointToPlane()
        )
        if icp.fitness > best[0]:
            best = (icp.fitness, icp.transformation)
    return None if best[1] is None else np.asarray(best[1])


def one(ds: str, scene_id: int, im_id: int, obj_id: int, method: str) -> dict:
    """Time and first-detection error of one method on one (image, model), this process cold."""
    from softgrasp import bop
    from softgrasp.models import load_model
    from softgrasp.perception.pregrasp import LocalizeParams, localize

    scene = next(
        p for p in bop.scene_dirs(ds) if (int(p.name) if p.name.isdigit() else 0) == scene_id
    )
    im = next(i for i in bop.load_scene(scene) if i.im_id == im_id)
    path = bop.model_path(ds, obj_id)
    import open3d  # noqa: F401  (imports are not timed)

    t0 = time.perf_counter()
    model = load_model(path, 0.001)
    if method in ("ours", "upright", "0.15.0"):
        params = LocalizeParams(all_rests=method != "upright")
        dets = localize(im.frame, [model], params=params)
        X = dets[0].X if dets else None
        timings = dets.timings_ms
    else:
        timings = {}
        X = open3d_pipeline(im.frame, model)
    ms = 1e3 * (time.perf_counter() - t0)
    info = bop.models_info(ds)[obj_id]
    pts = model.sample_surface(1000)[0]
    gts = [g.X_CO for g in im.objects if g.obj_id == obj_id]
    if X is None:
        adds = add = float("inf")
    else:
        adds = min(bop.adds_error(pts, X, g) for g in gts) / info.diameter
        add = min(bop.pose_error(pts, X, g, info) for g in gts) / info.diameter
    import softgrasp

    return {
        "ms": ms,
        "adds_d": adds,
        "add_d": add,
        "right": adds < 0.1,
        "timings_ms": timings,
        "package": str(Path(softgrasp.__file__).resolve().parent),
    }


def main():
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--images", type=int, default=None, help="first N images of each dataset")
    ap.add_argument(
        "--methods",
        nargs="+",
        choices=METHODS,
        default=list(METHODS),
        help="which to run (default all)",
    )
    ap.add_argument(
        "--one", nargs=5, metavar=("DS", "SCENE", "IMAGE", "OBJ", "METHOD"), help=argparse.SUPPRESS
    )
    ap.add_argument(
        "--baseline-ref",
        default=BASELINE_REF,
        help=f"git commit the 0.15.0 row runs (default {BASELINE_REF})",
    )
    args = ap.parse_args()
    if args.one:
        ds, s, i, o, m = args.one
        print(json.dumps(one(ds, int(s), int(i), int(o), m)))
        return
    from tqdm import tqdm

    rows = {m: [] for m in args.methods}
    pairs = _pairs(args.images)
    env = {m: dict(os.environ) for m in rows}
    scratch = tempfile.TemporaryDirectory(prefix="bench_real_")
    if "0.15.0" in rows:  # the package of the baseline commit, imported instead of this checkout's
        root = Path(__file__).resolve().parents[1]
        tar = subprocess.run(
            ["git", "-C", str(root), "archive", args.baseline_ref, "softgrasp"],
            capture_output=True,
            check=True,
        ).stdout
        subprocess.run(["tar", "-x", "-C", scratch.name], input=tar, check=True)
        env["0.15.0"]["PYTHONPATH"] = scratch.name
    for ds, s, i, o in tqdm(pairs, desc="(image, model) pairs, each in fresh processes"):
        for method in rows:
            out = subprocess.run(
                [sys.executable, __file__, "--one", ds, str(s), str(i), str(o), method],
                capture_output=True,
                text=True,
                check=True,
                env=env[method],
            )
            r = json.loads(out.stdout.strip().splitlines()[-1])
            if method == "0.15.0" and not r["package"].startswith(scratch.name):
                raise RuntimeError(f"the 0.15.0 row imported {r['package']}, not the baseline")
            r["pair"] = f"{os.path.basename(ds)}/{s:06d}/{i:06d} obj {o}"
            rows[method].append(r)
    print(
        f"\n{len(pairs)} (image, model) pairs; times include the model's preparation (cold process)"
    )
    print(f"{'pair':34s}" + "".join(f" {m + ' ms':>11s} {'ADD-S/d':>8s}" for m in rows))
    for k, pair in enumerate(r["pair"] for r in next(iter(rows.values()))):
        print(
            f"{pair:34s}"
            + "".join(f" {rs[k]['ms']:11.0f} {rs[k]['adds_d']:8.3f}" for rs in rows.values())
        )
    med = {m: float(np.median([r["ms"] for r in rs])) for m, rs in rows.items()}
    for m, rs in rows.items():
        right = sum(r["right"] for r in rs)
        parts = ""
        if rs[0]["timings_ms"]:  # where Algorithm 1's time goes (medians)
            parts = (
                " ("
                + ", ".join(
                    f"{k} {np.median([r['timings_ms'][k] for r in rs]):.0f}"
                    for k in ("prepare_models", "planeseg", "icp")
                )
                + ")"
            )
        print(
            f"{m:7s}: median {med[m]:6.0f} ms{parts} (target <= 250 ms), right first {right} of "
            f"{len(pairs)} (ADD-S < 0.1 d), median ADD-S {np.median([r['adds_d'] for r in rs]):.3f} d"
        )
    for a in rows:
        for b in rows:
            if a != "ours" and b == "ours":
                print(f"time ratio {a} / ours: {med[a] / med['ours']:.2f}")


if __name__ == "__main__":
    main()
