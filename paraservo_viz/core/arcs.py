"""Which part of each line the mirror sees: its visible image arc (paper eq. 3, 7), in closed form.

A line (n, u) in the camera frame is seen along the half great circle of directions
``d(phi) = cos(phi) e0 + sin(phi) u``, ``phi`` in (-pi/2, pi/2), ``e0 = P0/|P0|``, ``P0 = u x n``;
the point of the line on that ray is ``P0 + |n| tan(phi) u``. Every central camera here sees a band
of angles from the +Z axis: a unit direction d is visible iff ``dz_lo <= d_z <= dz_hi``, the
camera's ``dz_band`` (:attr:`ParaCatadioptricCamera.dz_band
<paraservo_viz.core.camera.ParaCatadioptricCamera.dz_band>`: ``((1 - R^2)/(1 + R^2), (1 - B^2)/(1 + B^2))``
for rim and blind ratios R, B; :attr:`UnifiedCamera.dz_band <paraservo_viz.core.unified.UnifiedCamera.dz_band>`:
``(cos field_deg, cos blind_deg)``). On the arc ``d_z(phi) = A cos(phi - phi0)``,
``A = hypot(e0_z, u_z)``, ``phi0 = atan2(u_z, e0_z)``, so the visible part is a few intervals of
phi found in closed form (:func:`band_visible`, :func:`band_arc_intervals`, :func:`sample_band_arc`:
the one implementation; :func:`visible`, :func:`visible_arc_intervals`, :func:`sample_visible_arc`
take the band from a camera). Angles in rad, lengths in m.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .kernels import FloatArray
from .lines import closest_point

HALF_PI = 0.5 * np.pi


class BandCamera(Protocol):
    """A camera whose field is a band of d_z: ``dz_band = (dz_lo, dz_hi)``."""

    @property
    def dz_band(self) -> tuple[float, float]: ...


def arc_basis(n: ArrayLike, u: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Unit e0 (towards the closest point) and |n| of each line; (N, 3) x2 -> (N, 3), (N,)."""
    n = np.asarray(n, dtype=float)
    dist = np.linalg.norm(n, axis=-1)
    e0 = closest_point(n, u) / np.where(dist > 0, dist, 1.0)[..., None]
    return e0, dist


def segment_phi_range(n: ArrayLike, u: ArrayLike, P1: ArrayLike, P2: ArrayLike) -> FloatArray:
    """Arc angles (N, 2) of segment end points P1, P2 (N, 3) (camera frame), sorted [rad].

    ``phi = atan2(t, |n|)`` for the abscissa ``t = (P - P0) . u`` of each end point. An infinite
    line (NaN end points, as :class:`~paraservo_viz.core.lines.Lines` stores them in a mix) is its
    whole arc ``(-pi/2, pi/2)``, whose ends are the vanishing points -u and +u.
    """
    _, dist = arc_basis(n, u)
    P0 = closest_point(n, u)
    u = np.asarray(u, dtype=float)
    P1, P2 = np.asarray(P1, dtype=float), np.asarray(P2, dtype=float)
    t1 = np.sum((P1 - P0) * u, axis=-1)
    t2 = np.sum((P2 - P0) * u, axis=-1)
    phi = np.sort(np.arctan2(np.stack([t1, t2], -1), dist[..., None]), axis=-1)
    infinite = np.isnan(P1[..., 0]) | np.isnan(P2[..., 0])
    if infinite.any():
        phi = np.where(infinite[..., None], _OPEN_ARC, phi)
    return phi


#: The whole arc of an infinite line, as a phi range.
_OPEN_ARC = np.array([-HALF_PI, HALF_PI])


def arc_directions(n: ArrayLike, u: ArrayLike, phi: ArrayLike, e0: FloatArray | None = None) -> FloatArray:
    """Unit directions d(phi) of each line's image arc; phi (N, M) -> (N, M, 3) (``e0`` of
    :func:`arc_basis` if the caller has it)."""
    if e0 is None:
        e0, _ = arc_basis(n, u)
    phi = np.asarray(phi, dtype=float)
    return np.cos(phi)[..., None] * e0[:, None, :] + np.sin(phi)[..., None] * np.asarray(u, dtype=float)[:, None, :]


