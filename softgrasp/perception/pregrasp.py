"""Algorithm 1 of the paper: pre-grasp localization of objects standing on a table.

For every PlaneSeg segment and every model: ICP from the segment's centre at every in-plane
rotation step Delta about the table normal (starts over 360 deg / the model's symmetry order
about z), keep the pose of highest likelihood; report it when the likelihood exceeds tau_l.

The object stands on the plane, so the starts are refined first in the three table degrees of
freedom (x, y, theta), all starts in one batched solve, and the winner is then polished in 6-DoF.
Poses are X_WO (world frame) when the frame has ``X_WC``, else X_CO (camera frame).
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass

import cv2
import numpy as np

from ..errors import InputError
from ..geometry import invert, se3, transform_points
from ..io import Frame
from ..models import PLAUSIBLE_EXTENT
from .icp import (
    DepthView,
    IcpParams,
    LikelihoodParams,
    ModelSurface,
    in_plane_starts,
    likelihood,
    planar_pose,
    prepare,
    subsample,
    table_icp,
)
from .planeseg import PerceptionError, PlaneSegParams, PlaneSegResult, Segment, plane_seg

#: The paper's tau_l: detections below this likelihood are dropped.
DEFAULT_MIN_LIKELIHOOD = 0.5
DEFAULT_STEP_DEG = 10.0


@dataclass
class Detection:
    """An object found on the table: model name and index in the model list, pose ``X`` (X_WO when
    ``frame`` is "world", X_CO when "camera"), likelihood in [0, 1], and the segment it explains."""

    model: str
    model_index: int
    X: np.ndarray
    frame: str
    likelihood: float
    segment_index: int = -1
    fit: float = 0.0  # f_seg: share of the segment explained
    coverage: float = 0.0  # f_model: share of the visible model surface confirmed


@dataclass
class Hypotheses:
    """The ICP runs of Algorithm 1 for one segment and model (kept for inspection): the start angle
    of every run (rad, about the table normal), its converged pose X_RO and its likelihood."""

    segment_index: int
    model_index: int
    theta0: np.ndarray
    X: np.ndarray
    likelihood: np.ndarray
    rest: int = 0  # index of the model's resting pose (``ModelSurface.rest_rotations``)


class Detections(list):
    """The detections (a list), plus ``reason`` (why the list is empty, else None), ``timings_ms``,
    the PlaneSeg result ``planeseg`` and, on request, every ICP run as ``hypotheses``."""

    def __init__(
        self,
        items=(),
        reason: str | None = None,
        timings_ms: dict | None = None,
        planeseg: PlaneSegResult | None = None,
        hypotheses: list | None = None,
    ):
        super().__init__(items)
        self.reason = reason
        self.timings_ms = timings_ms or {}
        self.planeseg = planeseg
        self.hypotheses = hypotheses or []
        self.skipped: list[
            tuple[int, str]
        ] = []  # (segment index, why) for segments no model can be


@dataclass(frozen=True)
class LocalizeParams:
    """Settings of Algorithm 1 besides Delta and tau_l."""

    planeseg: PlaneSegParams = PlaneSegParams()
    icp: IcpParams = IcpParams()
    likelihood: LikelihoodParams = LikelihoodParams()
    size_margin: float = 0.010  # a segment may exceed the model's footprint/height by this (m)
    min_points: int = 40  # smaller segments are skipped before ICP ...
    min_point_fraction: float = 0.08  # ... and those with fewer than this share of the points the
    # model would give at the segment's distance (see expected_points)
    polish_top: int = 1  # best planar hypotheses polished (height free) per model ...
    polish_floor: float = 0.5  # ... when the best planar likelihood reaches this share of tau_l
    # (the polish lifts a likelihood by at most 0.09 on the real set and simulated scenes, so a
    # planar hypothesis below half of tau_l cannot reach it; 0: polish always)
    all_rests: bool = True  # search every resting pose of a mesh; False: only its file's z up
    duplicate_distance: float = 0.005  # one object: same model, origins closer than this (m) ...
    duplicate_share: float = 0.5  # ... or than this share of the model's smallest extent (two
    # solid copies of one model cannot stand closer than about half their thinnest width)


#: Depth with readings at fewer than this share of the pixels is refused, and below
#: ``SPARSE_DEPTH_WARN`` it is warned about (a real Kinect frame of a table reads about 80 %).
MIN_VALID_DEPTH = 0.02
SPARSE_DEPTH_WARN = 0.25


def likely_scale(size: float, typical: float = 0.1) -> float:
    """The unit factor (0.001 mm, 0.01 cm, 0.0254 in, 1 m, 1000 km...) that brings a model ``size``
    (in its file's units, already scaled) nearest to a ``typical`` tabletop object size, in metres."""
    factors = (1e-3, 1e-2, 0.0254, 1.0, 10.0, 100.0, 1e3)
    return min(factors, key=lambda f: abs(np.log(size * f / typical)))


def check_model_size(surface, scale: float = 1.0, scene_size: float | None = None) -> None:
    """Warn when a model's extent is implausible for a tabletop object (``models.PLAUSIBLE_EXTENT``)
    or, given ``scene_size`` (metres, the largest segment of a scene), far from what stands there;
    the warning names the likely ``--model-scale``."""
    pts = surface.points if hasattr(surface, "points") else surface.vertices
    size = float(np.ptp(pts, axis=0).max())
    lo, hi = PLAUSIBLE_EXTENT
    typical = scene_size if scene_size else 0.1
    if lo <= size <= hi and (scene_size is None or size < 30 * scene_size):
        return
    f = likely_scale(size, typical)
    units = {1e-3: "millimetres", 1e-2: "centimetres", 0.0254: "inches"}.get(f)
    hint = (
        f"is it in {units}? likely scale {scale * f:g} (--model-scale {scale * f:g})"
        if units
        else f"likely scale {scale * f:g} (--model-scale {scale * f:g})"
        if f != 1.0
        else "check the model's units"
    )
    where = f"; the largest object on the table is {scene_size:.3g} m" if scene_size else ""
    warnings.warn(
        f"model {surface.name!r} is {size:.4g} m across{where}: implausible for a tabletop "
        f"object; {hint}",
        stacklevel=2,
    )


def footprint(seg_T: np.ndarray) -> tuple[np.ndarray, float]:
    """The area centroid (2,) of the convex hull of a segment's table-frame points projected on the
    table, and the hull's diameter (metres). Unlike the point centroid, the hull's centre is not
    pulled towards the faces the camera happens to see."""
    xy = seg_T[:, :2]
    if len(xy) < 3:
        return xy.mean(axis=0), float(np.ptp(xy, axis=0).max())
    # OpenCV's 2-D hull (indices, so the vertices keep their float64 values): many times faster
    # than Qhull on tens of thousands of points
    idx = cv2.convexHull(xy.astype(np.float32), returnPoints=False)
    hull = xy[np.asarray(idx).ravel()]
    if len(hull) < 3:
        return xy.mean(axis=0), float(np.ptp(xy, axis=0).max())
    a, b = hull, np.roll(hull, -1, axis=0)
    cross = a[:, 0] * b[:, 1] - b[:, 0] * a[:, 1]
    area = cross.sum() / 2
    centre = (
        ((a + b) * cross[:, None]).sum(axis=0) / (6 * area)
        if abs(area) > 1e-12
        else hull.mean(axis=0)
    )
    diameter = float(np.sqrt(((hull[:, None] - hull[None]) ** 2).sum(-1).max()))
    return centre, diameter


def segment_size_check(
    seg_T: np.ndarray, diameter: float, surface: ModelSurface, margin: float
) -> str | None:
    """Why a segment (table-frame points, footprint diameter in metres) cannot be the model, or None:
    its footprint is wider than the model's, or it rises higher than the model stands."""
    top = float(seg_T[:, 2].max())
    if top > surface.height + margin:
        return f"{top * 1e3:.0f} mm high, {surface.name} stands {surface.height * 1e3:.0f} mm"
    if diameter > 2 * surface.radius_xy + margin:
        return f"{diameter * 1e3:.0f} mm across, {surface.name} at most {2 * surface.radius_xy * 1e3:.0f} mm"
    return None


def expected_points(surface: ModelSurface, distance: float, fx: float) -> float:
    """Points an unoccluded model yields at ``distance`` metres from a camera of focal length fx (px):
    half its outer surface facing the camera, one point per pixel, foreshortening ignored (an upper
    bound, so the share test only drops segments far too small to be the model)."""
    return 0.5 * surface.area * (fx / distance) ** 2


def _rest_check(seg, surf, view, p, seg_T, diameter) -> str | None:
    """Why a segment cannot be the model in one resting pose (its size, or too few points for it
    at its distance), or None."""
    why = segment_size_check(seg_T, diameter, surf, p.size_margin)
    if why is None:
        dist = float(np.linalg.norm(seg.centroid - view.X_RC[:3, 3]))
        need = p.min_point_fraction * expected_points(surf, dist, float(view.K[0, 0]))
        if len(seg.points) < need:
            why = f"{len(seg.points)} points, {surf.name} would give at least {need:.0f} here"
    return why


def _planar(surfs, ps, view, step_deg, p, seg_T, centre, keep_all):
    """The planar stage of Algorithm 1 on one segment for one model in several resting poses
    (``surfs``: views of one grid, see ``ModelSurface.rotated``), all run in one batch: per pose
    (starts, their converged states (x, y, z, theta) in T, X_RO of the pose's frame, likelihoods)."""
    starts = [
        in_plane_starts(np.array([centre[0], centre[1], -v.z_min]), step_deg, v.z_order)
        for v in surfs
    ]
    group = np.concatenate([np.full(len(st), g) for g, st in enumerate(starts)])
    base = surfs[0] if surfs[0].grid_R is None else surfs[0].grid_source
    s, _, group = table_icp(
        subsample(seg_T, p.icp.max_points),
        base,
        np.concatenate(starts),
        p.icp.planar_schedule,
        cauchy=p.icp.cauchy,
        prune_after=None if keep_all else p.icp.prune_after,
        keep=p.icp.keep,
        coarse_stride=p.icp.coarse_stride,
        views=surfs,
        group=group,
    )
    X_RO = np.stack([ps.X_RT @ planar_pose(si) for si in s])
    # One likelihood for all: a pose's X_RO of its view is X_RO @ se3(grid_R) of the grid's source.
    to_base = np.stack([se3(np.eye(3) if v.grid_R is None else v.grid_R) for v in surfs])
    pts_R = transform_points(ps.X_RT, subsample(seg_T, p.icp.max_points_rank))
    l, _, _ = likelihood(pts_R, base, X_RO @ to_base[group], view, p.likelihood)
    return [(starts[g], s[group == g], X_RO[group == g], l[group == g]) for g in range(len(surfs))]


def _polish(seg, surf, ps, view, p, seg_T, states):
    """The polish of planar states (K, 4) with the height free: (X_RO, likelihoods, f_seg, f_model)."""
    s2, _ = table_icp(
        subsample(seg_T, p.icp.max_points_full),
        surf,
        states,
        p.icp.polish_schedule,
        free_z=True,
        cauchy=p.icp.cauchy,
        exact_last=p.icp.polish_exact,
    )
    X2 = np.stack([ps.X_RT @ planar_pose(si) for si in s2])
    l2, fs, fm = likelihood(seg.points, surf, X2, view, p.likelihood)
    return X2, l2, fs, fm


def localize_segment(
    seg: Segment,
    surfaces: list[ModelSurface],
    ps: PlaneSegResult,
    view: DepthView,
    step_deg: float,
    params: LocalizeParams,
    keep: list | None = None,
    seg_index: int = -1,
    min_likelihood: float = 0.0,
) -> tuple[int, np.ndarray, float, float, float] | str:
    """Best (model index, X_RO, likelihood, f_seg, f_model) over the models for one segment, or why
    no model can be the segment.

    Per model and resting pose (``ModelSurface.rest_rotations``; the blocks have one): batched
    table-constrained ICP (x, y, theta) from every in-plane start, pruned to the
    distinct best after a few iterations; the likelihood of the survivors. Per model, the
    ``polish_top`` best of them over all its resting poses are polished with the height free
    (x, y, z, theta; the tilt stays the table's, which the plane fit knows far better than a few
    hundred noisy object points); the best likelihood wins. A model whose best planar
    likelihood stays below ``polish_floor`` times ``min_likelihood`` is not polished: it could not
    be reported.
    """
    p = params
    if len(seg.points) < p.min_points:
        return f"{len(seg.points)} points (< {p.min_points})"
    X_TR = invert(ps.X_RT)
    seg_T = transform_points(X_TR, seg.points)
    centre, diameter = footprint(seg_T)
    best = None
    reasons = []
    for mi, model_surf in enumerate(surfaces):
        rests = model_surf.rest_rotations if p.all_rests else model_surf.rest_rotations[:1]
        fits = {}  # resting poses the segment may be, by the grid their views share
        for k in range(len(rests)):
            if k > 0:  # rule the segment out before preparing the pose, when its size already does
                h, r = model_surf.rest_size(k)
                if float(seg_T[:, 2].max()) > h + p.size_margin or diameter > 2 * r + p.size_margin:
                    reasons.append(f"too large for {model_surf.name} resting on face {k}")
                    continue
            surf = model_surf.rested(k)
            why = _rest_check(seg, surf, view, p, seg_T, diameter)
            if why:
                reasons.append(why)
            else:
                fits.setdefault(id(surf.grid_idx), []).append((k, surf))
        planar = []  # (rest index, its surface, converged states, their likelihoods)
        for pairs in fits.values():
            found = _planar(
                [v for _, v in pairs], ps, view, step_deg, p, seg_T, centre, keep is not None
            )
            for (k, surf), (starts, s, X_RO, l) in zip(pairs, found):
                if keep is not None:  # every start converged (no pruning when hypotheses are kept)
                    keep.append(
                        Hypotheses(seg_index, mi, starts[:, 3].copy(), X_RO @ se3(rests[k]), l, k)
                    )
                planar.append((k, surf, s, l))
        planar.sort(key=lambda e: e[0])
        if not planar:
            continue
        best_planar = max(float(l.max()) for _, _, _, l in planar)
        if best_planar < p.polish_floor * min_likelihood:
            reasons.append(f"planar likelihood {best_planar:.2f} as {model_surf.name}")
            continue
        # The polish_top most likely planar hypotheses over the model's resting poses.
        owner = np.concatenate([np.full(len(l), i) for i, (_, _, _, l) in enumerate(planar)])
        row = np.concatenate([np.arange(len(l)) for _, _, _, l in planar])
        top = np.argsort(-np.concatenate([l for _, _, _, l in planar]))[: p.polish_top]
        for i, (k, surf, s, _) in enumerate(planar):
            mine = row[top[owner[top] == i]]
            if len(mine) == 0:
                continue
            X2, l2, fs, fm = _polish(seg, surf, ps, view, p, seg_T, s[mine])
            to_O = se3(rests[k])  # pose of the model's own frame O from that of its rest frame
            j = int(np.argmax(l2))
            if best is None or l2[j] > best[2]:
                best = (mi, X2[j] @ to_O, float(l2[j]), float(fs[j]), float(fm[j]))
    return best if best is not None else "; ".join(reasons)


def localize(
    frame: Frame,
    models,
    step_deg: float = DEFAULT_STEP_DEG,
    min_likelihood: float = DEFAULT_MIN_LIKELIHOOD,
    params: LocalizeParams = LocalizeParams(),
    keep_hypotheses: bool = False,
) -> Detections:
    """Algorithm 1 on a frame: the objects (``models``: list of ``Model`` or ``ModelSurface``) standing
    on the table, with likelihood above ``min_likelihood``, each segment explained by at most one.

    Raises ``PerceptionError`` when the depth holds no reading or shows no table; an empty table
    gives an empty list whose ``reason`` says why.
    """
    if not models:
        raise InputError("localize needs at least one model")
    if not 0 <= min_likelihood <= 1:
        raise InputError(f"min_likelihood is a likelihood in [0, 1], got {min_likelihood}")
    t0 = time.perf_counter()
    surfaces = [prepare(m) for m in models]
    t1 = time.perf_counter()
    check_depth(frame.depth)
    ps = plane_seg(frame.depth, frame.K, frame.X_WC, params.planeseg)
    t2 = time.perf_counter()
    view = DepthView(
        np.asarray(frame.depth, dtype=np.float32), np.asarray(frame.K, dtype=float), ps.X_RC
    )
    out = Detections(planeseg=ps, reason=ps.reason)
    keep = out.hypotheses if keep_hypotheses else None
    for si, seg in enumerate(ps.segments):
        best = localize_segment(seg, surfaces, ps, view, step_deg, params, keep, si, min_likelihood)
        if isinstance(best, str):
            out.skipped.append((si, best))
            continue
        mi, X, l, fs, fm = best
        if l > min_likelihood:
            out.append(Detection(surfaces[mi].name, mi, X, ps.frame, l, si, fs, fm))
    _merge_duplicates(
        out,
        [
            max(
                params.duplicate_distance, params.duplicate_share * float(np.ptp(s.points, 0).min())
            )
            for s in surfaces
        ],
    )
    t3 = time.perf_counter()
    out.timings_ms = {
        "prepare_models": 1e3 * (t1 - t0),
        "planeseg": 1e3 * (t2 - t1),
        "icp": 1e3 * (t3 - t2),
        "total": 1e3 * (t3 - t0),
    }
    _warn_scale(out, ps, surfaces)
    if not out and out.reason is None:
        n = len(ps.segments)
        out.reason = (
            f"none of the {n} segments matches a model with likelihood > {min_likelihood}"
            + (f" ({len(out.skipped)} could not be any model by size)" if out.skipped else "")
        )
    return out


def _merge_duplicates(out: Detections, distance) -> None:
    """Keep one detection per object: of detections of the same model whose origins lie closer
    than ``distance`` (metres; one number, or one per model) (one object split into several segments, e.g. by an occluder or a band of
    missing depth, each localizing the whole of it), the most likely stays; the others are listed in
    ``out.skipped``."""
    keep: list[Detection] = []
    n = 1 + max((d.model_index for d in out), default=0)
    limit = list(distance) if np.ndim(distance) else [float(distance)] * n
    for d in sorted(out, key=lambda d: -d.likelihood):
        same = next(
            (
                k
                for k in keep
                if k.model_index == d.model_index
                and np.linalg.norm(k.X[:3, 3] - d.X[:3, 3]) < limit[d.model_index]
            ),
            None,
        )
        if same is None:
            keep.append(d)
        else:
            out.skipped.append(
                (d.segment_index, f"the same {d.model} as segment {same.segment_index}")
            )
    if len(keep) < len(out):
        order = {id(d): i for i, d in enumerate(out)}
        out[:] = sorted(keep, key=lambda d: order[id(d)])


def check_depth(depth: np.ndarray) -> None:
    """Refuse depth that is mostly missing (``PerceptionError``), warn when it is sparse."""
    depth = np.asarray(depth)
    share = float(np.count_nonzero(depth > 0)) / max(depth.size, 1)  # NaN compares False
    if 0 < share < MIN_VALID_DEPTH:
        raise PerceptionError(
            f"depth is mostly missing: readings at {100 * share:.2g} % of the "
            f"{depth.shape[1]}x{depth.shape[0]} pixels (at least {100 * MIN_VALID_DEPTH:g} % "
            f"needed); is depth_scale right, or the sensor covered?"
        )
    if 0 < share < SPARSE_DEPTH_WARN:
        warnings.warn(
            f"depth is sparse: readings at {100 * share:.0f} % of the pixels; the table plane "
            f"and the objects may be incomplete",
            stacklevel=3,
        )


def _warn_scale(out: Detections, ps: PlaneSegResult, surfaces) -> None:
    """Warn, with the likely scale, for a model no segment could be because of its size while the
    scene holds segments of a plausible size."""
    if not ps.segments or out:
        return
    X_TR = invert(ps.X_RT)
    scene_size = max(
        float(np.ptp(transform_points(X_TR, s.points), axis=0).max()) for s in ps.segments
    )
    lo, hi = PLAUSIBLE_EXTENT
    for surf in surfaces:
        size = float(np.ptp(surf.points, axis=0).max())
        if lo <= size <= hi and (
            size > 10 * scene_size or size < scene_size / 30
        ):  # else warned at loading
            check_model_size(surf, 1.0, scene_size)
