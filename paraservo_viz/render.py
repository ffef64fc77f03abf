"""Synthetic paracatadioptric image with conic overlays (issue 3), OpenCV + numpy, no viser.

The image is what the camera of paper Section 2.1 sees: pixels ``u = K (x, y, 1)`` of the metric
projection of eq. (3)-(4) (``ParaCatadioptricCamera.project``). It shows

* the mirror field: the usable disc up to the mirror rim (metric radius ``camera.rim_radius``), the
  dark surround outside it and the blind centre (``camera.blind_radius``) where the camera sees its
  own reflection; a faint horizon circle (Z = 0, metric radius ``a_p``) and an optional elevation /
  azimuth grid. Metric circles are drawn through ``metric_to_pixel``, so a K with fx != fy or skew
  gives the right ellipses. This background is computed once per camera and style and cached.
* each 3D line as the exact projection of densely sampled directions of its visible arc
  (``measurement.arc_directions`` masked by ``camera.ray_visible``; the polyline is broken where
  visibility changes and the break points are refined by bisection so arcs end exactly on the rim
  and the blind circle), anti-aliased, one colour per line (:func:`line_colors`).
* overlays: the full conic of eq. (9)-(11) of each line (thin), the desired conic (dashed), the
  conic of the normals fitted from noisy points (``Measurement.n_hat``, dotted) and those points,
  the conic centres (current: dots, desired: rings), the trail of each line's feature point and
  optional faint "ghost" conics along the run (paper Fig. 3(b)), a legend (kept on top of the
  overlays) and a status line.

The full conic of a normal n is drawn as the image of the great circle ``n . d = 0`` of directions
(eq. 7): every point of the circle of eq. (10) is the image of one such direction, and sampling the
directions stays exact when ``n_z -> 0`` (the circle's radius ``a_p |n|/|n_z|`` blows up and it
tends to a straight line through the image centre). Only the directions imaged inside a bounding
disc are kept, so no coordinate is ever huge.

Feature points: ``s = (n_x, n_y)/(a_p n_z)`` (eq. 17) is not an image point; the conic's metric
centre is ``a_p (n_x, n_y)/n_z = a_p^2 s`` (``features.conic_circle``). The trail drawn is the
trail of the conic centres ``K (a_p^2 s, 1)`` [px]; parts of it may lie outside the image (then
they are clipped; in the paper scenario the centres reach 1.8 a_p, beyond the 800 px frame), which
is why :data:`FIGURE_STYLE` also draws ghost conics along the run (off in the default style, which
is tuned for streaming).

All pixel coordinates are subpixel (``cv2`` fixed point with :data:`SHIFT` fractional bits); points
that are NaN or farther than one image size outside the image are dropped (the polyline is broken
there) before the conversion to int32, so no input draws garbage or crashes.
"""

from __future__ import annotations

import colorsys
import functools
import threading
from collections import OrderedDict
from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .camera import ParaCatadioptricCamera
from .features import conic_circle, normals_from_features
from .lines import MIN_DISTANCE
from .measurement import Measurement, arc_directions, segment_phi_range, visible
from .se3 import cross, pose_to_matrix
from .simulation import segments_in_camera

if TYPE_CHECKING:
    from .scenario import Scenario
    from .simulation import Trajectory

FloatArray = NDArray[np.float64]
Image = NDArray[np.uint8]
RGB = tuple[int, int, int]

#: Fractional bits of the fixed-point coordinates given to cv2 (1/16 px).
SHIFT = 4
_SCALE = float(1 << SHIFT)
#: Bisection steps refining where a line's arc enters / leaves the mirror field (2^-10 of a step).
_BISECTION_STEPS = 10
_FONT = cv2.FONT_HERSHEY_SIMPLEX

#: Qualitative palette (RGB) for the first lines: saturated, distinct on a dark grey mirror.
PALETTE: tuple[RGB, ...] = (
    (255, 92, 72),
    (72, 214, 110),
    (72, 156, 255),
    (255, 206, 48),
    (206, 108, 255),
    (0, 222, 222),
    (255, 128, 196),
    (255, 150, 40),
    (170, 236, 64),
    (150, 150, 255),
)


def line_colors(n: int) -> NDArray[np.uint8]:
    """(n, 3) uint8 RGB colours of lines 0..n-1, the same in the image and the 3D scene.

    The first 10 come from :data:`PALETTE`; further ones walk the hue circle by the golden angle.
    """
    out = np.zeros((max(int(n), 0), 3), dtype=np.uint8)
    for i in range(len(out)):
        if i < len(PALETTE):
            out[i] = PALETTE[i]
        else:
            h = (0.03 + 0.618033988749895 * i) % 1.0
            out[i] = np.round(np.array(colorsys.hsv_to_rgb(h, 0.75, 1.0)) * 255)
    return out


