"""3D lines in Pluecker coordinates (paper eq. 5-6), vectorised over N lines.

A line is ``(n, u)``: ``u`` a unit direction, ``n = P x u`` for any point P of the line, so ``n`` is
normal to the interpretation plane (eq. 7) through the mirror focus and ``|n|`` is the line's
distance to the focus [m]. Change of frame: ``u_c = R u_w``, ``n_c = R n_w + t x u_c``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ScenarioError
from .kernels import SCALAR_LINES, Entry, FloatArray
from .se3 import cross

#: |u| may differ from 1 and u.n from 0 by this much (relative) and be corrected with a report;
#: the paper's Section 4 values are rounded to 4 decimals (errors ~1e-4). Beyond it: an error.
PLUECKER_TOLERANCE = 1e-2
#: A line closer than this to the focus [m] passes through it: its image is degenerate.
MIN_DISTANCE = 1e-6
#: Lines and segment end points farther than this from the world origin [m] are refused (the
#: poses are within 1 km too): nothing a sensor of a few centimetres can servo on.
MAX_DISTANCE = 1e3


@dataclass(frozen=True, eq=False)
class Lines:
    """N lines in the world frame: ``n`` (N, 3) [m], ``u`` (N, 3) unit, optional finite segments.

    ``segments`` (N, 2, 3) [m] holds the two end points of each line given as a segment (a
    two-point line); the rows of the lines given as infinite Pluecker lines are NaN, so one
    scenario may mix both kinds (:attr:`finite` is the mask of segments). ``segments`` is None
    when every line is infinite (an all-NaN array is stored as None). ``corrections`` lists one
    human-readable line per input that was re-orthogonalised.
    """

    n: FloatArray
    u: FloatArray
    segments: FloatArray | None = None
    corrections: tuple[str, ...] = field(default=())
    #: (n rows, u rows) as lists of Python floats, for the scalar kernels (set from n and u).
    rows: tuple[list, list] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        for name in ("n", "u"):
            a = np.array(getattr(self, name), dtype=float)
            a.setflags(write=False)
            object.__setattr__(self, name, a)
        if self.segments is not None:
            seg = np.array(self.segments, dtype=float)
            if seg.shape != (len(self.n), 2, 3):
                raise ScenarioError("lines", f"segments must be an (N, 2, 3) array, got shape {seg.shape}")
            seg = np.where(np.all(np.isfinite(seg), axis=(-1, -2))[:, None, None], seg, np.nan)
            if np.all(np.isnan(seg)):
                seg = None
            else:
                seg.setflags(write=False)
            object.__setattr__(self, "segments", seg)
        object.__setattr__(self, "rows", (self.n.tolist(), self.u.tolist()))  # for the scalar frame change

    def __len__(self) -> int:
        return len(self.n)

    @property
    def finite(self) -> NDArray[np.bool_]:
        """(N,) True for the lines given as finite segments, False for infinite lines."""
        if self.segments is None:
            return np.zeros(len(self.n), dtype=bool)
        return ~np.isnan(self.segments[:, 0, 0])

    def in_camera(self, cMo: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """(n_c, u_c) in the camera frame of pose ``cMo`` (..., 4, 4); see :func:`transform_lines`."""
        return _transform(np.asarray(cMo, dtype=float), self.n, self.u, *self.rows)

    def segments_in(self, cMo: ArrayLike) -> FloatArray | None:
        """Segment end points (N, 2, 3) in the camera frame of ``cMo`` (..., 4, 4): (..., N, 2, 3)
        (``X_c = R X_w + t``; NaN rows for the infinite lines of a mix), or None when every line
        is infinite."""
        if self.segments is None:
            return None
        cMo = np.asarray(cMo, dtype=float)
        R = cMo[..., None, None, :3, :3]
        return (R @ self.segments[..., None])[..., 0] + cMo[..., None, None, :3, 3]


def transform_lines(cMo: ArrayLike, n: ArrayLike, u: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Pluecker change of frame: ``u_c = R u``, ``n_c = R n + t x u_c``.

    ``cMo`` (..., 4, 4), n and u (N, 3) -> (..., N, 3) each.
    """
    n = np.asarray(n, dtype=float)
    return _transform(
        np.asarray(cMo, dtype=float), n, np.asarray(u, dtype=float), n.tolist(), np.asarray(u, dtype=float).tolist()
    )


