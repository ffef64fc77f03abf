"""Line-image conics, the features s and their interaction matrix L (paper eq. 9-21), vectorised.

Derivation with the projection of eq. (3) (the paper's eq. 8/10 belong to x = a_p X/(rho - Z)):
the ray of image point (x, y) is ``(2 a_p x, 2 a_p y, a_p^2 - r^2)`` (up to scale), and it lies in
the interpretation plane ``n . X = 0`` (eq. 7) iff ``p^T A p = 0`` with ``p = (x, y, 1)`` and

    A = [[ n_z,       0,        -a_p n_x   ],
         [ 0,         n_z,      -a_p n_y   ],
         [ -a_p n_x,  -a_p n_y, -a_p^2 n_z ]]                       (eq. 10, signs corrected)

so ``s = (A3/A5, A4/A5) = (n_x, n_y) / (a_p n_z)`` (eq. 17; opposite sign to the printed one).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .kernels import SCALAR_LINES, Entry, FloatArray
from .se3 import skew


def line_conic(n: ArrayLike, a_p: float) -> FloatArray:
    """Eq. (9)-(10), (12): metric conic A with ``p^T A p = 0`` for the line of normal n.

    n (3,) or (N, 3) [m, any scale]; a_p [m]. Returns (3, 3) or (N, 3, 3).
    """
    n = np.asarray(n, dtype=float)
    nx, ny, nz = n[..., 0], n[..., 1], n[..., 2]
    z = np.zeros_like(nx)
    return np.stack(
        [
            np.stack([nz, z, -a_p * nx], -1),
            np.stack([z, nz, -a_p * ny], -1),
            np.stack([-a_p * nx, -a_p * ny, -a_p * a_p * nz], -1),
        ],
        -2,
    )


def conic_to_pixel(A: ArrayLike, K: ArrayLike) -> FloatArray:
    """Eq. (11): the conic in pixels, ``K^-T A K^-1``; (..., 3, 3) -> (..., 3, 3)."""
    Ki = np.linalg.inv(np.asarray(K, dtype=float))
    return Ki.T @ np.asarray(A, dtype=float) @ Ki


def conic_circle(n: ArrayLike, a_p: float) -> tuple[FloatArray, FloatArray]:
    """Centre (N, 2) and radius (N,) of the metric circle of eq. (10) (n_z != 0).

    ``x^2 + y^2 - 2 a_p (n_x x + n_y y)/n_z - a_p^2 = 0``: centre ``a_p (n_x, n_y)/n_z``,
    radius ``a_p |n| / |n_z|``. The circle always cuts the horizon (radius a_p) at two antipodal points.
    """
    n = np.asarray(n, dtype=float)
    centre = a_p * n[..., :2] / n[..., 2:3]
    radius = a_p * np.linalg.norm(n, axis=-1) / np.abs(n[..., 2])
    return centre, radius


def line_features(n: ArrayLike, a_p: float) -> FloatArray:
    """Eq. (17): ``s = (A3/A5, A4/A5) = (n_x, n_y)/(a_p n_z)`` [1/m]; (3,) or (N, 3) -> (2,) or (N, 2).

    Independent of the scale (and sign) of n. Infinite where n_z = 0 (plane through the mirror axis).
    """
    n = np.asarray(n, dtype=float)
    if n.size <= 3 * SCALAR_LINES:  # a few lines: Python floats (the same bits as the arrays)
        rows = n.reshape(-1, 3).tolist()
        try:
            return np.array([v for x, y, z in rows for v in (x / (a_p * z), y / (a_p * z))]).reshape(
                n.shape[:-1] + (2,)
            )
        except ZeroDivisionError:  # n_z = 0: the array evaluation gives the infinities
            pass
    with np.errstate(divide="ignore", invalid="ignore"):
        return n[..., :2] / (a_p * n[..., 2:3])


def normals_from_features(s: ArrayLike, a_p: float) -> FloatArray:
    """Inverse of eq. (17) up to scale: the unit normal ``(a_p s_x, a_p s_y, 1)/|.|`` of features s."""
    s = np.asarray(s, dtype=float)
    n = np.concatenate([a_p * s, np.ones(s.shape[:-1] + (1,))], axis=-1)
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


def normal_interaction(n: ArrayLike, u: ArrayLike) -> FloatArray:
    """Eq. (19)-(20): dn/dr = [[u]x, [n]x], since ``n' = -v x u - w x n``; (N, 3) x2 -> (N, 3, 6)."""
    return np.concatenate([skew(u), skew(n)], axis=-1)