@dataclass(frozen=True)
class RenderStyle:
    """How the image looks: colours (RGB 0..255), widths [px], sampling and overlay flags.

    ``curve_tolerance_px`` bounds the distance between the sampled polylines and the true curves
    (chord sagitta, see :func:`chord_px`). ``conic_dim`` / ``ghost_dim`` mix the conic / ghost
    colours towards the mirror grey (0 = pure line colour). ``dash_px`` is the dash length of the
    desired conics, ``dot_px`` that of the dotted fitted conics. ``overlays_inside_rim`` clips
    the conic overlays to the mirror disc instead of the image. ``trail_conics`` ghost conics
    are drawn along the trails (evenly spaced in feature distance, see :func:`_ghost_steps`).
    ``show_*`` switch each element; ``max_noise_dots`` caps the measured points drawn per line.
    Frozen and hashable: it keys the background cache.
    """

    background: RGB = (7, 7, 9)
    mirror_center: RGB = (70, 73, 80)
    mirror_edge: RGB = (38, 40, 46)
    mirror_behind_tint: RGB = (4, 2, 0)
    rim_color: RGB = (128, 130, 138)
    blind_color: RGB = (16, 16, 18)
    blind_ring_color: RGB = (92, 92, 98)
    horizon_color: RGB = (112, 118, 128)
    grid_color: RGB = (58, 62, 70)
    label_color: RGB = (120, 124, 132)
    text_color: RGB = (232, 232, 232)
    show_horizon: bool = True
    show_grid: bool = True
    grid_elevations_deg: tuple[float, ...] = (-60.0, -30.0, 30.0, 60.0)
    grid_azimuth_step_deg: float = 30.0
    show_lines: bool = True
    show_conics: bool = True
    show_desired: bool = True
    show_estimated: bool = True
    show_noise: bool = True
    show_trails: bool = True
    show_feature_points: bool = True
    show_legend: bool = True
    label_lines: bool = True
    trail_conics: int = 0
    line_width: int = 2
    conic_width: int = 1
    conic_dim: float = 0.35
    ghost_dim: float = 0.5
    dot_px: float = 3.0
    dash_px: float = 9.0
    curve_tolerance_px: float = 0.05
    overlays_inside_rim: bool = False
    noise_dot_radius: float = 1.6
    max_noise_dots: int = 120
    font_scale: float = 0.42


#: Style of static figures (CLI ``render --trajectory``): ghost conics along the run, Fig. 3(b).
FIGURE_STYLE = RenderStyle(trail_conics=8)
#: Style of the lines-only image the image features are measured from (1 px lines).
LINES_ONLY_STYLE = RenderStyle(line_width=1)


# ---- small geometric helpers ------------------------------------------------------------------
def _mix(color: ArrayLike, other: ArrayLike, t: float) -> RGB:
    """``(1 - t) color + t other`` as an int RGB tuple."""
    c = (1.0 - t) * np.asarray(color, dtype=float) + t * np.asarray(other, dtype=float)
    return tuple(int(v) for v in np.clip(np.round(c), 0, 255))  # type: ignore[return-value]


def _fpx(camera: ParaCatadioptricCamera) -> float:
    """Geometric-mean focal length sqrt(fx fy) [px per metric unit]."""
    return float(np.sqrt(camera.K[0, 0] * camera.K[1, 1]))


def image_bound_radius(camera: ParaCatadioptricCamera) -> float:
    """Metric radius of a disc containing the whole image (its corners), with a 3% margin."""
    w, h = camera.image_size
    corners = np.array([[-0.5, -0.5], [w - 0.5, -0.5], [-0.5, h - 0.5], [w - 0.5, h - 0.5]])
    return 1.03 * float(np.max(np.linalg.norm(camera.pixel_to_metric(corners), axis=-1)))


def chord_px(min_radius_px: float, tolerance_px: float) -> float:
    """Longest chord [px] of a curve of curvature radius >= ``min_radius_px`` that stays within
    ``tolerance_px`` of it (sagitta ``c^2 / (8 R)``), in [1, 16] px."""
    return float(np.clip(np.sqrt(8.0 * max(tolerance_px, 1e-4) * max(min_radius_px, 1e-9)), 1.0, 16.0))


def conic_chord_px(camera: ParaCatadioptricCamera, tolerance_px: float) -> float:
    """:func:`chord_px` for conics: eq. (10) circles have a metric radius ``a_p |n|/|n_z| >= a_p``,
    so in pixels a curvature radius >= ``a_p f_min^2 / f_max`` (K maps circles to ellipses;
    f_min, f_max the singular values of K's 2x2 block)."""
    K = camera.K
    return _conic_chord(float(K[0, 0]), float(K[0, 1]), float(K[1, 1]), camera.a_p, float(tolerance_px))


@functools.lru_cache(maxsize=64)
def _conic_chord(fx: float, skew: float, fy: float, a_p: float, tolerance_px: float) -> float:
    f = np.linalg.svd(np.array([[fx, skew], [0.0, fy]]), compute_uv=False)
    return chord_px(a_p * f[-1] ** 2 / f[0], tolerance_px)


def _sample_count(camera: ParaCatadioptricCamera, radius: float, span: float, chord: float) -> int:
    """Samples over ``span`` rad of a great circle so that chords imaged within metric ``radius``
    are at most ``chord`` px: the scale of eq. (3) is ``a_p / (1 + d_z)`` per radian, at most
    ``a_p (1 + rho^2)/2`` with ``rho = radius / a_p``."""
    rho = radius / camera.a_p
    px_per_rad = float(np.max(np.abs(camera.K[:2, :2]).sum(axis=1))) * camera.a_p * (1.0 + rho * rho) / 2.0
    return int(np.clip(np.ceil(span * px_per_rad / max(chord, 0.25)), 16, 20000))


def plane_direction(n: ArrayLike) -> FloatArray:
    """A unit vector of each interpretation plane ``n . X = 0`` (eq. 7): ``e_z x n`` normalised
    (the plane's horizon direction), or e_x when n is along the mirror axis; (N, 3) -> (N, 3)."""
    n = np.asarray(n, dtype=float)
    v = cross(np.broadcast_to([0.0, 0.0, 1.0], n.shape), n)
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    small = ~(norm > 1e-12 * np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-300))
    return np.where(small, np.array([1.0, 0.0, 0.0]), v / np.where(small, 1.0, norm))


def _usable(n: ArrayLike, u: ArrayLike | None = None) -> NDArray[np.bool_]:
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