def _transform(
    cMo: FloatArray, n: FloatArray, u: FloatArray, n_rows: list, u_rows: list
) -> tuple[FloatArray, FloatArray]:
    """:func:`transform_lines`, with the lines also given as lists of rows (Python floats).

    :func:`frame_change_entries` is a kernel (:mod:`~paraservo_viz.core.kernels`): per line in Python
    floats (one pose, a few lines) or on arrays (poses x lines), the same bits either way.
    Returns views into one (..., N, 6) array ``[n_c | u_c]``.
    """
    lead, N = cMo.shape[:-2], len(n)
    if cMo.size == 16:  # one pose: its entries as Python floats
        c = cMo.reshape(16).tolist()
        pose = c[0:3] + c[4:7] + c[8:11] + [c[3], c[7], c[11]]
        if N <= SCALAR_LINES:  # ... and the lines too
            flat = [x for nl, ul in zip(n_rows, u_rows) for x in frame_change_entries(*pose, *nl, *ul)]
            out = np.array(flat).reshape(lead + (N, 6))
        else:  # ... the lines as (N,) arrays
            out = np.stack(frame_change_entries(*pose, *n.T, *u.T), axis=-1).reshape(lead + (N, 6))
    else:  # a batch: the poses on the inner axis of (N, B) arrays
        m = cMo.reshape((-1, 16))
        pose = [m[:, k] for k in (0, 1, 2, 4, 5, 6, 8, 9, 10, 3, 7, 11)]
        entries = frame_change_entries(*pose, *n.T[..., None], *u.T[..., None])
        out = np.empty((len(m), N, 6))
        for k, x in enumerate(entries):
            out[..., k] = x.T
        out = out.reshape(lead + (N, 6))
    return out[..., :3], out[..., 3:]


