"""Serial-chain kinematics in numpy: forward kinematics, the geometric Jacobian, the camera-frame Jacobian.

Units: joint values q in rad (revolute, continuous) or m (prismatic); lengths in m; velocities in
rad/s, m/s. Every function is vectorised over the leading axes of q: q (..., n) -> (..., 4, 4) or
(..., 6, n).

The chain (:class:`KinematicChain`) is the path of joints from the base link to the end-effector link
of a URDF. Joint i of the path moves its child frame by ``origin_i M_i(q)`` relative to its parent,
``M_i`` the rotation by q about the unit axis ``a_i`` (revolute, continuous) or the translation
``q a_i`` (prismatic); fixed joints are folded into the next joint's origin (or into ``tip``). Each
joint frame is turned by a constant Q_i (``Q_i e_z = a_i``, undone in the next origin) so that
``origin_i M_i(q) Q_i = O_i Rz(q)`` (or ``O_i Tz(q)``) with ``O_i = origin_i Q_i``: each local transform
is ``L_i(q) = A_i + sin q B_i + cos q C_i`` (prismatic: ``A_i + q B_i``) with constant 4x4 A, B, C, and
``bMe(q) = L_1(q) L_2(q) ... L_m(q) tip`` (the prefix products in ceil(log2 m) batched steps).

The **geometric Jacobian** in the base frame, rows ``(v, w)`` (v the velocity of the end-effector
origin, w the angular velocity, both in base coordinates): with ``z_i`` the axis of joint i and
``p_i`` its origin in the base frame (from ``bT_i = L_1 ... L_i``), column i is
``(z_i x (p_e - p_i), z_i)`` for a revolute joint and ``(z_i, 0)`` for a prismatic one; columns of q
entries that are not on the path are 0.

The **camera-frame Jacobian** J_c maps qdot to the camera twist ``T = (v, w)``, the camera's velocity
in its own frame (the project's convention, ``docs/conventions.md``): ``bMc = bMe eMc`` and
``bMc(q)^-1 bMc(q + dq) = exp(J_c dq) + O(|dq|^2)``. The camera origin moves with
``v_b = J_v qdot + w_b x (p_c - p_e)``, so

    J_c = [[cRb, -cRb [p_c - p_e]x],
           [  0,  cRb             ]] J        (J the geometric Jacobian at p_e, cRb = bRc^T)

which is the adjoint of cMb applied to the spatial Jacobian ``J_s`` (velocity of the point at the base
origin): ``J_c = [[cRb, -cRb [bpc]x], [0, cRb]] J_s``. It is computed as column i =
``(cRb (z_i x (p_c - p_i)), cRb z_i)`` (revolute), ``(cRb z_i, 0)`` (prismatic).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..core.kernels import FloatArray
from ..core.se3 import inverse, skew

#: Joint types a chain can hold (the URDF's names); "floating" and "planar" are refused at load.
JOINT_TYPES: tuple[str, ...] = ("revolute", "continuous", "prismatic", "fixed")


@dataclass(frozen=True, eq=False)
class KinematicChain:
    """The compiled path base -> end effector: m moving joints, n entries of q.

    Each moving joint's frame is turned (a constant rotation Q_i with ``Q_i e_z = a_i``, undone in
    the next origin) so that it moves about / along its own z: its local transform is
    ``L_i(q) = A_i + f_i(q) B_i + g_i(q) C_i`` (``P`` (m, 16, 3) holds A, B, C;
    revolute ``f, g = sin q, cos q``; prismatic ``f = q``, C = 0), the joint axis in the base frame
    is the third column of ``bT_i = L_1 ... L_i`` and its origin the fourth.
    ``columns[i]``: index in q of moving joint i; ``tip``: the fixed transform from the last moving
    joint's frame to the end effector (the whole chain when m = 0).
    """

    n_q: int
    columns: NDArray[np.intp]
    prismatic: NDArray[np.bool_]
    P: FloatArray
    tip: FloatArray
    #: derived (``__post_init__``): A (m, 4, 4), (B, C) as (m, 16, 2), whether q is the chain in order,
    #: whether any joint is prismatic
    A: FloatArray = dataclasses.field(init=False, repr=False)
    BC: FloatArray = dataclasses.field(init=False, repr=False)
    in_order: bool = dataclasses.field(init=False, repr=False)
    has_prismatic: bool = dataclasses.field(init=False, repr=False)

    def __post_init__(self) -> None:
        m = len(self.columns)
        object.__setattr__(self, "A", np.ascontiguousarray(self.P[:, :, 0].reshape(m, 4, 4)))
        object.__setattr__(self, "BC", np.ascontiguousarray(self.P[:, :, 1:]))
        object.__setattr__(self, "in_order", m == self.n_q and bool(np.all(self.columns == np.arange(m))))
        object.__setattr__(self, "has_prismatic", bool(self.prismatic.any()))

    @classmethod
    def build(
        cls, origins: ArrayLike, axes: ArrayLike, types: tuple[str, ...], q_index: tuple[int | None, ...], n_q: int
    ) -> KinematicChain:
        """From the path's joints in order (base first): 4x4 origins, axes (any length > 0, normalised
        here), URDF types and the index in q of each moving joint (None for fixed joints)."""
        origins = np.asarray(origins, dtype=float).reshape(-1, 4, 4)
        axes = np.asarray(axes, dtype=float).reshape(-1, 3)
        pending = np.eye(4)
        cols, pris, parts = [], [], []
        for origin, axis, kind, col in zip(origins, axes, types, q_index):
            if kind not in JOINT_TYPES:
                raise ValueError(f"joint type {kind!r} is not one of {', '.join(JOINT_TYPES)}")
            pending = pending @ origin
            if kind == "fixed":
                continue
            Q = np.eye(4)
            Q[:3, :3] = _rotation_z_to(axis / np.linalg.norm(axis))
            cols.append(int(col))  # type: ignore[arg-type]
            pris.append(kind == "prismatic")
            parts.append(_local_parts(pending @ Q, kind == "prismatic"))
            pending = Q.T.copy()
        m = len(cols)
        return cls(
            n_q=n_q,
            columns=np.array(cols, dtype=np.intp),
            prismatic=np.array(pris, dtype=bool),
            P=np.array(parts, dtype=float).reshape(m, 16, 3),
            tip=pending,
        )

    @property
    def n_moving(self) -> int:
        return len(self.columns)


def _rotation_z_to(a: FloatArray) -> FloatArray:
    """A rotation R with ``R e_z = a`` (a unit): Rodrigues about ``e_z x a``; R = diag(1, -1, -1) for a = -e_z."""
    c = float(a[2])
    if c < -1.0 + 1e-12:
        return np.diag([1.0, -1.0, -1.0])
    k = np.array([-a[1], a[0], 0.0])  # e_z x a, |k| = sin
    K = skew(k)
    return np.eye(3) + K + K @ K / (1.0 + c)


def _local_parts(F: FloatArray, prismatic: bool) -> FloatArray:
    """(16, 3): the columns A, B, C of ``F Rz(q) = A + sin q B + cos q C`` (revolute) or
    ``F Tz(q) = A + q B`` (prismatic), each 4x4 flattened row-major."""
    A, B, C = np.zeros((3, 4, 4))
    if prismatic:
        A[:] = F
        B[:, 3] = F[:, 2]
    else:  # F Rz(q): column 0 -> c F0 + s F1, column 1 -> -s F0 + c F1
        A[:, 2:] = F[:, 2:]
        B[:, 0], B[:, 1] = F[:, 1], -F[:, 0]
        C[:, 0], C[:, 1] = F[:, 0], F[:, 1]
    return np.stack((A.reshape(16), B.reshape(16), C.reshape(16)), axis=-1)


#: sin(q + phase) = (sin q, cos q) in one call
_PHASE = np.array([0.0, np.pi / 2])


def joint_transforms(chain: KinematicChain, q: ArrayLike) -> FloatArray:
    """``bT_i = L_1(q) ... L_i(q)`` for each moving joint i: (..., n) -> (..., m, 4, 4); its third
    column is joint i's axis z_i in the base frame, its fourth the joint's origin p_i."""
    q = np.asarray(q, dtype=float)
    qc = q if chain.in_order else q[..., chain.columns]
    sc = np.sin(qc[..., None] + _PHASE)  # (..., m, 2): sin q, cos q
    if chain.has_prismatic:
        sc[..., 0] = np.where(chain.prismatic, qc, sc[..., 0])
    T = chain.A + (chain.BC @ sc[..., None]).reshape(qc.shape + (4, 4))
    k, m = 1, chain.n_moving
    one = T.ndim == 3
    while k < m:  # prefix products in ceil(log2 m) batched steps (Hillis-Steele scan)
        if one:
            T[k:] = T[:-k] @ T[k:]
        else:
            T[..., k:, :, :] = T[..., :-k, :, :] @ T[..., k:, :, :]
        k *= 2
    return T


def forward_kinematics(chain: KinematicChain, q: ArrayLike) -> FloatArray:
    """``bMe(q)``: the end-effector frame in the base frame, (..., n) -> (..., 4, 4) (m, rad)."""
    q = np.asarray(q, dtype=float)
    if not chain.n_moving:
        return np.broadcast_to(chain.tip, q.shape[:-1] + (4, 4)).copy()
    return joint_transforms(chain, q)[..., -1, :, :] @ chain.tip


#: ``cross(a, b) = outer(a, b).reshape(9) @ _LEVI_CIVITA``: one product, ~2x cheaper than
#: :func:`paraservo_viz.core.se3.cross` on the (m, 3) arrays of a chain (measured: 2.1 vs 4.6 us)
_LEVI_CIVITA = np.zeros((3, 3, 3))
for _i, _j, _k in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
    _LEVI_CIVITA[_i, _j, _k], _LEVI_CIVITA[_j, _i, _k] = 1.0, -1.0
_LEVI_CIVITA = _LEVI_CIVITA.reshape(9, 3)


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """``a x b`` over the last axis, (..., 3) each, of the same shape."""
    return (a[..., :, None] * b[..., None, :]).reshape(a.shape[:-1] + (9,)) @ _LEVI_CIVITA


def _joint_columns(chain: KinematicChain, z: FloatArray, lin: FloatArray) -> tuple[FloatArray, FloatArray]:
    """(linear, angular) columns per moving joint (..., m, 3): revolute ``(lin, z)``, prismatic ``(z, 0)``."""
    if not chain.has_prismatic:
        return lin, z
    return np.where(chain.prismatic[:, None], z, lin), np.where(chain.prismatic[:, None], 0.0, z)


def _assemble(chain: KinematicChain, lin: FloatArray, ang: FloatArray) -> FloatArray:
    """(..., 6, n) from per-joint columns (..., m, 3); entries of q off the path stay 0."""
    lead = lin.shape[:-2]
    if chain.in_order:
        J = np.empty(lead + (6, chain.n_q))
        J[..., :3, :] = np.swapaxes(lin, -1, -2)
        J[..., 3:, :] = np.swapaxes(ang, -1, -2)
        return J
    J = np.zeros(lead + (6, chain.n_q))
    J[..., :3, chain.columns] = np.swapaxes(lin, -1, -2)
    J[..., 3:, chain.columns] = np.swapaxes(ang, -1, -2)
    return J


def _inverse_one(M: FloatArray) -> FloatArray:
    """:func:`paraservo_viz.core.se3.inverse` of one 4x4 (fewer numpy calls: ~1 us less)."""
    out = np.empty((4, 4))
    R = M[:3, :3].T
    out[:3, :3] = R
    out[:3, 3] = -(R @ M[:3, 3])
    out[3] = (0.0, 0.0, 0.0, 1.0)
    return out


def base_jacobian(chain: KinematicChain, q: ArrayLike) -> FloatArray:
    """The geometric Jacobian in the base frame, (..., n) -> (..., 6, n): rows (v [m/s], w [rad/s]) of
    the end-effector origin per unit qdot (rad/s or m/s): column i = ``(z_i x (p_e - p_i), z_i)``."""
    q = np.asarray(q, dtype=float)
    if not chain.n_moving:
        return np.zeros(q.shape[:-1] + (6, chain.n_q))
    Ts = joint_transforms(chain, q)
    p_e = (Ts[..., -1, :, :] @ chain.tip)[..., None, :3, 3]
    z = Ts[..., :3, 2]
    return _assemble(chain, *_joint_columns(chain, z, _cross(z, p_e - Ts[..., :3, 3])))


def camera_kinematics(
    chain: KinematicChain, q: ArrayLike, eMc: ArrayLike, tip_eMc: FloatArray | None = None
) -> tuple[FloatArray, FloatArray]:
    """``(cMb(q), J_c(q))`` in one pass: the base in the camera frame (..., 4, 4), ``cMb = (bMe eMc)^-1``,
    and the camera-frame Jacobian (..., 6, n), ``T = J_c qdot`` the camera twist in its own frame
    (module docstring). ``eMc``: the camera in the end-effector frame (4x4).

    Computed as the adjoint of each joint frame seen from the camera, ``cT_i = cMb bT_i``: joint i
    turning at unit rate gives the camera the twist ``Ad(cT_i) (0, e_z) = (t_i x z_i, z_i)``, with z_i
    and t_i the third and fourth columns of cT_i (prismatic: ``(z_i, 0)``). This is the formula of the
    module docstring, ``cRb (z x (p_c - p)) = (cRb z) x (cRb p - cRb p_c) = z_c x t_c``.
    ``tip_eMc``: ``chain.tip @ eMc`` if the caller keeps it (saves a product per call).
    """
    q = np.asarray(q, dtype=float)
    eMc = np.asarray(eMc, dtype=float)
    if not chain.n_moving:
        cMb = np.broadcast_to(inverse(chain.tip @ eMc), q.shape[:-1] + (4, 4)).copy()
        return cMb, np.zeros(q.shape[:-1] + (6, chain.n_q))
    Ts = joint_transforms(chain, q)
    bMc = Ts[..., -1, :, :] @ (chain.tip @ eMc if tip_eMc is None else tip_eMc)
    cMb = _inverse_one(bMc) if bMc.ndim == 2 else inverse(bMc)
    cT = cMb[..., None, :, :] @ Ts
    z = cT[..., :3, 2]
    return cMb, _assemble(chain, *_joint_columns(chain, z, _cross(cT[..., :3, 3], z)))


def camera_jacobian(chain: KinematicChain, q: ArrayLike, eMc: ArrayLike) -> FloatArray:
    """J_c(q) (..., 6, n) of :func:`camera_kinematics`."""
    return camera_kinematics(chain, q, eMc)[1]