def _in_bounds(camera: ParaCatadioptricCamera, uv: FloatArray) -> NDArray[np.bool_]:
    """Finite pixels at most one image size outside the image (safe for int32 fixed point)."""
    w, h = camera.image_size
    m = float(max(w, h))
    with np.errstate(invalid="ignore"):
        x, y = uv[..., 0], uv[..., 1]
        return (x > -m) & (x < w + m) & (y > -m) & (y < h + m)  # NaN compares False


def _bounded_runs(camera: ParaCatadioptricCamera, polylines: Polylines) -> Polylines:
    """Break polylines where points are NaN or far outside the image."""
    out: Polylines = []
    for p in polylines:
        out.extend(_runs(p, _in_bounds(camera, p)))
    return out


def _fixed(polylines: Polylines | FloatArray) -> list[NDArray[np.int32]]:
    """Subpixel coordinates -> cv2 fixed point (int32, :data:`SHIFT` bits). Inputs must be bounded."""
    if isinstance(polylines, np.ndarray):  # (D, k, 2): one conversion, cheap views
        return list(np.rint(polylines * _SCALE).astype(np.int32))
    return [np.rint(p * _SCALE).astype(np.int32) for p in polylines]


def draw_polylines(img: Image, polylines: Polylines | FloatArray, color: RGB, width: int) -> None:
    """Anti-aliased open polylines (already bounded, see :func:`_bounded_runs`)."""
    if len(polylines):
        cv2.polylines(img, _fixed(polylines), False, color, max(int(width), 1), cv2.LINE_AA, SHIFT)


def dashes(polylines: Polylines, dash_px: float) -> FloatArray:
    """Dashes along polylines: pieces of ``dash_px`` px of arc length, as many gaps between.

    Each dash is returned as its chord, an array (D, 2, 2) of end points (interpolated on the
    polyline): on curves of curvature radius R the chord is off by ``dash^2 / (8 R)`` px at most.
    """
    dash = max(float(dash_px), 1.0)
    out = []
    for p in polylines:
        s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=-1))])
        if not s[-1] > 0:
            continue
        a = np.arange(0.0, s[-1], 2.0 * dash)
        b = np.minimum(a + dash, s[-1])
        ends = np.concatenate([a, b])
        q = np.stack([np.interp(ends, s, p[:, 0]), np.interp(ends, s, p[:, 1])], axis=-1)
        out.append(np.stack([q[: len(a)], q[len(a) :]], axis=1))
    return np.concatenate(out) if out else np.zeros((0, 2, 2))


# ---- curves of the model ----------------------------------------------------------------------
def metric_circle(camera: ParaCatadioptricCamera, radius: float, tolerance_px: float = 0.05) -> FloatArray:
    """Closed pixel polyline of the metric circle of ``radius`` about the image centre (K applied)."""
    f = np.linalg.svd(camera.K[:2, :2], compute_uv=False)
    chord = chord_px(radius * f[-1] ** 2 / f[0], tolerance_px)
    m = int(np.clip(np.ceil(2 * np.pi * radius * f[0] / chord), 24, 20000))
    a = np.linspace(0.0, 2 * np.pi, m + 1)
    return camera.metric_to_pixel(radius * np.stack([np.cos(a), np.sin(a)], axis=-1))


def conic_polylines(
    camera: ParaCatadioptricCamera, n: ArrayLike, radius: float | None = None, tolerance_px: float = 0.05
) -> list[Polylines]:
    """Pixel polylines of the full conic (eq. 9-11) of each normal n (N, 3), clipped to the metric
    disc of ``radius`` (default: the whole image, :func:`image_bound_radius`).

    Sampled as the images of the great circle of directions ``d`` with ``n . d = 0`` (eq. 7);
    exact for every n_z including 0 (a straight line through the centre). Lines with an undefined
    normal (NaN, zero) give no polyline. Returns one list of runs per line.
    """
    n = np.atleast_2d(np.asarray(n, dtype=float))
    radius = image_bound_radius(camera) if radius is None else float(radius)
    ok = _usable(n)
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
    camera: ParaCatadioptricCamera, n: FloatArray, u: FloatArray, lo: FloatArray, hi: FloatArray, lo_visible: NDArray[np.bool_]
) -> FloatArray:
    """Bisection of the arc angle where ``camera.ray_visible`` changes between ``lo`` and ``hi``
    (one per row of n, u); returns the angle on the visible side, within 2^-10 of ``hi - lo``."""
    lo, hi = lo.copy(), hi.copy()
    for _ in range(_BISECTION_STEPS):
        mid = 0.5 * (lo + hi)
        same = camera.ray_visible(arc_directions(n, u, mid[:, None]))[:, 0] == lo_visible
        lo = np.where(same, mid, lo)
        hi = np.where(same, hi, mid)
    return np.where(lo_visible, lo, hi)


