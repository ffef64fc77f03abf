"""3D lines in Pluecker coordinates (paper eq. 5-6), vectorised over N lines.

A line is ``(n, u)``: ``u`` a unit direction, ``n = P x u`` for any point P of the line, so ``n`` is
normal to the interpretation plane (eq. 7) through the mirror focus and ``|n|`` is the line's
distance to the focus [m]. Change of frame: ``u_c = R u_w``, ``n_c = R n_w + t x u_c``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import ScenarioError
from .se3 import cross, skew

FloatArray = NDArray[np.float64]

#: |u| may differ from 1 and u.n from 0 by this much (relative) and be corrected with a report;
#: the paper's Section 4 values are rounded to 4 decimals (errors ~1e-4). Beyond it: an error.
PLUECKER_TOLERANCE = 1e-2
#: A line closer than this to the focus [m] passes through it: its image is degenerate.
MIN_DISTANCE = 1e-6


@dataclass(frozen=True, eq=False)
class Lines:
    """N lines in the world frame: ``n`` (N, 3) [m], ``u`` (N, 3) unit, optional finite segments.

    ``segments`` (N, 2, 3) holds end points where the scenario gave them (two-point lines), else
    None. ``corrections`` lists one human-readable line per input that was re-orthogonalised.
    """

    n: FloatArray
    u: FloatArray
    segments: FloatArray | None = None
    corrections: tuple[str, ...] = field(default=())

    def __post_init__(self) -> None:
        for name in ("n", "u"):
            a = np.array(getattr(self, name), dtype=float)
            a.setflags(write=False)
            object.__setattr__(self, name, a)

    def __len__(self) -> int:
        return len(self.n)

    def in_camera(self, cMo: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """(n_c, u_c) in the camera frame of pose ``cMo`` (4, 4); see :func:`transform_lines`."""
        return transform_lines(cMo, self.n, self.u)


def transform_lines(cMo: ArrayLike, n: ArrayLike, u: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Pluecker change of frame: ``u_c = R u``, ``n_c = R n + t x u_c``.

    ``cMo`` (..., 4, 4), n and u (N, 3) -> (..., N, 3) each.
    """
    cMo = np.asarray(cMo, dtype=float)
    Rt = np.swapaxes(cMo[..., :3, :3], -1, -2)
    u_c = np.asarray(u, dtype=float) @ Rt
    # t x u_c = [t]x u_c, as a row-vector product u_c [t]x^T
    n_c = np.asarray(n, dtype=float) @ Rt + u_c @ np.swapaxes(skew(cMo[..., :3, 3]), -1, -2)
    return n_c, u_c


def closest_point(n: ArrayLike, u: ArrayLike) -> FloatArray:
    """Point of each line closest to the origin: ``P0 = u x n`` (N, 3) [m]."""
    return cross(u, n)


def points_on_lines(n: ArrayLike, u: ArrayLike, t: ArrayLike) -> FloatArray:
    """Points ``P0 + t u`` of each line for abscissae t [m]; (N, 3), (N, 3), (N, M) -> (N, M, 3)."""
    u = np.asarray(u, dtype=float)
    P0 = closest_point(n, u)
    return P0[:, None, :] + np.asarray(t, dtype=float)[..., None] * u[:, None, :]


def normalize_pluecker(n: ArrayLike, u: ArrayLike, where: str = "lines") -> tuple[FloatArray, FloatArray, list[str]]:
    """Make (n, u) a valid Pluecker pair: |u| = 1 and u.n = 0, reporting every correction.

    ``u`` is rescaled to unit length with ``n`` scaled alike (so ``n = P x u`` keeps its point P);
    then the component of ``n`` along ``u`` is removed. Deviations up to
    :data:`PLUECKER_TOLERANCE` (relative) are corrected; larger ones, non-finite values, a zero u
    or a line through the focus raise :class:`ScenarioError` naming ``where[i]``.
    """
    n = np.atleast_2d(np.asarray(n, dtype=float)).copy()
    u = np.atleast_2d(np.asarray(u, dtype=float)).copy()
    notes: list[str] = []
    for i in range(len(u)):
        at = f"{where}[{i}]"
        if not (np.all(np.isfinite(n[i])) and np.all(np.isfinite(u[i]))):
            raise ScenarioError(at, "n and u must be finite numbers")
        nu = float(np.linalg.norm(u[i]))
        if nu < 1e-12:
            raise ScenarioError(f"{at}.u", "is the zero vector, not a direction")
        if abs(nu - 1.0) > PLUECKER_TOLERANCE:
            raise ScenarioError(f"{at}.u", f"must be a unit vector, |u| = {nu:.6g}")
        if abs(nu - 1.0) > 1e-12:  # exact inputs (e.g. our own exports) stay bit for bit
            u[i] /= nu
            n[i] /= nu
        nn = float(np.linalg.norm(n[i]))
        if nn < MIN_DISTANCE:
            raise ScenarioError(f"{at}.n", "is zero: the line passes through the mirror focus and has no conic image")
        dot = float(u[i] @ n[i])
        if abs(dot) > PLUECKER_TOLERANCE * nn:
            raise ScenarioError(at, f"u.n = {dot:.3g} is not 0: n must be normal to u (Pluecker constraint)")
        if abs(dot) > 1e-12 * nn:
            n[i] -= dot * u[i]
        if abs(nu - 1.0) > 1e-12 or abs(dot) > 1e-12 * nn:
            notes.append(f"{at}: re-orthogonalised (|u| was {nu:.7f}, u.n was {dot:.2e}; n moved by {abs(dot):.2e} m)")
    return n, u, notes


def lines_from_points(P1: ArrayLike, P2: ArrayLike, where: str = "lines") -> tuple[FloatArray, FloatArray]:
    """Pluecker (n, u) of the lines through point pairs (N, 3), (N, 3) [m]: ``u = (P2-P1)/|P2-P1|``, ``n = P1 x u``."""
    P1 = np.atleast_2d(np.asarray(P1, dtype=float))
    P2 = np.atleast_2d(np.asarray(P2, dtype=float))
    d = P2 - P1
    length = np.linalg.norm(d, axis=-1)
    for i in np.flatnonzero(~np.isfinite(length) | (length < 1e-9)):
        raise ScenarioError(f"{where}[{i}].points", "the two points are equal (or not finite): they define no line")
    u = d / length[:, None]
    return cross(P1, u), u
