"""Pixel polylines of the model's curves (no drawing): line-image conics (eq. 9-11), visible arcs
of lines (eq. 3-4, 7), metric circles, sampled to a chord tolerance, clipped and bounded.

All pixel coordinates are subpixel floats; points that are NaN or farther than one image size
outside the image are dropped (the polyline is broken there), so they are safe to convert to the
fixed point of :mod:`.draw`. The full conic of a normal n is sampled as the image of the great
circle ``n . d = 0`` of directions (eq. 7), exact when ``n_z -> 0``.

Every central camera of the project is drawn: the paper's
:class:`~paraservo_viz.core.camera.ParaCatadioptricCamera` (metric image units, a_p) and the
:class:`~paraservo_viz.core.unified.UnifiedCamera` (normalised undistorted image units; its
distortion, if any, is applied by ``metric_to_pixel``). Both see a band of angles from +Z, which
images as circles about the centre in those units (:func:`field_radii`): a direction at angle
theta from +Z images at ``r = sin(theta)/(cos(theta) + xi)`` (``a_p tan(theta/2)`` for the paper's
camera, its xi = 1 case scaled by a_p).
"""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..core.arcs import arc_basis, arc_directions, segment_phi_range, visible
from ..core.kernels import FloatArray
from ..core.lines import MIN_DISTANCE
from ..core.se3 import cross
from ..core.unified import CentralCamera, UnifiedCamera, distortion_jacobian
from ..core.unified_features import unified_line_conic
from ..sensors import feature_normals

if TYPE_CHECKING:
    from ..sim import Trajectory

#: Bisection steps refining where a line's arc enters / leaves the mirror field (2^-10 of a step).
_BISECTION_STEPS = 10


def mean_focal_px(camera: CentralCamera) -> float:
    """Geometric-mean focal length sqrt(fx fy) [px per metric unit]."""
    return float(np.sqrt(camera.K[0, 0] * camera.K[1, 1]))


def image_bound_radius(camera: CentralCamera) -> float:
    """Metric radius of a disc containing the whole image (its corners), with a 3% margin."""
    w, h = camera.image_size
    corners = np.array([[-0.5, -0.5], [w - 0.5, -0.5], [-0.5, h - 0.5], [w - 0.5, h - 0.5]])
    r = np.linalg.norm(camera.pixel_to_metric(corners), axis=-1)  # NaN where a distortion cannot be undone
    return 1.03 * float(np.max(r)) if np.isfinite(r).all() else 1.03 * _unified_max_radius(camera)


def chord_px(min_radius_px: float, tolerance_px: float) -> float:
    """Longest chord [px] of a curve of curvature radius >= ``min_radius_px`` that stays within
    ``tolerance_px`` of it (sagitta ``c^2 / (8 R)``), in [1, 16] px."""
    return float(np.clip(np.sqrt(8.0 * max(tolerance_px, 1e-4) * max(min_radius_px, 1e-9)), 1.0, 16.0))


def conic_chord_px(camera: CentralCamera, tolerance_px: float) -> float:
    """:func:`chord_px` for conics: eq. (10) circles have a metric radius ``a_p |n|/|n_z| >= a_p``,
    so in pixels a curvature radius >= ``a_p f_min^2 / f_max`` (K maps circles to ellipses;
    f_min, f_max the singular values of K's 2x2 block)."""
    K = camera.K
    bound = _conic_radius_bound(camera)
    return _conic_chord(float(K[0, 0]), float(K[0, 1]), float(K[1, 1]), bound, float(tolerance_px))


def _conic_radius_bound(camera: CentralCamera) -> float:
    """A lower bound of the curvature radius of line images in image units: a_p for the paper's
    circles; for the unified model the conics are flattest at xi = 0 (straight lines) and as round as
    a_p = 1 circles at xi = 1: the bound ``0.5 min(1, 1/xi)`` (half the horizon radius) is used."""
    if isinstance(camera, UnifiedCamera):
        return 0.5 * min(1.0, 1.0 / camera.xi) if camera.xi > 0 else 0.5
    return camera.a_p


@functools.lru_cache(maxsize=64)
def _conic_chord(fx: float, skew: float, fy: float, a_p: float, tolerance_px: float) -> float:
    f = np.linalg.svd(np.array([[fx, skew], [0.0, fy]]), compute_uv=False)
    return chord_px(a_p * f[-1] ** 2 / f[0], tolerance_px)


