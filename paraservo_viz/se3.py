"""Rigid-body poses and twists (pure numpy, vectorised over leading axes).

Conventions (``shared/paper/README.md``):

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

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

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
    """sin(t)/t, (1-cos t)/t^2 and (t - sin t)/t^3, with Taylor series below 1e-2 rad."""
    if theta.ndim == 0:  # one twist: scalar math is ~10x cheaper than numpy on 0-d arrays
        t = float(theta)
        if t < _SMALL_ANGLE:
            t2 = t * t
            return np.float64(1.0 - t2 / 6.0), np.float64(0.5 - t2 / 24.0), np.float64(1.0 / 6.0 - t2 / 120.0)
        st, ct = math.sin(t), math.cos(t)
        return np.float64(st / t), np.float64((1.0 - ct) / (t * t)), np.float64((t - st) / (t * t * t))
    small = theta < _SMALL_ANGLE
    t = np.where(small, 1.0, theta)
    t2 = theta * theta
    st, ct = np.sin(t), np.cos(t)
    a = np.where(small, 1.0 - t2 / 6.0, st / t)
    b = np.where(small, 0.5 - t2 / 24.0, (1.0 - ct) / (t * t))
    c = np.where(small, 1.0 / 6.0 - t2 / 120.0, (t - st) / (t * t * t))
    return a, b, c


def rotation_from_thetau(thetau: ArrayLike) -> FloatArray:
    """Rodrigues' formula: rotation vector theta*u [rad] -> rotation matrix; (..., 3) -> (..., 3, 3)."""
    w = np.asarray(thetau, dtype=float)
    theta = np.linalg.norm(w, axis=-1)
    a, b, _ = _exp_coefficients(theta)
    W = skew(w)
    return np.eye(3) + a[..., None, None] * W + b[..., None, None] * (W @ W)


def thetau_from_rotation(R: ArrayLike) -> FloatArray:
    """Rotation matrix -> rotation vector theta*u [rad], theta in [0, pi]; (..., 3, 3) -> (..., 3).

    Goes through the unit quaternion (largest-pivot extraction), so it is accurate at theta near 0
    and near pi alike.
    """
    R = np.asarray(R, dtype=float)
    tr = R[..., 0, 0] + R[..., 1, 1] + R[..., 2, 2]
    cand = np.stack(
        [
            np.stack([1 + tr, R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0], R[..., 1, 0] - R[..., 0, 1]], -1),
            np.stack([R[..., 2, 1] - R[..., 1, 2], 1 + 2 * R[..., 0, 0] - tr, R[..., 0, 1] + R[..., 1, 0], R[..., 0, 2] + R[..., 2, 0]], -1),
            np.stack([R[..., 0, 2] - R[..., 2, 0], R[..., 0, 1] + R[..., 1, 0], 1 + 2 * R[..., 1, 1] - tr, R[..., 1, 2] + R[..., 2, 1]], -1),
            np.stack([R[..., 1, 0] - R[..., 0, 1], R[..., 0, 2] + R[..., 2, 0], R[..., 1, 2] + R[..., 2, 1], 1 + 2 * R[..., 2, 2] - tr], -1),
        ],
        axis=-2,
    )  # each row is 4*q_k*q (w, x, y, z) for pivot k
    pivot = np.argmax(np.stack([tr, R[..., 0, 0], R[..., 1, 1], R[..., 2, 2]], -1), axis=-1)
    q = np.take_along_axis(cand, pivot[..., None, None], axis=-2)[..., 0, :]
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    q = np.where(q[..., :1] < 0, -q, q)  # w >= 0 -> theta in [0, pi]
    vec = q[..., 1:]
    s = np.linalg.norm(vec, axis=-1)
    theta = 2.0 * np.arctan2(s, q[..., 0])
    # theta / sin(theta/2) with its limit 2 at s -> 0
    scale = np.where(s < 1e-12, 2.0, theta / np.where(s < 1e-12, 1.0, s))
    return vec * scale[..., None]


def pose_to_matrix(r: ArrayLike) -> FloatArray:
    """Pose vector ``r = (t [m], theta u [rad])`` -> homogeneous matrix ``cMo``; (..., 6) -> (..., 4, 4)."""
    r = np.asarray(r, dtype=float)
    M = np.zeros(r.shape[:-1] + (4, 4))
    M[..., :3, :3] = rotation_from_thetau(r[..., 3:])
    M[..., :3, 3] = r[..., :3]
    M[..., 3, 3] = 1.0
    return M