def _arc_runs(camera: ParaCatadioptricCamera, n: FloatArray, u: FloatArray, phi: FloatArray) -> tuple[NDArray[np.int64], list[FloatArray]]:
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
    camera: ParaCatadioptricCamera,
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
    for finite segments ``segments_c`` (N, 2, 3) camera-frame end points; kept where
    ``camera.ray_visible``, with the border points refined by bisection so the arc ends on the
    rim / blind circle; projected by eq. (3)-(4) + K. ``jitter_px`` adds uniform noise in
    [-jitter_px, jitter_px] px to every vertex (the paper's Section 4 pixel noise applied to the
    drawn curve). Returns one list of runs per line (empty when nothing is visible).
    """
    n = np.atleast_2d(np.asarray(n, dtype=float))
    u = np.atleast_2d(np.asarray(u, dtype=float))
    out: list[Polylines] = [[] for _ in range(len(n))]
    ok = _usable(n, u)
    if segments_c is not None:
        seg = np.asarray(segments_c, dtype=float).reshape(len(n), 2, 3)
        ok &= np.all(np.isfinite(seg), axis=(-1, -2))
    if not ok.any():
        return out
    idx = np.flatnonzero(ok)
    pr = None if segments_c is None else segment_phi_range(n[idx], u[idx], seg[idx, 0], seg[idx, 1])
    seen = visible(camera, n[idx], u[idx], pr)  # closed form: skip lines with nothing to draw
    idx, pr = idx[seen], (None if pr is None else pr[seen])
    if not len(idx):
        return out
    nn, uu = n[idx], u[idx]
    m = _sample_count(camera, camera.rim_radius, np.pi, conic_chord_px(camera, tolerance_px))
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


# ---- the static background: mirror field, horizon, grid, legend (cached) ----------------------
_CACHE: "OrderedDict[tuple, Image]" = OrderedDict()
_CACHE_LOCK = threading.Lock()
_CACHE_SIZE = 16


def camera_key(camera: ParaCatadioptricCamera) -> tuple:
    """Hashable identity of a camera's imaging parameters (p, K, image size, rim, blind)."""
    return (camera.p, camera.K.tobytes(), tuple(camera.image_size), camera.rim_ratio, camera.blind_ratio)


def _radius_map(camera: ParaCatadioptricCamera) -> NDArray[np.float32]:
    """Metric image radius ``|K^-1 u|`` of every pixel centre, (H, W) float32."""
    w, h = camera.image_size
    Ki = camera.K_inv
    x = (Ki[0, 0] * np.arange(w, dtype=np.float32)[None, :] + Ki[0, 1] * np.arange(h, dtype=np.float32)[:, None] + Ki[0, 2])
    y = np.broadcast_to((Ki[1, 1] * np.arange(h, dtype=np.float32) + Ki[1, 2])[:, None], (h, w))
    return np.sqrt(x * x + y * y).astype(np.float32)


def _coverage(signed_px: NDArray[np.float32]) -> NDArray[np.float32]:
    """Anti-aliased coverage of a pixel whose centre is ``signed_px`` pixels inside an edge."""
    return np.clip(signed_px + 0.5, 0.0, 1.0)


def _mirror_field(camera: ParaCatadioptricCamera, style: RenderStyle) -> Image:
    """The sensor's view of the mirror: dark surround, shaded usable disc, blind centre."""
    r = _radius_map(camera)
    f = np.float32(_fpx(camera))
    a, rim, blind = np.float32(camera.a_p), np.float32(camera.rim_radius), np.float32(camera.blind_radius)
    t = np.clip((r - blind) / max(rim - blind, 1e-12), 0.0, 1.0)[..., None] ** 1.3
    disc = (1.0 - t) * np.float32(style.mirror_center) + t * np.float32(style.mirror_edge)
    disc += _coverage((r - a) * f)[..., None] * np.float32(style.mirror_behind_tint)  # below the horizon
    c_rim = _coverage((rim - r) * f)[..., None]
    c_blind = _coverage((r - blind) * f)[..., None]
    img = (1.0 - c_rim) * np.float32(style.background) + c_rim * disc
    img = c_blind * img + (1.0 - c_blind) * np.float32(style.blind_color)
    return np.clip(np.round(img), 0, 255).astype(np.uint8)


def elevation_radius(camera: ParaCatadioptricCamera, elevation: float) -> float:
    """Metric image radius of the directions at ``elevation`` [rad] above the plane Z = 0:
    eq. (3) gives ``a_p cos(e)/(1 + sin(e)) = a_p tan(pi/4 - e/2)``."""
    return camera.a_p * float(np.tan(0.25 * np.pi - 0.5 * elevation))


def _put_text(img: Image, text: str, org: tuple[float, float], scale: float, color: RGB, backdrop: bool = True) -> None:
    """Anti-aliased text at a pixel position (skipped when far outside), on a darkened box."""
    h, w = img.shape[:2]
    x, y = org
    if not (np.isfinite(x) and np.isfinite(y)) or not (-w < x < 2 * w and -h < y < 2 * h):
        return
    p = (int(round(x)), int(round(y)))
    if backdrop:
        (tw, th), base = cv2.getTextSize(text, _FONT, scale, 1)
        y0, y1 = max(p[1] - th - 3, 0), min(p[1] + base + 1, h)
        x0, x1 = max(p[0] - 3, 0), min(p[0] + tw + 3, w)
        if y1 > y0 and x1 > x0:
            box = img[y0:y1, x0:x1]
            box[:] = box // 3
    cv2.putText(img, text, p, _FONT, scale, color, 1, cv2.LINE_AA)


