"""Which part of each line the mirror sees: its visible image arc (paper eq. 3, 7), in closed form.

A line (n, u) in the camera frame is seen along the half great circle of directions
``d(phi) = cos(phi) e0 + sin(phi) u``, ``phi`` in (-pi/2, pi/2), ``e0 = P0/|P0|``, ``P0 = u x n``;
the point of the line on that ray is ``P0 + |n| tan(phi) u``. A direction is visible when its image
lies in the usable disc between the blind centre and the mirror rim
(:meth:`ParaCatadioptricCamera.ray_visible`); on the arc ``d_z(phi) = A cos(phi - phi0)``, so the
visible part is a few intervals of phi found in closed form. Angles in rad, lengths in m.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .camera import ParaCatadioptricCamera
from .kernels import FloatArray
from .lines import closest_point

HALF_PI = 0.5 * np.pi


def _cos_dz(ratio: float) -> float:
    """d_z of the directions imaged at radius ``ratio * a_p``: (1 - ratio^2)/(1 + ratio^2)."""
    return (1.0 - ratio * ratio) / (1.0 + ratio * ratio)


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


def visible(
    camera: ParaCatadioptricCamera, n: ArrayLike, u: ArrayLike, phi_range: ArrayLike | None = None
) -> NDArray[np.bool_]:
    """Whether any part of each line (or segment, by ``phi_range``) images inside the usable disc.

    Closed form: d_z(phi) = A cos(phi - phi0) on the arc, whose range is compared with the d_z
    band [rim, blind] of the disc. (N,) bool. A row of ``phi_range`` equal to (-pi/2, pi/2) (an
    infinite line among segments, :func:`segment_phi_range`) gets exactly the answer of
    ``phi_range=None``.
    """
    n = np.asarray(n, dtype=float)
    u = np.asarray(u, dtype=float)
    every_infinite_seen = camera.rim_ratio >= 1.0 and camera.blind_ratio <= 1.0
    if phi_range is None and every_infinite_seen:
        # an infinite line's arc runs from -u to +u, so d_z takes values arbitrarily close to 0:
        # it always reaches the visible band around the horizon (d_z = 0) when the rim is below it
        return np.ones(n.shape[:-1], dtype=bool)
    uz = u[..., 2]
    ez = (u[..., 0] * n[..., 1] - u[..., 1] * n[..., 0]) / np.sqrt(np.sum(n * n, axis=-1))  # e0_z
    amp = np.hypot(ez, uz)
    rim, blind = _cos_dz(camera.rim_ratio), _cos_dz(camera.blind_ratio)

    def open_arc() -> NDArray[np.bool_]:
        # open arc (-pi/2, pi/2): end values -+u_z (not reached), extremum inside iff e0_z != 0
        if every_infinite_seen:
            return np.ones(amp.shape, dtype=bool)
        dmax = np.where(ez > 0, amp, np.abs(uz))
        dmin = np.where(ez < 0, -amp, -np.abs(uz))
        return (dmax >= rim) & (dmin <= blind)

    if phi_range is None:
        return open_arc()
    pr = np.asarray(phi_range, dtype=float)
    lo, hi = pr[..., 0], pr[..., 1]
    phi0 = np.arctan2(uz, ez)  # d_z = amp cos(phi - phi0)
    d_lo = amp * np.cos(lo - phi0)
    d_hi = amp * np.cos(hi - phi0)
    dmax = np.where((phi0 >= lo) & (phi0 <= hi), amp, np.maximum(d_lo, d_hi))
    anti = np.where(phi0 > 0, phi0 - np.pi, phi0 + np.pi)
    dmin = np.where((anti >= lo) & (anti <= hi), -amp, np.minimum(d_lo, d_hi))
    seen = (dmax >= rim) & (dmin <= blind)
    whole = (lo == -HALF_PI) & (hi == HALF_PI)  # the infinite lines of a mix: as phi_range None
    return np.where(whole, open_arc(), seen) if whole.any() else seen


def arc_directions(n: ArrayLike, u: ArrayLike, phi: ArrayLike, e0: FloatArray | None = None) -> FloatArray:
    """Unit directions d(phi) of each line's image arc; phi (N, M) -> (N, M, 3) (``e0`` of
    :func:`arc_basis` if the caller has it)."""
    if e0 is None:
        e0, _ = arc_basis(n, u)
    phi = np.asarray(phi, dtype=float)
    return np.cos(phi)[..., None] * e0[:, None, :] + np.sin(phi)[..., None] * np.asarray(u, dtype=float)[:, None, :]


def visible_arc_intervals(
    camera: ParaCatadioptricCamera,
    n: ArrayLike,
    u: ArrayLike,
    phi_range: ArrayLike | None = None,
    e0: FloatArray | None = None,
) -> tuple[FloatArray, FloatArray]:
    """The visible part of each line's arc as up to 4 disjoint phi intervals: (start, length) (N, 4) [rad].

    Closed form (as :func:`visible`): on the arc ``d_z(phi) = A cos(phi - phi0)``, and a direction
    images inside the usable disc iff d_z is in the band [rim, blind] of :func:`_cos_dz`, i.e.
    ``phi - phi0`` in ``+-[alpha, beta]`` (``alpha = acos(blind/A)``, ``beta = acos(rim/A)``,
    arguments clipped to [-1, 1]), taken modulo 2 pi and intersected with the arc window
    (``phi_range``, or the open half circle (-pi/2, pi/2)). Intervals of zero length are empty.
    """
    u = np.asarray(u, dtype=float)
    if e0 is None:
        e0, _ = arc_basis(n, u)
    ez, uz = e0[:, 2], u[:, 2]
    amp = np.maximum(np.hypot(ez, uz), 1e-300)
    ends = np.arccos(
        np.clip(np.array([[_cos_dz(camera.blind_ratio)], [_cos_dz(camera.rim_ratio)]]) / amp, -1.0, 1.0)
    )  # alpha, beta (2, N)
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


#: The shifts of the arc intervals by a turn (see :func:`visible_arc_intervals`).
_TURNS = np.array([0.0, -2.0 * np.pi, 0.0, 2.0 * np.pi])
_SLOTS = np.arange(1, 5)


def sample_visible_arc(
    camera: ParaCatadioptricCamera,
    n: ArrayLike,
    u: ArrayLike,
    count: int,
    phi_range: ArrayLike | None = None,
) -> tuple[FloatArray, NDArray[np.bool_]]:
    """``count`` directions per line spread evenly (in arc angle) over its visible part: the
    midpoints of ``count`` equal pieces of :func:`visible_arc_intervals` laid end to end (in phi order).

    Returns rays (N, count, 3) and a mask (N, count), all False for a line with no visible part.
    """
    u = np.asarray(u, dtype=float)
    e0, _ = arc_basis(n, u)
    N = len(u)
    starts, length = visible_arc_intervals(camera, n, u, phi_range, e0)
    rows = np.arange(N)[:, None]
    order = np.argsort(starts, axis=-1)
    starts, length = starts[rows, order], length[rows, order]
    before = np.cumsum(length, axis=-1) - length  # arc length before each interval
    total = before[:, -1] + length[:, -1]
    t = ((np.arange(count) + 0.5) / count) * total[:, None]  # (N, count)
    inside = (t[..., None] >= before[:, None, :]) & (length[:, None, :] > 0)
    j = np.maximum((inside * _SLOTS).max(axis=-1) - 1, 0)  # the last non-empty interval starting before t
    phi = starts[rows, j] + (t - before[rows, j])
    mask = np.broadcast_to((total > 0)[:, None], (N, count)).copy()
    return arc_directions(n, u, np.where(mask, phi, 0.0), e0), mask