def line_interaction(n: ArrayLike, u: ArrayLike, a_p: float) -> FloatArray:
    """Eq. (18)-(21): the 2x6 interaction matrix L = (ds/dn)(dn/dr) of each line, ``s' = L T``.

    n [m] and u (unit) in the camera frame, (..., 3) each; columns (vx, vy, vz, wx, wy, wz).
    ``ds/dn = 1/(a_p n_z) [[1, 0, -n_x/n_z], [0, 1, -n_y/n_z]]``. In closed form L = [A B] with
    A = -1/(a_p n_z) [[-n_x u_y/n_z, u_z + n_x u_x/n_z, -u_y], [-u_z - n_y u_y/n_z, n_y u_x/n_z, u_x]]
    (as printed) and B = -1/(a_p n_z) [[-n_x n_y/n_z, n_z + n_x^2/n_z, -n_y],
    [-n_z - n_y^2/n_z, n_x n_y/n_z, n_x]] (the printed "1 +" is "n_z +").
    Returns (..., 2, 6); translational columns in 1/m^2 (per m/s), rotational in 1/m; inf where
    n_z = 0 (plane through the mirror axis), as s.

    A few lines (one pose) are computed in Python floats, more (or a batch of poses) on arrays:
    :func:`interaction_entries` either way, so both give the same bits.
    """
    n = np.asarray(n, dtype=float)
    u = np.asarray(u, dtype=float)
    shape = n.shape[:-1] + (2, 6)
    if n.size <= 3 * SCALAR_LINES:
        pairs = zip(n.reshape(-1, 3).tolist(), u.reshape(-1, 3).tolist())
        try:
            return np.array([x for nl, ul in pairs for x in interaction_entries(*nl, *ul, a_p)]).reshape(shape)
        except ZeroDivisionError:  # n_z = 0: the array evaluation gives the infinities
            pass
    L = np.empty(n.shape[:-1] + (12,))
    with np.errstate(divide="ignore", invalid="ignore"):
        for i, entry in enumerate(
            interaction_entries(n[..., 0], n[..., 1], n[..., 2], u[..., 0], u[..., 1], u[..., 2], a_p)
        ):
            L[..., i] = entry
    return L.reshape(shape)


def interaction_entries(
    nx: Entry, ny: Entry, nz: Entry, ux: Entry, uy: Entry, uz: Entry, a_p: float
) -> tuple[Entry, ...]:
    """The 12 entries of one line's L, row-major, from n and u (Python floats, or arrays for many lines).

    Row r is ``c (g_r x u, g_r x n)`` with ``c = 1/(a_p n_z)``, ``g_1 = (1, 0, -n_x/n_z)``,
    ``g_2 = (0, 1, -n_y/n_z)`` (eq. 20-21, since ``g^T [m]x = (g x m)^T``): with ``p = c n_x/n_z``,
    ``q = c n_y/n_z``, ``c g_1 x m = (p m_y, -(p m_x + c m_z), c m_y)`` and
    ``c g_2 x m = (c m_z + q m_y, -q m_x, -c m_x)``, for m = u then n.
    """
    c = 1.0 / (a_p * nz)
    p = c * (nx / nz)
    q = c * (ny / nz)
    cuz, cnz = c * uz, c * nz
    return (
        p * uy,
        -(p * ux + cuz),
        c * uy,
        p * ny,
        -(p * nx + cnz),
        c * ny,
        cuz + q * uy,
        -(q * ux),
        -(c * ux),
        cnz + q * ny,
        -(q * nx),
        -(c * nx),
    )


def stack_interaction(L: ArrayLike) -> FloatArray:
    """Eq. (25): ``L = [L_1^T ... L_N^T]^T`` for k features per line (2 for eq. 17, 3 for the
    sphere features of :mod:`.unified_features`); (..., N, k, 6) -> (..., kN, 6)."""
    L = np.asarray(L, dtype=float)
    return L.reshape(L.shape[:-3] + (L.shape[-3] * L.shape[-2], L.shape[-1]))