def _draw_field_lines(img: Image, camera: ParaCatadioptricCamera, style: RenderStyle) -> None:
    """Rim, blind-centre lens rings, elevation circles, azimuth spokes and their labels."""
    rim, blind, seg = camera.rim_radius, camera.blind_radius, style.curve_tolerance_px
    fs = 0.8 * style.font_scale
    if style.show_grid:
        for e in style.grid_elevations_deg:
            r = elevation_radius(camera, np.radians(e))
            if blind < r < rim:
                draw_polylines(img, [metric_circle(camera, r, seg)], style.grid_color, 1)
                uv = camera.metric_to_pixel(np.array([r * np.cos(-0.3), r * np.sin(-0.3)]))
                _put_text(img, f"{e:+.0f}", (uv[0] + 3, uv[1] - 3), fs, style.label_color, backdrop=False)
        step = style.grid_azimuth_step_deg
        if step > 0:
            spokes = []
            for az in np.radians(np.arange(0.0, 360.0 - 1e-9, step)):
                d = np.array([np.cos(az), np.sin(az)])
                spokes.append(camera.metric_to_pixel(np.outer(np.linspace(blind, rim, 2), d)))
            draw_polylines(img, spokes, style.grid_color, 1)
            inner = rim - 16.0 / _fpx(camera)  # labels just inside the rim
            for az in range(0, 360, 90):
                d = np.array([np.cos(np.radians(az)), np.sin(np.radians(az))])
                uv = camera.metric_to_pixel(inner * d)
                _put_text(img, f"{az}", (uv[0] - 4.0 * len(str(az)), uv[1] + 4), fs, style.label_color, backdrop=False)
    if style.show_horizon:
        draw_polylines(img, [metric_circle(camera, camera.a_p, seg)], style.horizon_color, 1)
        uv = camera.metric_to_pixel(np.array([camera.a_p * np.cos(-0.3), camera.a_p * np.sin(-0.3)]))
        _put_text(img, "horizon", (uv[0] + 4, uv[1] - 4), fs, style.label_color, backdrop=False)
    draw_polylines(img, [metric_circle(camera, rim, seg)], style.rim_color, 1)
    if blind > 0:
        draw_polylines(img, [metric_circle(camera, blind, seg)], style.blind_ring_color, 1)
        draw_polylines(img, [metric_circle(camera, 0.55 * blind, seg)], _mix(style.blind_ring_color, style.blind_color, 0.5), 1)


#: Legend entries, in order: overlay flag -> label.
LEGEND_LABELS = {
    "conic": "conic (current pose)",
    "desired": "desired conic",
    "estimated": "fitted conic (noisy points)",
    "noise": "noisy image points",
    "trail": "trail of conic centres",
    "centres": "conic centre a_p^2 s, desired",
}


def _legend_box(style: RenderStyle, n_lines: int, flags: tuple[str, ...]) -> tuple[slice, slice]:
    """Rows and columns of the legend box (top left; numpy clips it to the image)."""
    if not style.show_legend or not (n_lines or flags):
        return slice(0, 0), slice(0, 0)
    row = _legend_row(style)
    entries = sum(k in flags for k in LEGEND_LABELS)
    width = 250 if entries else 52 + 18 * min(n_lines, 10)
    height = row * (entries + (1 if n_lines else 0)) + 8
    return slice(_LEGEND_XY, _LEGEND_XY + height), slice(_LEGEND_XY, _LEGEND_XY + width)


_LEGEND_XY = 8


def _legend_row(style: RenderStyle) -> int:
    return int(round(34 * style.font_scale + 6))


def _draw_legend(img: Image, style: RenderStyle, n_lines: int, flags: tuple[str, ...]) -> None:
    """Top-left legend: the line colours and one sample of each overlay present."""
    fs, grey = style.font_scale, (205, 205, 205)
    row = _legend_row(style)
    entries = [k for k in LEGEND_LABELS if k in flags]
    x0 = y0 = _LEGEND_XY
    box = img[_legend_box(style, n_lines, flags)]
    box[:] = (0.45 * box).astype(np.uint8)
    y = y0 + row - 4
    if n_lines:
        _put_text(img, "lines", (x0 + 6, y), fs, grey, backdrop=False)
        for i, c in enumerate(line_colors(n_lines)[:10]):
            _put_text(img, str(i + 1), (x0 + 52 + 18 * i, y), fs, tuple(int(v) for v in c), backdrop=False)
        y += row
    for k in entries:
        a, b = np.array([x0 + 8.0, y - 4.0]), np.array([x0 + 34.0, y - 4.0])
        seg = [np.linspace(a, b, 8)]
        if k == "conic":
            draw_polylines(img, seg, _mix(grey, style.mirror_edge, style.conic_dim), style.conic_width)
        elif k == "desired":
            draw_polylines(img, dashes(seg, 6.0), grey, style.conic_width)
        elif k == "estimated":
            draw_polylines(img, dashes(seg, style.dot_px), (255, 255, 255), 1)
        elif k == "noise":
            _draw_dots(img, np.linspace(a, b, 4), grey, style.noise_dot_radius)
        elif k == "trail":
            draw_polylines(img, seg, grey, 1)
            draw_polylines(img, [np.linspace(a + (0, 5), b + (0, 5), 8)], _mix(grey, style.mirror_edge, style.ghost_dim), 1)
        elif k == "centres":
            _marker(img, a + (4, 0), grey, filled=True)
            _marker(img, b - (4, 0), grey, filled=False)
        label = LEGEND_LABELS[k] + (", past conics" if k == "trail" and style.trail_conics > 0 else "")
        _put_text(img, label, (x0 + 42, y), fs, grey, backdrop=False)
        y += row


def _cached(key: tuple, build: Callable[[], Image]) -> Image:
    """LRU cache of read-only images (thread-safe; a miss may build twice, harmlessly)."""
    with _CACHE_LOCK:
        img = _CACHE.get(key)
        if img is not None:
            _CACHE.move_to_end(key)
            return img
    img = build()
    img.setflags(write=False)
    with _CACHE_LOCK:
        _CACHE[key] = img
        while len(_CACHE) > _CACHE_SIZE:
            _CACHE.popitem(last=False)
    return img


def _field(camera: ParaCatadioptricCamera, style: RenderStyle) -> Image:
    """Mirror field + rim, horizon, grid (the expensive part: per-pixel shading), cached."""

    def build() -> Image:
        img = _mirror_field(camera, style)
        _draw_field_lines(img, camera, style)
        return img

    return _cached(("field", camera_key(camera), tuple(getattr(style, k) for k in _FIELD_STYLE)), build)