def visible(camera: BandCamera, n: ArrayLike, u: ArrayLike, phi_range: ArrayLike | None = None) -> NDArray[np.bool_]:
    """Whether any part of each line (or segment, by ``phi_range``) is in the camera's field:
    :func:`band_visible` with ``camera.dz_band``. (N,) bool."""
    return band_visible(n, u, *camera.dz_band, phi_range)


def visible_arc_intervals(
    camera: BandCamera,
    n: ArrayLike,
    u: ArrayLike,
    phi_range: ArrayLike | None = None,
    e0: FloatArray | None = None,
) -> tuple[FloatArray, FloatArray]:
    """The visible part of each line's arc as up to 4 disjoint phi intervals: (start, length) (N, 4)
    [rad], :func:`band_arc_intervals` with ``camera.dz_band``."""
    return band_arc_intervals(n, u, *camera.dz_band, phi_range, e0)


def sample_visible_arc(
    camera: BandCamera, n: ArrayLike, u: ArrayLike, count: int, phi_range: ArrayLike | None = None
) -> tuple[FloatArray, NDArray[np.bool_]]:
    """``count`` directions per line spread evenly over its visible part: :func:`sample_band_arc`
    with ``camera.dz_band``. Rays (N, count, 3) and a mask (N, count)."""
    return sample_band_arc(n, u, *camera.dz_band, count, phi_range)


#: The shifts of the arc intervals by a turn (see :func:`band_arc_intervals`).
_TURNS = np.array([0.0, -2.0 * np.pi, 0.0, 2.0 * np.pi])


def band_visible(
    n: ArrayLike, u: ArrayLike, dz_lo: float, dz_hi: float, phi_range: ArrayLike | None = None
) -> NDArray[np.bool_]:
    """Whether any part of each line (or segment, by ``phi_range`` (N, 2)) has d_z in [dz_lo, dz_hi]. (N,) bool.

    The range of d_z on the arc (closed form, as :func:`visible`) is compared with the band.
    An infinite line's arc runs from -u to +u, so d_z reaches values arbitrarily close to 0: when
    the band contains 0 every infinite line is seen. A row of ``phi_range`` equal to (-pi/2, pi/2)
    (an infinite line among segments) gets exactly the answer of ``phi_range=None``.
    """
    n = np.asarray(n, dtype=float)
    u = np.asarray(u, dtype=float)
    every_infinite_seen = dz_lo <= 0.0 <= dz_hi
    if phi_range is None and every_infinite_seen:
        return np.ones(n.shape[:-1], dtype=bool)
    uz = u[..., 2]
    with np.errstate(invalid="ignore", divide="ignore"):  # n = 0 (through the focus): NaN, so not seen
        ez = (u[..., 0] * n[..., 1] - u[..., 1] * n[..., 0]) / np.sqrt(np.sum(n * n, axis=-1))  # e0_z
    amp = np.hypot(ez, uz)
    # open arc (-pi/2, pi/2): end values -+u_z (not reached), extremum inside iff e0_z != 0
    open_max = np.where(ez > 0, amp, np.abs(uz))
    open_min = np.where(ez < 0, -amp, -np.abs(uz))
    if phi_range is None:
        dmax, dmin = open_max, open_min
    else:
        pr = np.asarray(phi_range, dtype=float)
        lo, hi = pr[..., 0], pr[..., 1]
        phi0 = np.arctan2(uz, ez)
        d_lo = amp * np.cos(lo - phi0)
        d_hi = amp * np.cos(hi - phi0)
        dmax = np.where((phi0 >= lo) & (phi0 <= hi), amp, np.maximum(d_lo, d_hi))
        anti = np.where(phi0 > 0, phi0 - np.pi, phi0 + np.pi)
        dmin = np.where((anti >= lo) & (anti <= hi), -amp, np.minimum(d_lo, d_hi))
        whole = (lo == -HALF_PI) & (hi == HALF_PI)  # the infinite lines among segments: as phi_range None
        if whole.any():
            seen = (open_max >= dz_lo) & (open_min <= dz_hi)
            return np.where(whole, seen | every_infinite_seen, (dmax >= dz_lo) & (dmin <= dz_hi))
    return (dmax >= dz_lo) & (dmin <= dz_hi)