def _sample_count(camera: CentralCamera, radius: float, span: float, chord: float) -> int:
    """Samples over ``span`` rad of a great circle so that chords imaged within metric ``radius``
    are at most ``chord`` px: the scale of eq. (3) is ``a_p / (1 + d_z)`` per radian, at most
    ``a_p (1 + rho^2)/2`` with ``rho = radius / a_p``."""
    if isinstance(camera, UnifiedCamera):
        px_per_rad = float(np.max(np.abs(camera.K[:2, :2]).sum(axis=1))) * _unified_rad_scale(camera, radius)
    else:
        rho = radius / camera.a_p
        px_per_rad = float(np.max(np.abs(camera.K[:2, :2]).sum(axis=1))) * camera.a_p * (1.0 + rho * rho) / 2.0
    return int(np.clip(np.ceil(span * px_per_rad / max(chord, 0.25)), 16, 20000))


#: Angles from +Z [rad] at which the unified model's image scale is tabulated (:func:`_unified_rad_scale`).
_THETA = np.linspace(0.0, np.pi, 721)


def _unified_table(camera: UnifiedCamera) -> tuple[FloatArray, FloatArray]:
    """Normalised radius ``r = sin t/(cos t + xi)`` and the larger of the radial and tangential
    scales ``(1 + xi cos t)/(cos t + xi)^2``, ``1/(cos t + xi)`` [per rad] at the tabulated angles
    (NaN past the model's limit), times the distortion's largest stretch near that radius."""
    xi = camera.xi
    c = np.cos(_THETA)
    with np.errstate(divide="ignore", invalid="ignore"):
        den = np.where(c + xi > 1e-9, c + xi, np.nan)
        if xi > 1.0:
            den = np.where(1.0 + xi * c > 1e-9, den, np.nan)
        r = np.sin(_THETA) / den
        scale = np.maximum((1.0 + xi * c) / (den * den), 1.0 / den)
    if camera.distorted:
        J = distortion_jacobian(np.stack([np.nan_to_num(r), np.zeros_like(r)], -1), camera.distortion)
        scale = scale * np.linalg.norm(J, ord=2, axis=(-2, -1))
    return r, scale


def _unified_rad_scale(camera: UnifiedCamera, radius: float) -> float:
    """The largest image scale [normalised units per rad] of directions imaged within ``radius``."""
    r, scale = _unified_table(camera)
    inside = np.isfinite(r) & (r <= radius)
    return float(np.max(scale[inside])) if inside.any() else 1.0


def _unified_max_radius(camera: UnifiedCamera) -> float:
    """The largest normalised radius the model images (the image of its limit, capped at 1e3)."""
    r, _ = _unified_table(camera)
    return float(min(np.nanmax(r), 1e3))


def field_radii(camera: CentralCamera) -> tuple[float, float, float]:
    """(rim, blind centre, horizon) radii in image units of the camera's field: the paper's
    ``rim_radius``, ``blind_radius``, ``a_p``; for the unified model the images of ``field_deg``,
    ``blind_deg`` (``r = sin t/(cos t + xi)``) and of the horizon, ``1/xi`` (inf for xi = 0)."""
    if isinstance(camera, UnifiedCamera):
        xi = camera.xi

        def radius(deg: float) -> float:
            t = np.radians(deg)
            return float(np.sin(t) / (np.cos(t) + xi))

        return radius(camera.field_deg), radius(camera.blind_deg), (1.0 / xi if xi > 0 else float("inf"))
    return camera.rim_radius, camera.blind_radius, camera.a_p


def plane_direction(n: ArrayLike) -> FloatArray:
    """A unit vector of each interpretation plane ``n . X = 0`` (eq. 7): ``e_z x n`` normalised
    (the plane's horizon direction), or e_x when n is along the mirror axis; (N, 3) -> (N, 3)."""
    n = np.asarray(n, dtype=float)
    v = cross(np.broadcast_to([0.0, 0.0, 1.0], n.shape), n)
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    small = ~(norm > 1e-12 * np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-300))
    return np.where(small, np.array([1.0, 0.0, 0.0]), v / np.where(small, 1.0, norm))


def drawable_lines(n: ArrayLike, u: ArrayLike | None = None) -> NDArray[np.bool_]:
    """Lines whose image is defined: finite n (and u), |n| >= MIN_DISTANCE (not through the focus)."""
    n = np.asarray(n, dtype=float)
    ok = np.all(np.isfinite(n), axis=-1) & (np.linalg.norm(np.nan_to_num(n), axis=-1) >= MIN_DISTANCE)
    if u is not None:
        u = np.asarray(u, dtype=float)
        ok &= np.all(np.isfinite(u), axis=-1) & (np.linalg.norm(np.nan_to_num(u), axis=-1) > 0.5)
    return ok