#: The style fields the mirror field depends on (toggling an overlay does not rebuild it).
_FIELD_STYLE = (
    "background", "mirror_center", "mirror_edge", "mirror_behind_tint", "rim_color", "blind_color",
    "blind_ring_color", "horizon_color", "grid_color", "label_color", "show_horizon", "show_grid",
    "grid_elevations_deg", "grid_azimuth_step_deg", "curve_tolerance_px", "font_scale",
)


def background(camera: ParaCatadioptricCamera, style: RenderStyle, n_lines: int = 0, flags: tuple[str, ...] = ()) -> Image:
    """The static part of the image (read-only, cached per camera, style and legend content):
    :func:`_field` plus the legend of ``n_lines`` lines and the overlays named in ``flags``
    (keys of :data:`LEGEND_LABELS`). Callers copy it before drawing on it."""
    if not style.show_legend or not (n_lines or flags):
        return _field(camera, style)

    def build() -> Image:
        img = _field(camera, style).copy()
        _draw_legend(img, style, n_lines, tuple(flags))
        return img

    return _cached(("legend", camera_key(camera), style, n_lines, tuple(flags)), build)


# ---- overlays ---------------------------------------------------------------------------------
def _draw_dots(img: Image, uv: FloatArray, color: RGB, radius: float) -> None:
    """Round anti-aliased dots at pixel positions (P, 2), one cv2 call (zero-length segments)."""
    pts = np.asarray(uv, dtype=float).reshape(-1, 2)
    w, h = img.shape[1], img.shape[0]
    with np.errstate(invalid="ignore"):
        keep = np.isfinite(pts).all(-1) & (pts[:, 0] > -10) & (pts[:, 0] < w + 10) & (pts[:, 1] > -10) & (pts[:, 1] < h + 10)
    pts = pts[keep]
    if len(pts):
        segs = _fixed([np.stack([pts, pts], axis=1)])[0]
        cv2.polylines(img, list(segs), False, color, max(int(round(2 * radius)), 1), cv2.LINE_AA, SHIFT)


def _subsample(points: FloatArray, limit: int) -> FloatArray:
    """At most ``limit`` points evenly spread over the sequence."""
    if len(points) <= limit:
        return points
    return points[np.round(np.linspace(0, len(points) - 1, max(limit, 1))).astype(int)]


def _marker(img: Image, uv: FloatArray, color: RGB, filled: bool) -> None:
    """Feature-point marker: filled dot (current) or ring (desired), dark-outlined."""
    if not (np.isfinite(uv).all() and -20 < uv[0] < img.shape[1] + 20 and -20 < uv[1] < img.shape[0] + 20):
        return
    c = (int(round(uv[0] * _SCALE)), int(round(uv[1] * _SCALE)))
    r = int(round((3.5 if filled else 6.0) * _SCALE))
    cv2.circle(img, c, r, (0, 0, 0), -1 if filled else 3, cv2.LINE_AA, SHIFT)
    cv2.circle(img, c, int(round(r * (0.75 if filled else 1.0))), color, -1 if filled else 1, cv2.LINE_AA, SHIFT)


def conic_centres_px(camera: ParaCatadioptricCamera, s: ArrayLike) -> FloatArray:
    """Pixel centres ``K (a_p^2 s, 1)`` of the conics of features s (..., 2): the metric centre of
    eq. (10) is ``a_p (n_x, n_y)/n_z = a_p^2 s`` (``features.conic_circle``, eq. 17)."""
    return camera.metric_to_pixel(camera.a_p * camera.a_p * np.asarray(s, dtype=float))


