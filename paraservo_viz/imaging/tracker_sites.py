"""The moving-edge sites of the line tracker (:mod:`.tracker`): where they are and what each finds.

A line image is the image of the great circle ``n . d = 0`` (eq. 7) under the camera model, for
every central camera (the paper's, eq. 3; the unified xi model with its distortion). Its tracked
arc is an interval of angle ``theta`` on that circle, ``d(theta) = cos(theta) e1 + sin(theta) e2``
(e1 a unit vector of the plane, ``e2 = n x e1``):

* :func:`arc_sites`: sites every ``k`` px along the arc's image (dense samples projected, their
  cumulative pixel length, ``theta`` interpolated at multiples of ``k``), kept where the ray is
  in the camera's field and the whole search segment lies in the image;
  (all lines at once), each with the image tangent and the unit image normal ``nu`` of the
  curve, oriented towards increasing ``n . lift(u)`` (from the projected samples and a second
  projection a small step along n: any camera model, distortion included);
* :func:`search_edges`: the moving-edge search of ViSP's vpMeSite, vectorised over every site of
  every line: the image is sampled (bilinear, one ``cv2.remap``) on a (2 range + 2 h + 1) x
  (2 h + 1) grid across and along the curve, averaged along it, and an oriented derivative mask
  (the mean of the h samples after minus the mean of the h before, in grey levels) is evaluated
  at each of the 2 range + 1 offsets; the strongest candidate of the expected polarity whose
  contrast is above the threshold and within ``[1 - mu1, 1 + mu2]`` of the site's previous
  contrast wins (before the polarity is known, at the first frame: the local maximum of
  ``|contrast|`` above the threshold nearest to the prediction, so that the nearer of two close
  edges, such as both sides of a thin strip, is the line's), and its position is refined to the
  sub-pixel peak of the profile's central difference (a parabola through its largest sample and
  the two beside it: the gradient maximum, as Canny's).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from ..core.kernels import FloatArray
from ..core.se3 import cross
from ..core.unified import CentralCamera

#: Dense samples per tracked arc from which the k px sites are interpolated.
DENSE_SAMPLES = 192
#: Angle step [rad] of the numerical derivatives of the projection.
DERIVATIVE_STEP = 1e-5


def plane_basis(n: FloatArray, hint: FloatArray | None = None) -> tuple[FloatArray, FloatArray]:
    """Unit (e1, e2) spanning the plane ``n . d = 0``, ``e2 = n x e1``, with e1 the projection of
    ``hint`` on the plane (any vector when ``hint`` is None or along n); n (3,) unit."""
    if hint is not None:
        e1 = hint - (hint @ n) * n
        if np.linalg.norm(e1) > 1e-9:
            e1 = e1 / np.linalg.norm(e1)
            return e1, cross(n, e1)
    axis = np.eye(3)[int(np.argmin(np.abs(n)))]
    e1 = cross(n, axis)
    e1 = e1 / np.linalg.norm(e1)
    return e1, cross(n, e1)


def circle_directions(e1: FloatArray, e2: FloatArray, theta: FloatArray) -> FloatArray:
    """``d(theta) = cos(theta) e1 + sin(theta) e2``; e1, e2 (..., 3), theta (..., M) -> (..., M, 3)."""
    return np.cos(theta)[..., None] * e1[..., None, :] + np.sin(theta)[..., None] * e2[..., None, :]


def _in_image(uv: FloatArray, size: tuple[int, int], margin: float) -> NDArray[np.bool_]:
    w, h = size
    x, y = uv[..., 0], uv[..., 1]
    with np.errstate(invalid="ignore"):
        return (x >= margin) & (x <= w - 1 - margin) & (y >= margin) & (y <= h - 1 - margin)


@dataclass(frozen=True)
class Sites:
    """The sites of N lines, flattened (S in all): ``line`` (S,) each site's line, ``theta`` (S,)
    its angle on the line's circle [rad], ``uv`` (S, 2) its pixel, ``tangent`` and ``normal``
    (S, 2) unit image directions (``normal`` towards increasing ``n . lift``); ``px_per_rad``
    (N,) the largest pixel scale along each arc (0 for a line with no site)."""

    line: NDArray[np.intp]
    theta: FloatArray
    uv: FloatArray
    tangent: FloatArray
    normal: FloatArray
    px_per_rad: FloatArray


def arc_sites(
    camera: CentralCamera,
    n: FloatArray,
    e1: FloatArray,
    lo: FloatArray,
    hi: FloatArray,
    step_px: float,
    margin_px: float,
) -> Sites:
    """Sites every ``step_px`` px along the images of the arcs ``theta in [lo_i, hi_i]`` of N lines
    of unit normals n (N, 3) and arc bases e1 (N, 3), only where the ray is in the camera's field
    and the pixel at least ``margin_px`` inside the image (a gap is skipped, not bridged). All
    lines at once: :data:`DENSE_SAMPLES` samples per arc are projected (with a second projection a
    small step along n, which orients the normal), their cumulative pixel length found, and the
    sites interpolated between the two dense samples around each multiple of ``step_px``."""
    N, D = len(n), DENSE_SAMPLES
    e2 = cross(n, e1)
    theta = lo[:, None] + (hi - lo)[:, None] * np.linspace(0.0, 1.0, D)[None, :]  # (N, D)
    d = circle_directions(e1, e2, theta)
    both = camera.project(np.concatenate([d, d + DERIVATIVE_STEP * n[:, None, :]]))
    uv, probe = both[:N], both[N:]
    ok = np.asarray(camera.ray_visible(d)) & _in_image(uv, camera.image_size, margin_px)
    chord = uv[:, 1:] - uv[:, :-1]
    seg = np.sqrt(chord[..., 0] ** 2 + chord[..., 1] ** 2)
    seg = np.where(ok[:, 1:] & ok[:, :-1] & np.isfinite(seg), seg, 0.0)
    length = np.concatenate([np.zeros((N, 1)), np.cumsum(seg, axis=1)], axis=1)  # (N, D)
    total = length[:, -1]
    count = np.where(total >= step_px, np.floor(total / step_px) + 1, 0).astype(np.intp)
    dtheta = (hi - lo) / (D - 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        px_per_rad = np.where(dtheta > 0, seg.max(axis=1, initial=0.0) / dtheta, 0.0)
    K = int(count.max(initial=0))
    if K == 0:
        z = np.zeros((0, 2))
        return Sites(np.zeros(0, dtype=np.intp), np.zeros(0), z, z, z, px_per_rad)
    at = (0.5 * (total - (count - 1) * step_px))[:, None] + step_px * np.arange(K)[None, :]  # centred
    valid = np.arange(K)[None, :] < count[:, None]
    row, col = np.nonzero(valid)
    span = float(total.max()) + step_px + 1.0
    flat = (length + span * np.arange(N)[:, None]).ravel()
    j = np.searchsorted(flat, at[row, col] + span * row, side="right") - 1 - D * row
    j = np.clip(j, 0, D - 2)
    s = seg[row, j]
    keep = s > 0  # a site between two samples in the field and in the image
    row, j, s = row[keep], j[keep], s[keep]
    f = (at[valid][keep] - length[row, j]) / s
    c = chord[row, j]
    tangent = c / s[:, None]
    site_uv = uv[row, j] + f[:, None] * c
    side = (probe[row, j] - uv[row, j]) * (1.0 - f)[:, None] + (probe[row, j + 1] - uv[row, j + 1]) * f[:, None]
    normal = np.stack([-tangent[:, 1], tangent[:, 0]], axis=-1)
    flip = np.sum(side * normal, axis=-1) < 0
    normal = np.where(flip[:, None], -normal, normal)
    return Sites(row, theta[row, j] + f * dtheta[row], site_uv, tangent, normal, px_per_rad)


@dataclass(frozen=True)
class EdgeSearch:
    """The search of every site at once. ``found`` (S,) whether an edge passed the tests;
    ``offset`` (S,) its sub-pixel position along ``nu`` [px]; ``contrast`` (S,) its oriented
    derivative [grey levels] (signed: > 0 brighter on the +nu side), NaN where none was found."""

    found: NDArray[np.bool_]
    offset: FloatArray
    contrast: FloatArray


def search_edges(
    image: NDArray[np.uint8],
    uv: FloatArray,
    tangent: FloatArray,
    normal: FloatArray,
    range_px: int,
    half: int,
    threshold: float,
    polarity: FloatArray,
    reference: FloatArray,
    mu: tuple[float, float],
) -> EdgeSearch:
    """The moving-edge search (module doc) of sites uv (S, 2) with frames (S, 2) x2 in a grey
    image (H, W): candidates at integer offsets ``-range_px..range_px`` along ``nu``, a mask of
    ``half`` samples on each side (ViSP's mask size ``2 half + 1``) averaged over ``2 half + 1``
    samples along the tangent. ``polarity`` (S,) +1 / -1 (0: either), ``reference`` (S,) the
    previous contrast (NaN: none, the test is skipped); accepted iff ``polarity * c > threshold``
    and ``c / reference`` in ``[1 - mu[0], 1 + mu[1]]``; the strongest accepted one wins (polarity
    0: the nearest local maximum of ``|c|``)."""
    S = len(uv)
    if S == 0:
        empty = np.zeros(0)
        return EdgeSearch(np.zeros(0, dtype=bool), empty, empty)
    R, h = int(range_px), int(half)
    a = np.arange(-R - h, R + h + 1, dtype=np.float64)  # across (L,)
    b = np.arange(-h, h + 1, dtype=np.float64)  # along (B,)
    L, B = len(a), len(b)
    across = np.tile(a, B).astype(np.float32)[None, :]  # (1, B L): sample (b, a) at b L + a
    along = np.repeat(b, L).astype(np.float32)[None, :]
    f32 = np.float32
    uv32, n32, t32 = uv.astype(f32), normal.astype(f32), tangent.astype(f32)
    mx = uv32[:, :1] + across * n32[:, :1] + along * t32[:, :1]  # (S, B L)
    my = uv32[:, 1:] + across * n32[:, 1:] + along * t32[:, 1:]
    grey = cv2.remap(image, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    profile = grey.reshape(S, B, L).sum(axis=1, dtype=np.float32).astype(np.float64) / B  # (S, L)
    csum = np.concatenate([np.zeros((S, 1)), np.cumsum(profile, axis=1)], axis=1)
    centre = np.arange(h, L - h)  # profile index of each candidate (2R + 1,)
    after = (csum[:, centre + h + 1] - csum[:, centre + 1]) / h
    before = (csum[:, centre] - csum[:, centre - h]) / h
    c = after - before  # (S, 2R + 1)
    pol = np.asarray(polarity, dtype=float)[:, None]
    strength = np.where(pol == 0, np.abs(c), pol * c)
    ok = strength > threshold
    ref = np.asarray(reference, dtype=float)[:, None]
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = c / ref
    ok &= np.isnan(ref) | ((ratio >= 1.0 - mu[0]) & (ratio <= 1.0 + mu[1]))
    score = np.where(ok, strength, -np.inf)
    unknown = pol[:, 0] == 0
    if unknown.any():  # no polarity yet (the first frame): the nearest local maximum of |c| wins
        mag = np.abs(c[unknown])
        peak = np.ones_like(mag, dtype=bool)
        peak[:, 1:] &= mag[:, 1:] >= mag[:, :-1]
        peak[:, :-1] &= mag[:, :-1] >= mag[:, 1:]
        near = -np.abs(np.arange(-R, R + 1, dtype=float))[None, :]
        score[unknown] = np.where(ok[unknown] & peak, near, -np.inf)
    j = np.argmax(score, axis=1)
    rows = np.arange(S)
    found = np.isfinite(score[rows, j])
    i = centre[j]
    offset = a[i] + _peak(profile, i, c[rows, j])
    return EdgeSearch(found, np.where(found, offset, np.nan), np.where(found, c[rows, j], np.nan))


def _peak(profile: FloatArray, i: NDArray[np.intp], c: FloatArray) -> FloatArray:
    """Sub-pixel offset from profile index i of the peak of the central difference
    ``P[x + 1] - P[x - 1]`` of the edge's sign near i: its largest sample among i - 1..i + 1 and
    the parabola through it and its two neighbours."""
    S, L = profile.shape
    rows = np.arange(S)[:, None]
    x = np.clip(i[:, None] + np.arange(-2, 3), 1, L - 2)  # (S, 5)
    d = (profile[rows, x + 1] - profile[rows, x - 1]) * np.sign(c)[:, None]
    m = 1 + np.argmax(d[:, 1:4], axis=1)  # the peak among i - 1..i + 1
    r = rows[:, 0]
    lo, mid, hi = d[r, m - 1], d[r, m], d[r, m + 1]
    den = lo - 2.0 * mid + hi
    with np.errstate(invalid="ignore", divide="ignore"):
        delta = np.where(den < 0, 0.5 * (lo - hi) / den, 0.0)
    return (m - 2) + np.clip(delta, -0.5, 0.5)