def band_arc_intervals(
    n: ArrayLike,
    u: ArrayLike,
    dz_lo: float,
    dz_hi: float,
    phi_range: ArrayLike | None = None,
    e0: FloatArray | None = None,
) -> tuple[FloatArray, FloatArray]:
    """The part of each line's arc with d_z in [dz_lo, dz_hi] as up to 4 disjoint phi intervals:
    (start, length) (N, 4) [rad], as :func:`visible_arc_intervals`.

    ``phi - phi0`` in ``+-[alpha, beta]``, ``alpha = acos(dz_hi/A)``, ``beta = acos(dz_lo/A)``
    (arguments clipped to [-1, 1]), modulo 2 pi, intersected with the arc window (``phi_range``,
    or the open half circle). Intervals of zero length are empty.
    """
    u = np.asarray(u, dtype=float)
    if e0 is None:
        e0, _ = arc_basis(n, u)
    ez, uz = e0[:, 2], u[:, 2]
    amp = np.maximum(np.hypot(ez, uz), 1e-300)
    ends = np.arccos(np.clip(np.array([[dz_hi], [dz_lo]]) / amp, -1.0, 1.0))  # alpha, beta (2, N)
    base = np.arctan2(uz, ez)[:, None] + _TURNS  # phi0 and phi0 -+ 2 pi (N, 4)
    lo = (ends[0], -ends[1])  # interval +[alpha, beta] and -[beta, alpha]
    starts = base + np.stack([lo[0], lo[0], lo[1], lo[1]], axis=-1)
    stops = base + np.stack([ends[1], ends[1], -ends[0], -ends[0]], axis=-1)
    if phi_range is None:
        w_lo, w_hi = -HALF_PI, HALF_PI
    else:
        pr = np.asarray(phi_range, dtype=float)
        w_lo, w_hi = pr[:, :1], pr[:, 1:]
    starts = np.maximum(starts, w_lo)
    return starts, np.maximum(np.minimum(stops, w_hi) - starts, 0.0)


def sample_band_arc(
    n: ArrayLike,
    u: ArrayLike,
    dz_lo: float,
    dz_hi: float,
    count: int,
    phi_range: ArrayLike | None = None,
) -> tuple[FloatArray, NDArray[np.bool_]]:
    """``count`` directions per line spread evenly (in arc angle) over its part in the band: the
    midpoints of ``count`` equal pieces of :func:`band_arc_intervals` laid end to end (in phi order),
    as :func:`sample_visible_arc`. Rays (N, count, 3) and a mask (N, count), all False for a
    line with nothing in the band.
    """
    u = np.asarray(u, dtype=float)
    e0, _ = arc_basis(n, u)
    N = len(u)
    starts, length = band_arc_intervals(n, u, dz_lo, dz_hi, phi_range, e0)
    rows = np.arange(N)[:, None]
    order = np.argsort(starts, axis=-1)
    starts, length = starts[rows, order], length[rows, order]
    before = np.cumsum(length, axis=-1) - length  # arc length before each interval
    total = before[:, -1] + length[:, -1]
    t = ((np.arange(count) + 0.5) / count) * total[:, None]  # (N, count)
    j = np.zeros((N, count), dtype=np.intp)  # the last non-empty interval starting before t (0: none)
    for k in range(1, before.shape[1]):
        j = np.where((t >= before[:, k, None]) & (length[:, k, None] > 0), k, j)
    phi = starts[rows, j] + (t - before[rows, j])
    mask = np.broadcast_to((total > 0)[:, None], (N, count)).copy()
    return arc_directions(n, u, np.where(mask, phi, 0.0), e0), mask