def _label_lines(img: Image, camera: ParaCatadioptricCamera, arcs: list[Polylines], n: FloatArray, colors: list[RGB], fs: float) -> None:
    """Line number next to the middle of each line's longest visible run, outside its conic."""
    centres = camera.metric_to_pixel(conic_circle(n, camera.a_p)[0])
    for i, runs in enumerate(arcs):
        if not runs:
            continue
        p = max(runs, key=len)
        mid = p[len(p) // 2]
        away = mid - centres[i] if np.isfinite(centres[i]).all() else mid - camera.K[:2, 2]
        norm = np.linalg.norm(away)
        off = 13.0 * away / norm if norm > 1e-9 else np.array([0.0, -13.0])
        _put_text(img, str(i + 1), (mid[0] + off[0] - 4, mid[1] + off[1] + 5), fs, colors[i])


@dataclass(frozen=True)
class _Overlays:
    """Which overlays a frame draws (decided from the inputs and the style)."""

    conic: bool
    desired: bool
    estimated: bool
    noise: bool
    trail: bool
    centres: bool

    def flags(self) -> tuple[str, ...]:
        return tuple(k for k in LEGEND_LABELS if getattr(self, k))


@dataclass(frozen=True)
class _Palette:
    """Per-line colours (RGB tuples) of each drawn element."""

    line: list[RGB]
    conic: list[RGB]
    desired: list[RGB]
    estimated: list[RGB]
    noise: list[RGB]
    ghost: list[RGB]
    trail: list[RGB]


@functools.lru_cache(maxsize=64)
def _palette(n: int, style: RenderStyle) -> _Palette:
    """Line colours mixed towards the mirror grey (conics, ghosts) or white (fit, points)."""
    c = line_colors(max(n, 1)).astype(float)

    def mix(other: RGB, t: float) -> list[RGB]:
        rgb = np.clip(np.rint((1.0 - t) * c + t * np.asarray(other, dtype=float)), 0, 255).astype(int)
        return [tuple(row) for row in rgb.tolist()]

    white = (255, 255, 255)
    return _Palette(
        line=mix(white, 0.0),
        conic=mix(style.mirror_edge, style.conic_dim),
        desired=mix(white, 0.15),
        estimated=mix(white, 0.6),
        noise=mix(white, 0.55),
        ghost=mix(style.mirror_edge, style.ghost_dim),
        trail=mix(white, 0.2),
    )


def _ghost_steps(trails: FloatArray, count: int) -> NDArray[np.int64]:
    """Steps of the ghost conics: the first steps whose feature distance to the last step falls
    below ``1, (count-1)/count, ..., 1/count`` of the initial one (even spacing along the
    approach, whatever the convergence rate; noise below the last level adds none)."""
    flat = trails.reshape(len(trails), -1)
    with np.errstate(invalid="ignore"):
        dist = np.linalg.norm(flat - flat[-1], axis=-1)
    dist = np.where(np.isfinite(dist), dist, np.inf)
    levels = dist[0] * (1.0 - np.arange(count) / count)
    below = dist[None, :] <= levels[:, None]
    hit = below.any(axis=1)
    return np.unique(np.argmax(below, axis=1)[hit])


def _draw_trails(img: Image, camera: ParaCatadioptricCamera, trails: FloatArray, pal: _Palette, style: RenderStyle) -> None:
    """Ghost conics along the run (Fig. 3(b)) and the trail of conic centres (see module doc)."""
    K, N = trails.shape[:2]
    if style.trail_conics > 0 and K > 1:
        s = trails[_ghost_steps(trails, style.trail_conics)].reshape(-1, 2)
        ghosts = conic_polylines(camera, normals_from_features(s, camera.a_p), camera.rim_radius, 4.0 * style.curve_tolerance_px)
        for j, runs in enumerate(ghosts):
            draw_polylines(img, runs, pal.ghost[j % N], 1)
    centres = conic_centres_px(camera, trails)
    for i in range(N):
        draw_polylines(img, _bounded_runs(camera, [centres[:, i]]), pal.trail[i], 1)


def _draw_conics(img: Image, camera: ParaCatadioptricCamera, n: ArrayLike, colors: list[RGB], style: RenderStyle, dash_px: float | None, width: int) -> None:
    """Full conics of normals n (N, 3), solid or dashed (``dash_px``), clipped per the style."""
    bound = camera.rim_radius if style.overlays_inside_rim else None
    n = np.asarray(n, dtype=float).reshape(-1, 3)
    for i, runs in enumerate(conic_polylines(camera, n, bound, style.curve_tolerance_px)):
        draw_polylines(img, runs if dash_px is None else dashes(runs, dash_px), colors[i % len(colors)], width)


def _draw_noise(img: Image, pixels: ArrayLike, pal: _Palette, style: RenderStyle) -> None:
    """The measured image points (N, M, 2) [px] (NaN = unused), at most ``max_noise_dots`` a line."""
    pix = np.asarray(pixels, dtype=float)
    for i in range(min(len(pal.noise), len(pix))):
        p = pix[i][np.isfinite(pix[i]).all(-1)]
        _draw_dots(img, _subsample(p, style.max_noise_dots), pal.noise[i], style.noise_dot_radius)


def render_image(
    camera: ParaCatadioptricCamera,
    lines: tuple[ArrayLike, ArrayLike],
    *,
    style: RenderStyle = RenderStyle(),
    desired: tuple[ArrayLike, ArrayLike] | None = None,
    measurement: Measurement | None = None,
    feature_trails: ArrayLike | None = None,
    segments_c: ArrayLike | None = None,
    status_text: str | None = None,
) -> Image:
    """The camera's image (H, W, 3) uint8 RGB of lines ``(n_c, u_c)`` (N, 3) in the camera frame.

    * ``desired``: (n_d, u_d) at the desired pose -> dashed desired conics and their centres.
    * ``measurement``: noisy points ``pixels`` [px] (dots) and fitted normals ``n_hat`` ->
      estimated conics (eq. 9-11 of n_hat), dotted.
    * ``feature_trails``: (K, N, 2) past features s [1/m] (eq. 17) -> trail of the conic centres
      ``K (a_p^2 s, 1)`` [px] (the metric centre of eq. 10 is ``a_p^2 s``, see
      ``features.conic_circle``) and ``style.trail_conics`` ghost conics.
    * ``segments_c``: (N, 2, 3) camera-frame segment end points [m] -> only their part of the arc.
    * ``status_text``: one line at the bottom (e.g. :func:`format_status`).

    Never raises on degenerate geometry: NaN / zero normals, n_z = 0, lines behind the mirror or
    in the blind centre draw what is visible (possibly nothing).
    """
    with np.errstate(all="ignore"):  # garbage in (NaN, inf, 1e300) is clipped, not warned about
        return _render(camera, lines, style, desired, measurement, feature_trails, segments_c, status_text)


def _render(
    camera: ParaCatadioptricCamera,
    lines: tuple[ArrayLike, ArrayLike],
    style: RenderStyle,
    desired: tuple[ArrayLike, ArrayLike] | None,
    measurement: Measurement | None,
    feature_trails: ArrayLike | None,
    segments_c: ArrayLike | None,
    status_text: str | None,
) -> Image:
    """:func:`render_image` (the same arguments)."""
    u_c = np.asarray(lines[1], dtype=float).reshape(-1, 3)
    n_c = np.asarray(lines[0], dtype=float).reshape(-1, 3)
    n_c = np.where(_usable(n_c, u_c)[:, None], n_c, np.nan)  # an undefined line draws nothing at all
    N = len(n_c)
    pal = _palette(N, style)
    trails = None if feature_trails is None or N == 0 else np.asarray(feature_trails, dtype=float).reshape(-1, N, 2)
    ov = _Overlays(
        conic=style.show_conics and N > 0,
        desired=style.show_desired and desired is not None and N > 0,
        estimated=style.show_estimated and measurement is not None and N > 0,
        noise=style.show_noise and measurement is not None and N > 0,
        trail=style.show_trails and trails is not None and len(trails) > 0,
        centres=style.show_feature_points and N > 0,
    )
    bg = background(camera, style, N, ov.flags())
    img = bg.copy()
    if ov.trail:
        _draw_trails(img, camera, trails, pal, style)
    if ov.conic:
        _draw_conics(img, camera, n_c, pal.conic, style, None, style.conic_width)
    n_d = np.asarray(desired[0], dtype=float).reshape(-1, 3) if ov.desired else None
    if n_d is not None:
        _draw_conics(img, camera, n_d, pal.desired, style, style.dash_px, style.conic_width)
    arcs = line_arc_polylines(camera, n_c, u_c, segments_c, style.curve_tolerance_px) if style.show_lines else []
    for i, runs in enumerate(arcs):
        draw_polylines(img, runs, pal.line[i], style.line_width)
    if ov.estimated:
        _draw_conics(img, camera, measurement.n_hat, pal.estimated, style, style.dot_px, 1)
    if ov.noise:
        _draw_noise(img, measurement.pixels, pal, style)
    if ov.centres:
        _draw_feature_points(img, camera, n_c, n_d, pal.line)
    if style.label_lines:
        _label_lines(img, camera, arcs, n_c, pal.line, style.font_scale * 1.1)
    if status_text:
        _put_text(img, status_text, (10.0, camera.image_size[1] - 12.0), style.font_scale * 1.1, style.text_color)
    box = _legend_box(style, N, ov.flags())
    img[box] = bg[box]  # the legend stays on top of the overlays
    return img


def _draw_feature_points(img: Image, camera: ParaCatadioptricCamera, n_c: FloatArray, n_d: FloatArray | None, colors: list[RGB]) -> None:
    """Conic centres (``features.conic_circle``, = ``a_p^2 s``) at the current pose (dots) and the
    desired one (rings)."""
    if n_d is not None:
        for i, uv in enumerate(camera.metric_to_pixel(conic_circle(n_d, camera.a_p)[0])):
            _marker(img, uv, colors[i % len(colors)], filled=False)
    for i, uv in enumerate(camera.metric_to_pixel(conic_circle(n_c, camera.a_p)[0])):
        _marker(img, uv, colors[i], filled=True)


def render_lines_only(
    camera: ParaCatadioptricCamera,
    n_c: ArrayLike,
    u_c: ArrayLike,
    *,
    segments_c: ArrayLike | None = None,
    style: RenderStyle = LINES_ONLY_STYLE,
    jitter_px: float = 0.0,
    rng: np.random.Generator | None = None,
) -> Image:
    """Black image with only the visible arcs of the lines, in :func:`line_colors` (anti-aliased
    over black, so a pixel is ``alpha * colour``): the input of :mod:`paraservo_viz.image_features`.
    ``jitter_px``: uniform vertex noise [px], see :func:`line_arc_polylines`."""
    w, h = camera.image_size
    img = np.zeros((h, w, 3), dtype=np.uint8)
    n_c = np.atleast_2d(np.asarray(n_c, dtype=float))
    colors = line_colors(len(n_c))
    arcs = line_arc_polylines(camera, n_c, u_c, segments_c, style.curve_tolerance_px, jitter_px, rng)
    for i, runs in enumerate(arcs):
        draw_polylines(img, runs, tuple(int(v) for v in colors[i]), style.line_width)
    return img


# ---- encoding and convenience -----------------------------------------------------------------
def encode_jpeg(img: Image, quality: int = 80) -> bytes:
    """RGB uint8 image -> JPEG bytes (quality 0..100)."""
    ok, buf = cv2.imencode(".jpg", cv2.cvtColor(img, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    if not ok:
        raise ValueError("JPEG encoding failed")
    return buf.tobytes()


def encode_png(img: Image, compression: int = 3) -> bytes:
    """RGB uint8 image -> PNG bytes (zlib compression 0..9)."""
    ok, buf = cv2.imencode(".png", cv2.cvtColor(img, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_PNG_COMPRESSION, int(compression)])
    if not ok:
        raise ValueError("PNG encoding failed")
    return buf.tobytes()


def format_status(step: int, error_norm: float, cond: float, extra: str = "") -> str:
    """The status line: ``step k  |e| = ...  cond(L) = ...`` (+ ``extra``)."""
    text = f"step {step}   |e| = {error_norm:.3e}   cond(L) = {cond:.3g}"
    return f"{text}   {extra}" if extra else text


def render_scenario(
    scenario: "Scenario",
    cMo: ArrayLike,
    *,
    trajectory: "Trajectory | None" = None,
    measurement: Measurement | None = None,
    style: RenderStyle = RenderStyle(),
    status_text: str | None = None,
) -> Image:
    """:func:`render_image` of a scenario's lines at pose ``cMo`` (4, 4), with the desired conics
    of ``scenario.desired_pose`` and, given a trajectory, the trails of its features (Fig. 3)."""
    n_c, u_c = scenario.lines.in_camera(cMo)
    desired = scenario.lines.in_camera(pose_to_matrix(scenario.desired_pose))
    trails = None
    if trajectory is not None and len(trajectory):
        trails = np.asarray(trajectory.s, dtype=float).reshape(len(trajectory), len(n_c), 2)
    return render_image(
        scenario.camera,
        (n_c, u_c),
        style=style,
        desired=desired,
        measurement=measurement,
        feature_trails=trails,
        segments_c=segments_in_camera(cMo, scenario.lines.segments),
        status_text=status_text,
    )
