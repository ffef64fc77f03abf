"""Rigid-body poses and twists (pure numpy, vectorised over leading axes).

Conventions (``docs/conventions.md``):

* A pose vector ``r = (tx, ty, tz, tux, tuy, tuz)`` is ``cMo``, the pose of the world (object) frame
  in the camera frame: ``X_c = R X_w + t`` with ``R = exp([theta u]x)``. Translation in metres,
  rotation vector ``theta u`` in radians. Identical to ViSP's ``vpHomogeneousMatrix(tx,...,tuz)``.
* A twist ``T = (vx, vy, vz, wx, wy, wz)`` is the camera's velocity in its own frame (m/s, rad/s).
  Over ``dt`` the camera frame moves by ``exp(T dt)`` and ``cMo`` becomes ``exp(T dt)^-1 cMo``.

The exponential is the exact closed form (Rodrigues plus the SE(3) left Jacobian), identical to
``scipy.spatial.transform.RigidTransform.from_exp_coords`` (the test oracle) but ~10x cheaper per
call, which the 50 us servo-iteration budget needs (see README, "Libraries").
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from .kernels import Entry, FloatArray

_SMALL_ANGLE = 1e-2


def skew(w: ArrayLike) -> FloatArray:
    """``[w]x`` so that ``skew(w) @ x == cross(w, x)``; shape (..., 3) -> (..., 3, 3)."""
    w = np.asarray(w, dtype=float)
    out = np.zeros(w.shape[:-1] + (3, 3))
    out[..., 0, 1] = -w[..., 2]
    out[..., 0, 2] = w[..., 1]
    out[..., 1, 0] = w[..., 2]
    out[..., 1, 2] = -w[..., 0]
    out[..., 2, 0] = -w[..., 1]
    out[..., 2, 1] = w[..., 0]
    return out


def cross(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """``a x b`` over the last axis (numpy's ``np.cross`` costs ~15 us on small arrays)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    return a[..., _I1] * b[..., _I2] - a[..., _I2] * b[..., _I1]


_I1 = np.array([1, 2, 0])
_I2 = np.array([2, 0, 1])


def _exp_coefficients(theta: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """sin(t)/t, (1-cos t)/t^2 and (t - sin t)/t^3, with Taylor series below 1e-2 rad (arrays;
    :func:`_exp_coefficients_scalar` is the same for one angle)."""
    if theta.ndim == 0:
        return tuple(np.float64(x) for x in _exp_coefficients_scalar(float(theta)))  # type: ignore[return-value]
    small = theta < _SMALL_ANGLE
    t2 = theta * theta
    if small.all():  # the same values as the np.where below, without the unused sin and cos
        return 1.0 - t2 / 6.0, 0.5 - t2 / 24.0, 1.0 / 6.0 - t2 / 120.0
    t = np.where(small, 1.0, theta)
    st, ct = np.sin(t), np.cos(t)
    a = np.where(small, 1.0 - t2 / 6.0, st / t)
    b = np.where(small, 0.5 - t2 / 24.0, (1.0 - ct) / (t * t))
    c = np.where(small, 1.0 / 6.0 - t2 / 120.0, (t - st) / (t * t * t))
    return a, b, c


def _exp_coefficients_scalar(t: float) -> tuple[float, float, float]:
    """:func:`_exp_coefficients` of one angle t [rad] in Python floats (~10x cheaper than numpy)."""
    if t < _SMALL_ANGLE:
        t2 = t * t
        return 1.0 - t2 / 6.0, 0.5 - t2 / 24.0, 1.0 / 6.0 - t2 / 120.0
    st, ct = math.sin(t), math.cos(t)
    return st / t, (1.0 - ct) / (t * t), (t - st) / (t * t * t)


def rotation_from_thetau(thetau: ArrayLike) -> FloatArray:
    """Rodrigues' formula: rotation vector theta*u [rad] -> rotation matrix; (..., 3) -> (..., 3, 3).

    ``R = I + a W + b W^2`` with ``W = [theta u]x`` and the coefficients of :func:`_exp_coefficients`.
    """
    w = np.asarray(thetau, dtype=float)
    entries, one = _columns(w)
    return _stack(_rotation_entries(*entries, _SCALAR if one else _ARRAY), w.shape[:-1], (3, 3), one)


def thetau_from_rotation(R: ArrayLike) -> FloatArray:
    """Rotation matrix -> rotation vector theta*u [rad], theta in [0, pi]; (..., 3, 3) -> (..., 3).

    Goes through the unit quaternion (largest-pivot extraction), so it is accurate at theta near 0
    and near pi alike.
    """
    R = np.asarray(R, dtype=float)
    entries, one = _columns(R.reshape(R.shape[:-2] + (9,)))
    return _stack(_thetau_entries(*entries, _SCALAR if one else _ARRAY), R.shape[:-2], (3,), one)


def pose_to_matrix(r: ArrayLike) -> FloatArray:
    """Pose vector ``r = (t [m], theta u [rad])`` -> homogeneous matrix ``cMo``; (..., 6) -> (..., 4, 4)."""
    r = np.asarray(r, dtype=float)
    (tx, ty, tz, *w), one = _columns(r)
    R = _rotation_entries(*w, _SCALAR if one else _ARRAY)
    return _stack((*R[0:3], tx, *R[3:6], ty, *R[6:9], tz, 0.0, 0.0, 0.0, 1.0), r.shape[:-1], (4, 4), one)


def matrix_to_pose(M: ArrayLike) -> FloatArray:
    """Homogeneous matrix -> pose vector ``(t, theta u)``; (..., 4, 4) -> (..., 6)."""
    M = np.asarray(M, dtype=float)
    m, one = _columns(M.reshape(M.shape[:-2] + (16,)))
    thetau = _thetau_entries(*m[0:3], *m[4:7], *m[8:11], _SCALAR if one else _ARRAY)
    return _stack((m[3], m[7], m[11], *thetau), M.shape[:-2], (6,), one)


class _Ops(NamedTuple):
    """The few non-arithmetic operations of the entry-wise formulas, for Python floats or arrays."""

    sqrt: Callable
    coefficients: Callable
    where: Callable


_SCALAR = _Ops(math.sqrt, _exp_coefficients_scalar, lambda c, a, b: a if c else b)
_ARRAY = _Ops(np.sqrt, _exp_coefficients, np.where)


def _columns(a: FloatArray) -> tuple[list[Entry], bool]:
    """The last-axis entries of ``a``: Python floats for one item (cheap scalar arithmetic), else arrays."""
    if a.ndim == 1:
        return a.tolist(), True
    return [a[..., i] for i in range(a.shape[-1])], False


def _stack(
    entries: tuple[Entry, ...] | list[Entry], lead: tuple[int, ...], shape: tuple[int, ...], one: bool
) -> FloatArray:
    """Entries (Python floats or arrays of shape ``lead``) -> one array ``lead + shape``."""
    if one:
        return np.array(entries, dtype=float).reshape(lead + shape)
    out = np.empty(lead + (len(entries),))
    for i, x in enumerate(entries):
        out[..., i] = x
    return out.reshape(lead + shape)


def _rotation_entries(wx: Entry, wy: Entry, wz: Entry, ops: _Ops) -> tuple[Entry, ...]:
    """The 9 entries (row-major) of ``exp([w]x)``, Rodrigues' formula written out (see :func:`_rodrigues`)."""
    t2 = wx * wx + wy * wy + wz * wz
    a, b, _ = ops.coefficients(ops.sqrt(t2))
    return _rodrigues(wx, wy, wz, _square_entries(wx, wy, wz, t2), a, b)


def _square_entries(wx: Entry, wy: Entry, wz: Entry, t2: Entry) -> tuple[Entry, ...]:
    """The distinct entries (00, 11, 22, 01, 02, 12) of ``W^2 = w w^T - |w|^2 I``, ``W = [w]x``, t2 = |w|^2."""
    return wx * wx - t2, wy * wy - t2, wz * wz - t2, wx * wy, wx * wz, wy * wz


def _rodrigues(wx: Entry, wy: Entry, wz: Entry, squares: tuple[Entry, ...], a: Entry, b: Entry) -> tuple[Entry, ...]:
    """``I + a W + b W^2`` (9 entries, row-major) with ``W = [w]x`` and W^2 by :func:`_square_entries`."""
    s00, s11, s22, s01, s02, s12 = squares
    return (
        1 + b * s00,
        -a * wz + b * s01,
        a * wy + b * s02,
        a * wz + b * s01,
        1 + b * s11,
        -a * wx + b * s12,
        -a * wy + b * s02,
        a * wx + b * s12,
        1 + b * s22,
    )


def _thetau_entries(
    r00: Entry,
    r01: Entry,
    r02: Entry,
    r10: Entry,
    r11: Entry,
    r12: Entry,
    r20: Entry,
    r21: Entry,
    r22: Entry,
    ops: _Ops,
) -> tuple[Entry, Entry, Entry]:
    """theta u of the rotation (9 entries, row-major) through its unit quaternion q = (w, x, y, z).

    Each candidate is ``4 q_k q`` for the pivot k in (w, x, y, z); the largest of
    ``(tr, r00, r11, r22)`` (the first one on ties) picks the best conditioned.
    """
    tr = r00 + r11 + r22
    candidates = (
        (1 + tr, r21 - r12, r02 - r20, r10 - r01),
        (r21 - r12, 1 + 2 * r00 - tr, r01 + r10, r02 + r20),
        (r02 - r20, r01 + r10, 1 + 2 * r11 - tr, r12 + r21),
        (r10 - r01, r02 + r20, r12 + r21, 1 + 2 * r22 - tr),
    )
    first = (tr >= r00) & (tr >= r11) & (tr >= r22)
    second = (r00 >= r11) & (r00 >= r22)
    third = r11 >= r22
    q = [ops.where(first, c0, ops.where(second, c1, ops.where(third, c2, c3))) for c0, c1, c2, c3 in zip(*candidates)]
    norm = ops.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    q = [x / norm for x in q]
    flip = q[0] < 0  # w >= 0 -> theta in [0, pi]
    q = [ops.where(flip, -x, x) for x in q]
    s = ops.sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    theta = 2.0 * np.arctan2(s, q[0])  # np.arctan2 (not math.atan2): the same bits for a float and an array
    tiny = s < 1e-12
    scale = ops.where(tiny, 2.0, theta / ops.where(tiny, 1.0, s))  # theta / sin(theta/2) -> 2 at s -> 0
    return q[1] * scale, q[2] * scale, q[3] * scale


def inverse(M: ArrayLike) -> FloatArray:
    """Inverse of a rigid transform, (..., 4, 4)."""
    M = np.asarray(M, dtype=float)
    Rt = np.swapaxes(M[..., :3, :3], -1, -2)
    out = np.zeros_like(M)
    out[..., :3, :3] = Rt
    out[..., :3, 3] = -(Rt @ M[..., :3, 3, None])[..., 0]
    out[..., 3, 3] = 1.0
    return out


def exp_twist(T: ArrayLike, dt: float | ArrayLike = 1.0) -> FloatArray:
    """SE(3) exponential of the twist ``T dt`` (T = (v [m/s], w [rad/s]), dt [s]) -> (..., 4, 4).

    ``exp(T dt)`` is the displacement of a frame moving with the constant twist T (expressed in
    that frame) for dt seconds: the same as ViSP's ``vpExponentialMap::direct(T, dt)``.
    ``R = I + a W + b W^2`` and ``t = (I + b W + c W^2) v`` with ``W = [w]x``,
    ``W^2 = w w^T - theta^2 I`` and the coefficients of :func:`_exp_coefficients`.
    """
    T = np.asarray(T, dtype=float)
    if T.size == 6 and isinstance(dt, (int, float)):  # one twist: Python floats, ~10x cheaper than numpy here
        d = float(dt)
        entries = _twist_entries([x * d for x in T.reshape(6).tolist()], _SCALAR)
        return np.array(entries + (0.0, 0.0, 0.0, 1.0)).reshape(T.shape[:-1] + (4, 4))
    xi = T * np.asarray(dt, dtype=float)[..., None]
    entries = _twist_entries([xi[..., i] for i in range(6)], _ARRAY)
    return _stack(entries + (0.0, 0.0, 0.0, 1.0), xi.shape[:-1], (4, 4), False)


def _twist_entries(v: list[Entry], ops: _Ops) -> tuple[Entry, ...]:
    """:func:`_exp_entries` of the twist ``v = T dt`` (6 entries), with its coefficients at
    ``theta = |w dt|`` (``ops``: Python floats or arrays)."""
    a, b, c = ops.coefficients(ops.sqrt(v[3] * v[3] + v[4] * v[4] + v[5] * v[5]))
    return _exp_entries(*v, a, b, c)


def _exp_entries(
    vx: Entry, vy: Entry, vz: Entry, wx: Entry, wy: Entry, wz: Entry, a: Entry, b: Entry, c: Entry
) -> tuple[Entry, ...]:
    """The first 12 entries (row-major: R | t) of :func:`exp_twist`, written out: Python floats
    for one twist, arrays for a batch, the same IEEE operations either way (bit-equal results).
    ``R = I + a W + b W^2`` and ``V = I + b W + c W^2`` (:func:`_rodrigues`), ``t = V v``."""
    squares = _square_entries(wx, wy, wz, wx * wx + wy * wy + wz * wz)
    r = _rodrigues(wx, wy, wz, squares, a, b)
    V = _rodrigues(wx, wy, wz, squares, b, c)
    return (
        r[0],
        r[1],
        r[2],
        V[0] * vx + V[1] * vy + V[2] * vz,
        r[3],
        r[4],
        r[5],
        V[3] * vx + V[4] * vy + V[5] * vz,
        r[6],
        r[7],
        r[8],
        V[6] * vx + V[7] * vy + V[8] * vz,
    )


def compose_entries(a: tuple[Entry, ...] | list[Entry], b: tuple[Entry, ...] | list[Entry]) -> tuple[Entry, ...]:
    """The first 12 entries (row-major: R | t) of the rigid-transform product ``A B``, from those
    of A and B: ``(R_a R_b, R_a t_b + t_a)``, written out (Python floats for one pose, arrays
    for a batch, the same IEEE operations either way: bit-equal results). Each sum runs over
    k = 0, 1, 2 in order, then adds t_a."""
    a00, a01, a02, a03, a10, a11, a12, a13, a20, a21, a22, a23 = a
    b00, b01, b02, b03, b10, b11, b12, b13, b20, b21, b22, b23 = b
    return (
        a00 * b00 + a01 * b10 + a02 * b20,
        a00 * b01 + a01 * b11 + a02 * b21,
        a00 * b02 + a01 * b12 + a02 * b22,
        a00 * b03 + a01 * b13 + a02 * b23 + a03,
        a10 * b00 + a11 * b10 + a12 * b20,
        a10 * b01 + a11 * b11 + a12 * b21,
        a10 * b02 + a11 * b12 + a12 * b22,
        a10 * b03 + a11 * b13 + a12 * b23 + a13,
        a20 * b00 + a21 * b10 + a22 * b20,
        a20 * b01 + a21 * b11 + a22 * b21,
        a20 * b02 + a21 * b12 + a22 * b22,
        a20 * b03 + a21 * b13 + a22 * b23 + a23,
    )


def integrate_entries(
    pose: list[Entry] | tuple[Entry, ...], T: list[Entry] | tuple[Entry, ...], dt: Entry
) -> tuple[Entry, ...]:
    """:func:`integrate_twist` on entries: the 12 entries (R | t, row-major) of ``exp(T (-dt)) cMo``
    from those of cMo and the 6 of T (Python floats for one pose, arrays for a batch: the same
    bits)."""
    v = [x * -dt for x in T]
    return compose_entries(_twist_entries(v, _SCALAR if isinstance(v[3], float) else _ARRAY), pose)


def integrate_twist(cMo: ArrayLike, T: ArrayLike, dt: float | ArrayLike) -> FloatArray:
    """Camera motion over dt with constant twist T: ``cMo <- exp(T dt)^-1 cMo = exp(-T dt) cMo`` (exact;
    computed as exp(T (-dt)), the same bits as exp((-T) dt); the product written out,
    :func:`compose_entries`). cMo (..., 4, 4), T (..., 6) [m/s, rad/s], dt [s]."""
    cMo = np.asarray(cMo, dtype=float)
    T = np.asarray(T, dtype=float)
    if T.size == 6 and cMo.size == 16 and isinstance(dt, (int, float)):  # one pose: Python floats
        out = integrate_entries(cMo.ravel().tolist()[:12], T.ravel().tolist(), float(dt))
        shape = cMo.shape if cMo.ndim - 2 >= T.ndim - 1 else T.shape[:-1] + (4, 4)
        return np.array(out + (0.0, 0.0, 0.0, 1.0)).reshape(shape)
    d = float(dt) if isinstance(dt, (int, float)) else np.asarray(dt, dtype=float)
    lead = np.broadcast_shapes(T.shape[:-1], cMo.shape[:-2], np.shape(d))
    P = cMo.reshape(cMo.shape[:-2] + (16,))
    out = integrate_entries([P[..., k] for k in range(12)], [T[..., i] for i in range(6)], d)
    return _stack(out + (0.0, 0.0, 0.0, 1.0), lead, (4, 4), False)


def pose_error(cMo: ArrayLike, cdMo: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Distance of the current camera to the desired one: (|t| [m], theta [rad]) of ``cdMc``.

    ``cdMc = cdMo cMo^-1`` is the current camera frame expressed in the desired one.
    """
    cdMc = np.asarray(cdMo, dtype=float) @ inverse(cMo)
    m, one = _columns(cdMc.reshape(cdMc.shape[:-2] + (16,)))
    ops = _SCALAR if one else _ARRAY
    tu = _thetau_entries(*m[0:3], *m[4:7], *m[8:11], ops)
    distance = ops.sqrt(m[3] * m[3] + m[7] * m[7] + m[11] * m[11])
    angle = ops.sqrt(tu[0] * tu[0] + tu[1] * tu[1] + tu[2] * tu[2])
    return (np.float64(distance), np.float64(angle)) if one else (distance, angle)