def matrix_to_pose(M: ArrayLike) -> FloatArray:
    """Homogeneous matrix -> pose vector ``(t, theta u)``; (..., 4, 4) -> (..., 6)."""
    M = np.asarray(M, dtype=float)
    return np.concatenate([M[..., :3, 3], thetau_from_rotation(M[..., :3, :3])], axis=-1)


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
    xi = np.asarray(T, dtype=float) * np.asarray(dt, dtype=float)[..., None]
    if xi.size == 6:  # one twist: the same arithmetic in Python floats, ~10x cheaper than numpy here
        return _exp_one(*xi.reshape(6).tolist()).reshape(xi.shape[:-1] + (4, 4))
    v, w = xi[..., :3], xi[..., 3:]
    theta2 = np.sum(w * w, axis=-1)
    a, b, c = _exp_coefficients(np.sqrt(theta2))
    W = skew(w)
    W2 = w[..., :, None] * w[..., None, :] - theta2[..., None, None] * _I3
    M = np.zeros(xi.shape[:-1] + (4, 4))
    M[..., :3, :3] = _I3 + a[..., None, None] * W + b[..., None, None] * W2
    V = _I3 + b[..., None, None] * W + c[..., None, None] * W2
    # V v written out, in the order of _exp_one (a matmul may sum in another order)
    M[..., :3, 3] = V[..., :, 0] * v[..., 0:1] + V[..., :, 1] * v[..., 1:2] + V[..., :, 2] * v[..., 2:3]
    M[..., 3, 3] = 1.0
    return M


def _exp_one(vx: float, vy: float, vz: float, wx: float, wy: float, wz: float) -> FloatArray:
    """:func:`exp_twist` of one twist in scalar arithmetic (numpy costs ~1 us per call on 3x3)."""
    t2 = wx * wx + wy * wy + wz * wz
    a, b, c = (float(x) for x in _exp_coefficients(np.float64(math.sqrt(t2))))
    # W^2 = w w^T - theta^2 I
    s00, s11, s22 = wx * wx - t2, wy * wy - t2, wz * wz - t2
    s01, s02, s12 = wx * wy, wx * wz, wy * wz
    r = (
        1 + b * s00, -a * wz + b * s01, a * wy + b * s02,
        a * wz + b * s01, 1 + b * s11, -a * wx + b * s12,
        -a * wy + b * s02, a * wx + b * s12, 1 + b * s22,
    )
    V = (
        1 + c * s00, -b * wz + c * s01, b * wy + c * s02,
        b * wz + c * s01, 1 + c * s11, -b * wx + c * s12,
        -b * wy + c * s02, b * wx + c * s12, 1 + c * s22,
    )
    tx = V[0] * vx + V[1] * vy + V[2] * vz
    ty = V[3] * vx + V[4] * vy + V[5] * vz
    tz = V[6] * vx + V[7] * vy + V[8] * vz
    return np.array([[r[0], r[1], r[2], tx], [r[3], r[4], r[5], ty], [r[6], r[7], r[8], tz], [0.0, 0.0, 0.0, 1.0]])


_I3 = np.eye(3)


def integrate_twist(cMo: ArrayLike, T: ArrayLike, dt: float | ArrayLike) -> FloatArray:
    """Camera motion over dt with constant twist T: ``cMo <- exp(T dt)^-1 cMo = exp(-T dt) cMo`` (exact)."""
    return exp_twist(-np.asarray(T, dtype=float), dt) @ np.asarray(cMo, dtype=float)


def pose_error(cMo: ArrayLike, cdMo: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Distance of the current camera to the desired one: (|t| [m], theta [rad]) of ``cdMc``.

    ``cdMc = cdMo cMo^-1`` is the current camera frame expressed in the desired one.
    """
    cdMc = np.asarray(cdMo, dtype=float) @ inverse(cMo)
    return (
        np.linalg.norm(cdMc[..., :3, 3], axis=-1),
        np.linalg.norm(thetau_from_rotation(cdMc[..., :3, :3]), axis=-1),
    )