# ---- polylines: runs, bounds, fixed point -----------------------------------------------------
#: A list of pixel polylines (M_k, 2), or an array (D, k, 2) of D polylines of k points each.
Polylines = list[FloatArray]


def _true_runs(mask: NDArray[np.bool_]) -> list[tuple[int, int]]:
    """[start, stop) index ranges of the runs of True in a 1-D mask."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], mask.astype(np.int8), [0]])))
    return list(zip(edges[::2].tolist(), edges[1::2].tolist()))


def _runs(points: FloatArray, keep: NDArray[np.bool_], closed: bool = False) -> Polylines:
    """Split a sampled curve (M, 2) into the maximal runs where ``keep`` holds (>= 2 points).

    ``closed``: the samples go round a closed curve (no repeated end point); a run through the
    seam is joined, and a curve kept entirely is returned closed (first point repeated).
    """
    keep = np.asarray(keep, dtype=bool)
    if not keep.any():
        return []
    if closed:
        if keep.all():
            return [np.concatenate([points, points[:1]])]
        start = int(np.argmin(keep))  # first dropped sample: no run crosses the seam after rolling
        points, keep = np.roll(points, -start, axis=0), np.roll(keep, -start)
    elif keep.all():
        return [points] if len(points) >= 2 else []
    return [points[a:b] for a, b in _true_runs(keep) if b - a >= 2]


def _in_bounds(camera: CentralCamera, uv: FloatArray) -> NDArray[np.bool_]:
    """Finite pixels at most one image size outside the image (safe for int32 fixed point)."""
    w, h = camera.image_size
    m = float(max(w, h))
    with np.errstate(invalid="ignore"):
        x, y = uv[..., 0], uv[..., 1]
        return (x > -m) & (x < w + m) & (y > -m) & (y < h + m)  # NaN compares False


def bounded_runs(camera: CentralCamera, polylines: Polylines) -> Polylines:
    """Break polylines where points are NaN or far outside the image."""
    out: Polylines = []
    for p in polylines:
        out.extend(_runs(p, _in_bounds(camera, p)))
    return out


# ---- curves of the model ----------------------------------------------------------------------
def metric_circle(camera: CentralCamera, radius: float, tolerance_px: float = 0.05) -> FloatArray:
    """Closed pixel polyline of the metric circle of ``radius`` about the image centre (K applied)."""
    f = np.linalg.svd(camera.K[:2, :2], compute_uv=False)
    chord = chord_px(radius * f[-1] ** 2 / f[0], tolerance_px)
    m = int(np.clip(np.ceil(2 * np.pi * radius * f[0] / chord), 24, 20000))
    a = np.linspace(0.0, 2 * np.pi, m + 1)
    return camera.metric_to_pixel(radius * np.stack([np.cos(a), np.sin(a)], axis=-1))


def conic_polylines(
    camera: CentralCamera, n: ArrayLike, radius: float | None = None, tolerance_px: float = 0.05
) -> list[Polylines]:
    """Pixel polylines of the full conic (eq. 9-11) of each normal n (N, 3), clipped to the metric
    disc of ``radius`` (default: the whole image, :func:`image_bound_radius`).

    Sampled as the images of the great circle of directions ``d`` with ``n . d = 0`` (eq. 7);
    exact for every n_z including 0 (a straight line through the centre). Lines with an undefined
    normal (NaN, zero) give no polyline. Returns one list of runs per line.
    """
    n = np.atleast_2d(np.asarray(n, dtype=float))
    radius = image_bound_radius(camera) if radius is None else float(radius)
    ok = drawable_lines(n)
    out: list[Polylines] = [[] for _ in range(len(n))]
    if not ok.any():
        return out
    m = _sample_count(camera, radius, 2 * np.pi, conic_chord_px(camera, tolerance_px))
    nn = n[ok]
    theta = np.broadcast_to(np.linspace(-np.pi, np.pi, m, endpoint=False), (len(nn), m))
    xy = camera.project_metric(arc_directions(nn, plane_direction(nn), theta))
    uv = camera.metric_to_pixel(xy)
    with np.errstate(invalid="ignore"):
        keep = (np.sum(xy * xy, axis=-1) <= radius * radius) & _in_bounds(camera, uv)  # NaN (-Z) is False
    for k, i in enumerate(np.flatnonzero(ok)):
        out[i] = _runs(uv[k], keep[k], closed=True)
    return out


def _refine_borders(
    camera: CentralCamera,
    n: FloatArray,
    u: FloatArray,
    lo: FloatArray,
    hi: FloatArray,
    lo_visible: NDArray[np.bool_],
) -> FloatArray:
    """Bisection of the arc angle where ``camera.ray_visible`` changes between ``lo`` and ``hi``
    (one per row of n, u); returns the angle on the visible side, within 2^-10 of ``hi - lo``."""
    lo, hi = lo.copy(), hi.copy()
    e0, _ = arc_basis(n, u)  # once, not at each step
    for _ in range(_BISECTION_STEPS):
        mid = 0.5 * (lo + hi)
        same = camera.ray_visible(arc_directions(n, u, mid[:, None], e0))[:, 0] == lo_visible
        lo = np.where(same, mid, lo)
        hi = np.where(same, hi, mid)
    return np.where(lo_visible, lo, hi)


def _arc_runs(
    camera: CentralCamera, n: FloatArray, u: FloatArray, phi: FloatArray
) -> tuple[NDArray[np.int64], list[FloatArray]]:
    """Visible runs of the sampled arc angles ``phi`` (N, M) of lines (n, u): the line index of
    each run and its angles, extended by the exact border angles (bisection) where the run ends
    inside the sampled range."""
    vis = camera.ray_visible(arc_directions(n, u, phi))
    M = phi.shape[1]
    runs = [(k, a, b) for k in range(len(n)) for a, b in _true_runs(vis[k])]
    starts = [(k, a - 1) for k, a, _ in runs if a > 0]  # invisible sample a-1, visible a
    ends = [(k, b - 1) for k, _, b in runs if b < M]  # visible sample b-1, invisible b
    req = np.array(starts + ends, dtype=np.int64).reshape(-1, 2)
    border: dict[tuple[int, int], float] = {}
    if len(req):
        k, j = req[:, 0], req[:, 1]
        lo_vis = np.arange(len(req)) >= len(starts)
        ang = _refine_borders(camera, n[k], u[k], phi[k, j], phi[k, j + 1], lo_vis)
        border = {(int(a), int(b)): float(x) for a, b, x in zip(k, j, ang)}
    phis = []
    for k, a, b in runs:
        head = [border[(k, a - 1)]] if a > 0 else []
        tail = [border[(k, b - 1)]] if b < M else []
        phis.append(np.concatenate([head, phi[k, a:b], tail]))
    return np.array([r[0] for r in runs], dtype=np.int64), phis


def line_arc_polylines(
    camera: CentralCamera,
    n: ArrayLike,
    u: ArrayLike,
    segments_c: ArrayLike | None = None,
    tolerance_px: float = 0.05,
    jitter_px: float = 0.0,
    rng: np.random.Generator | None = None,
) -> list[Polylines]:
    """Pixel polylines of the part of each line the mirror sees (its visible arc).

    Directions ``d(phi) = cos(phi) e0 + sin(phi) u`` (``measurement.arc_directions``), ``phi`` in
    [-pi/2, pi/2] (the end points are the vanishing directions -u and u), or the segment's range
    for finite segments ``segments_c`` (N, 2, 3) camera-frame end points (a NaN row: an infinite
    line, its whole arc, :func:`~paraservo_viz.core.arcs.segment_phi_range`); kept where
    ``camera.ray_visible``, with the border points refined by bisection so the arc ends on the
    rim / blind circle; projected by eq. (3)-(4) + K. ``jitter_px`` adds uniform noise in
    [-jitter_px, jitter_px] px to every vertex (the paper's Section 4 pixel noise applied to the
    drawn curve). Returns one list of runs per line (empty when nothing is visible).
    """
    n = np.atleast_2d(np.asarray(n, dtype=float))
    u = np.atleast_2d(np.asarray(u, dtype=float))
    out: list[Polylines] = [[] for _ in range(len(n))]
    ok = drawable_lines(n, u)
    if segments_c is not None:  # NaN rows: the infinite lines of a mix, their whole arc
        seg = np.asarray(segments_c, dtype=float).reshape(len(n), 2, 3)
        whole = np.isnan(seg[:, 0, 0]) | np.isnan(seg[:, 1, 0])
        ok &= whole | np.all(np.isfinite(seg), axis=(-1, -2))
    if not ok.any():
        return out
    idx = np.flatnonzero(ok)
    pr = None if segments_c is None else segment_phi_range(n[idx], u[idx], seg[idx, 0], seg[idx, 1])
    seen = visible(camera, n[idx], u[idx], pr)  # closed form: skip lines with nothing to draw
    idx, pr = idx[seen], (None if pr is None else pr[seen])
    if not len(idx):
        return out
    nn, uu = n[idx], u[idx]
    m = _sample_count(camera, field_radii(camera)[0], np.pi, conic_chord_px(camera, tolerance_px))
    if pr is None:
        phi = np.broadcast_to(np.linspace(-0.5 * np.pi, 0.5 * np.pi, m), (len(idx), m))
    else:
        phi = pr[:, :1] + (pr[:, 1:] - pr[:, :1]) * np.linspace(0.0, 1.0, m)
    line_of, phis = _arc_runs(camera, nn, uu, phi)
    if not phis:
        return out
    sizes = [len(p) for p in phis]
    which = np.repeat(line_of, sizes)
    uv = camera.project(arc_directions(nn[which], uu[which], np.concatenate(phis)[:, None])[:, 0])
    if jitter_px > 0:
        uv = uv + (rng if rng is not None else np.random.default_rng()).uniform(-jitter_px, jitter_px, size=uv.shape)
    inside = _in_bounds(camera, uv)
    stops = np.cumsum(sizes)
    for k, b, size in zip(line_of, stops, sizes):
        out[idx[k]].extend(_runs(uv[b - size : b], inside[b - size : b]))
    return out


def elevation_radius(camera: CentralCamera, elevation: float) -> float:
    """Image radius of the directions at ``elevation`` [rad] above the plane Z = 0: eq. (3) gives
    ``a_p cos(e)/(1 + sin(e)) = a_p tan(pi/4 - e/2)``; the unified model ``cos(e)/(sin(e) + xi)``
    (NaN where ``sin(e) + xi <= 0``: no image)."""
    if isinstance(camera, UnifiedCamera):
        den = np.sin(elevation) + camera.xi
        return float(np.cos(elevation) / den) if den > 0 else float("nan")
    return camera.a_p * float(np.tan(0.25 * np.pi - 0.5 * elevation))


def feature_scale(camera: CentralCamera) -> float:
    """The a_p of the camera's ratio features ``s = (n_x, n_y)/(a_p n_z)``: the paper's a_p [m],
    1 for the unified model (its features are ``(n_x, n_y)/n_z``)."""
    return 1.0 if isinstance(camera, UnifiedCamera) else camera.a_p


def trajectory_normals(camera: CentralCamera, trajectory: Trajectory) -> FloatArray:
    """The interpretation-plane normals (K, N, 3) of a run's recorded features, whatever its
    sensor (:func:`~paraservo_viz.sensors.feature_normals` of its ``feature_units``; the paper's
    features with the ``a_p`` of ``camera``): what the trails of past conics are drawn from."""
    return feature_normals(trajectory.feature_units, trajectory.s, feature_scale(camera), trajectory.feature_kind)


def conic_centres_px(camera: CentralCamera, s: ArrayLike) -> FloatArray:
    """Pixel centres of the conics of features s (..., 2). The paper's camera: ``K (a_p^2 s, 1)``,
    the metric centre of eq. (10) is ``a_p (n_x, n_y)/n_z = a_p^2 s`` (``features.conic_circle``,
    eq. 17). The unified model: the conic's own centre (:func:`normal_conic_centres_px` of the
    normal ``(s, 1)``)."""
    s = np.asarray(s, dtype=float)
    if isinstance(camera, UnifiedCamera):
        return normal_conic_centres_px(camera, np.concatenate([s, np.ones(s.shape[:-1] + (1,))], axis=-1))
    return camera.metric_to_pixel(camera.a_p * camera.a_p * s)


def normal_conic_centres_px(camera: CentralCamera, n: ArrayLike) -> FloatArray:
    """Pixel centres of the conics of normals n (..., 3). The paper's camera: eq. (10)'s circle
    centre ``a_p (n_x, n_y)/n_z``. The unified model: the centre ``-A^-1 b`` of Omega
    (``A`` its 2x2 block, ``b`` its last column's first two entries; = ``(n_x, n_y)/n_z`` at xi = 1),
    NaN where the conic has none (a parabola, or a straight line at xi = 0: ``det A = 0``)."""
    n = np.asarray(n, dtype=float)
    if not isinstance(camera, UnifiedCamera):
        return camera.metric_to_pixel(camera.a_p * n[..., :2] / n[..., 2:3])
    W = unified_line_conic(n, camera.xi)
    a, b, d = W[..., 0, 0], W[..., 0, 1], W[..., 1, 1]
    bx, by = W[..., 0, 2], W[..., 1, 2]
    det = a * d - b * b
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = np.abs(det) > 1e-12 * np.maximum(a * a + d * d, 1e-300)
        det = np.where(scale, det, np.nan)
        centre = np.stack([-(d * bx - b * by) / det, -(a * by - b * bx) / det], axis=-1)
    return camera.metric_to_pixel(centre)