def frame_change_entries(
    r00: Entry,
    r01: Entry,
    r02: Entry,
    r10: Entry,
    r11: Entry,
    r12: Entry,
    r20: Entry,
    r21: Entry,
    r22: Entry,
    tx: Entry,
    ty: Entry,
    tz: Entry,
    nx: Entry,
    ny: Entry,
    nz: Entry,
    ux: Entry,
    uy: Entry,
    uz: Entry,
) -> tuple[Entry, ...]:
    """``(n_c, u_c)`` of one line (n, u) for the pose (R, t), written out: ``u_c = R u``,
    ``n_c = R n + t x u_c`` (Python floats, or arrays broadcasting poses against lines)."""
    ucx = r00 * ux + r01 * uy + r02 * uz
    ucy = r10 * ux + r11 * uy + r12 * uz
    ucz = r20 * ux + r21 * uy + r22 * uz
    return (
        r00 * nx + r01 * ny + r02 * nz + (ty * ucz - tz * ucy),
        r10 * nx + r11 * ny + r12 * nz + (tz * ucx - tx * ucz),
        r20 * nx + r21 * ny + r22 * nz + (tx * ucy - ty * ucx),
        ucx,
        ucy,
        ucz,
    )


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
    or a line over :data:`MAX_DISTANCE` away raise :class:`ScenarioError`
    naming ``where[i]`` (the first offending line). ``n = 0`` (a line through the origin of its
    frame) is kept: in the world frame that is a valid line; a line through the mirror focus is a
    camera-frame property, refused by the sensor's check at the poses used.

    Vectorised: the lines that are exact (the common case) are screened as arrays; only those that
    need a correction or fail (with a margin, so the screen never misses one) go through the per-line
    arithmetic of :func:`_normalize_one`, which gives the same bits and messages as before.
    """
    n = np.atleast_2d(np.asarray(n, dtype=float)).copy()
    u = np.atleast_2d(np.asarray(u, dtype=float)).copy()
    with np.errstate(all="ignore"):  # non-finite rows are flagged, then refused line by line
        nu = np.sqrt(np.sum(u * u, axis=-1))
        nn = np.sqrt(np.sum(n * n, axis=-1))
        dot = np.abs(np.sum(u * n, axis=-1))
        flag = ~(np.all(np.isfinite(n), axis=-1) & np.all(np.isfinite(u), axis=-1))
        flag |= ~(np.abs(nu - 1.0) <= 0.5e-12) | ~(nn >= 2.0 * MIN_DISTANCE) | ~(nn <= 0.5 * MAX_DISTANCE)
        flag |= ~(dot <= 0.5e-12 * nn)
    notes: list[str] = []
    with np.errstate(over="ignore", invalid="ignore"):  # |u| = inf of a 1e308 entry: refused, not warned
        for i in np.flatnonzero(flag).tolist():
            note = _normalize_one(n, u, i, f"{where}[{i}]")
            if note:
                notes.append(note)
    return n, u, notes


def _normalize_one(n: FloatArray, u: FloatArray, i: int, at: str) -> str | None:
    """:func:`normalize_pluecker` of row i, in place: raises, or returns the correction's note (or None)."""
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
    if nn > MAX_DISTANCE:
        raise ScenarioError(f"{at}.n", f"|n| = {nn:.3g} m: the line is over {MAX_DISTANCE:g} m from the origin")
    # n = 0 is a line through the world origin: a valid line (whether it passes through the mirror
    # focus depends on the pose: the camera-frame n is checked where the poses are known). Below
    # MIN_DISTANCE the Pluecker constraint is relative to MIN_DISTANCE, not to |n|.
    scale = max(nn, MIN_DISTANCE)
    dot = float(u[i] @ n[i])
    if abs(dot) > PLUECKER_TOLERANCE * scale:
        raise ScenarioError(at, f"u.n = {dot:.3g} is not 0: n must be normal to u (Pluecker constraint)")
    if abs(dot) > 1e-12 * scale:
        n[i] -= dot * u[i]
    if abs(nu - 1.0) > 1e-12 or abs(dot) > 1e-12 * scale:
        return f"{at}: re-orthogonalised (|u| was {nu:.7f}, u.n was {dot:.2e}; n moved by {abs(dot):.2e} m)"
    return None


def lines_from_points(
    P1: ArrayLike, P2: ArrayLike, where: str = "lines", index: Sequence[int] | None = None
) -> tuple[FloatArray, FloatArray]:
    """Pluecker (n, u) of the lines through point pairs (N, 3), (N, 3) [m]: ``u = (P2-P1)/|P2-P1|``, ``n = P1 x u``.

    Points over :data:`MAX_DISTANCE` from the origin, equal or non-finite points are refused
    (:class:`ScenarioError` naming ``where[i].points`` for the first offending row, ``i`` its entry
    of ``index``, the rows' indices in the caller's list, default 0..N-1)."""
    P1 = np.atleast_2d(np.asarray(P1, dtype=float))
    P2 = np.atleast_2d(np.asarray(P2, dtype=float))
    with np.errstate(all="ignore"):
        d = P2 - P1
        length = np.linalg.norm(d, axis=-1)
        far = ~(np.maximum(np.linalg.norm(P1, axis=-1), np.linalg.norm(P2, axis=-1)) <= MAX_DISTANCE)
    for i in np.flatnonzero(far | ~np.isfinite(length) | (length < 1e-9)):
        at = f"{where}[{i if index is None else index[i]}].points"
        if far[i] and np.all(np.isfinite(P1[i])) and np.all(np.isfinite(P2[i])):
            raise ScenarioError(at, f"a point is over {MAX_DISTANCE:g} m from the origin")
        raise ScenarioError(at, "the two points are equal (or not finite): they define no line")
    u = d / length[:, None]
    return cross(P1, u), u
