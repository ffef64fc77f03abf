"""The eye-in-hand arm: the camera (mirror focus frame) carried by a URDF robot (ViSP's vpSimulatorViper850).

Frames: w the world (the scenario's object frame), b the robot base (``wMb``, the scenario's
``base_pose``), e the end effector, c the camera (``eMc``). Units: q in rad (m for prismatic joints),
qdot in rad/s (m/s), lengths in m, the twist ``T = (v [m/s], w [rad/s])`` in the camera frame.

* Camera pose: ``cMw(q) = (wMb bMe(q) eMc)^-1``, the scenario's cMo with the world as the object.
* Joint velocities from the servo's twist, ``qdot = J_c(q)^+ T``, by damped least squares
  (Nakamura & Hanafusa 1986; Wampler 1986; the variable damping of Maciejewski & Klein 1988): with
  the SVD ``J_c = sum_i sigma_i u_i v_i^T``,

      qdot = sum_i sigma_i / (sigma_i^2 + lambda^2) (u_i . T) v_i,
      lambda^2 = 0                                               if sigma_min >= epsilon,
               = (1 - (sigma_min / epsilon)^2) lambda_max^2      otherwise,

  epsilon = :attr:`Arm.singular_threshold`, lambda_max = :attr:`Arm.max_damping`. Away from
  singularities this is exactly the pseudo-inverse; near one, |qdot| <= |T| / (2 lambda) stays
  bounded, and the camera follows T only approximately (the damping is reported, and a warning
  gives sigma_min). The singular values of J_c mix units (a column is m/rad and rad/rad): epsilon is
  in those units, i.e. for a 1 m-scale arm.
* Velocity limits: if some ``|qdot_i| > qdot_max_i``, every qdot_i is multiplied by ONE factor
  ``scale = min_i qdot_max_i / |qdot_i|`` (the direction in joint space is kept; reported).
* Position limits: ``q(t + dt) = q + qdot dt`` is exact for the constant qdot of a step; a joint
  that would pass a limit is integrated up to it and stopped there, with a warning naming it
  (as ViSP's robot simulators do).

Results are small frozen objects: :class:`JointVelocities`, :class:`JointStep`, :class:`ArmStep`.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import os
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..core.kernels import FloatArray
from ..core.se3 import inverse, pose_to_matrix
from ..errors import ScenarioError
from ..inputs import describe
from .kinematics import KinematicChain, camera_kinematics
from .single_q import camera_state_function
from .urdf import RobotModel, load_robot

#: epsilon of the damping rule: sigma_min(J_c) below it is "near a singularity" (warned, damped).
SINGULAR_THRESHOLD = 0.02
#: lambda_max of the damping rule (units of a singular value of J_c).
MAX_DAMPING = 0.04


@dataclass(frozen=True)
class JointVelocities:
    """``qdot`` [rad/s] for a camera twist: the damping lambda used (0: the exact pseudo-inverse), the
    common velocity-limit ``scale`` (1: none), the warnings and :attr:`sigma_min` of J_c (computed
    on first access from ``J_c`` when the step did not need it)."""

    qdot: FloatArray
    damping: float
    scale: float
    warnings: tuple[str, ...] = ()
    known_sigma_min: float | None = dataclasses.field(default=None, repr=False)
    J_c: FloatArray | None = dataclasses.field(default=None, repr=False)

    @functools.cached_property
    def sigma_min(self) -> float:
        """The smallest singular value of J_c (units of :attr:`Arm.singular_threshold`)."""
        if self.known_sigma_min is not None:
            return self.known_sigma_min
        S = np.linalg.svd(self.J_c, compute_uv=False)
        return float(S[-1]) if len(S) else 0.0

    @property
    def singular(self) -> bool:
        return self.damping > 0.0


@dataclass(frozen=True)
class JointStep:
    """q after one step [rad], the joint velocity actually applied ``(q_new - q) / dt`` [rad/s], the
    joints stopped at a position limit (names) and the warnings."""

    q: FloatArray
    qdot: FloatArray
    stopped: tuple[str, ...] = ()
    warnings: tuple[str, ...] = ()


@dataclass(frozen=True)
class ArmStep:
    """One servo step of the arm: the commanded :class:`JointVelocities` and the :class:`JointStep`."""

    velocities: JointVelocities
    motion: JointStep

    @property
    def q(self) -> FloatArray:
        return self.motion.q

    @property
    def qdot(self) -> FloatArray:
        return self.motion.qdot

    @property
    def warnings(self) -> tuple[str, ...]:
        return self.velocities.warnings + self.motion.warnings


@dataclass(frozen=True, eq=False)
class Arm:
    """A robot arm carrying the camera. ``eMc``: the camera in the end-effector frame, ``wMb``: the base
    in the world frame (4x4 each; :meth:`load` takes pose vectors). ``position_limits`` /
    ``velocity_limits``: enforce the URDF's limits (True) or ignore them."""

    robot: RobotModel
    eMc: FloatArray = dataclasses.field(default_factory=lambda: np.eye(4))
    wMb: FloatArray = dataclasses.field(default_factory=lambda: np.eye(4))
    singular_threshold: float = SINGULAR_THRESHOLD
    max_damping: float = MAX_DAMPING
    position_limits: bool = True
    velocity_limits: bool = True

    def __post_init__(self) -> None:
        for name in ("eMc", "wMb"):
            M = np.asarray(getattr(self, name), dtype=float)
            if M.shape != (4, 4) or not np.all(np.isfinite(M)):
                raise ScenarioError(name, f"must be a finite 4x4 homogeneous matrix, got shape {M.shape}")
            object.__setattr__(self, name, M)
        for name in ("singular_threshold", "max_damping"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ScenarioError(name, f"must be a finite number >= 0, got {describe(v)}")
        # the limits as Python floats: the per-step checks are cheaper on lists than on numpy arrays
        object.__setattr__(self, "_lower", self.robot.lower.tolist())
        object.__setattr__(self, "_upper", self.robot.upper.tolist())
        object.__setattr__(self, "_vmax", self.robot.max_velocity.tolist())
        object.__setattr__(self, "_bMw", inverse(self.wMb))
        object.__setattr__(self, "_tip_eMc", self.robot.chain.tip @ self.eMc)
        object.__setattr__(self, "_one_q", camera_state_function(self.robot.chain, self._tip_eMc, self.wMb))

    def __getstate__(self) -> dict[str, object]:
        """Pickled as its fields only (for worker processes): the derived values, among them the
        generated one-q kernel, which pickle cannot carry, are rebuilt by :meth:`__setstate__`."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}

    def __setstate__(self, state: dict[str, object]) -> None:
        for name, value in state.items():
            object.__setattr__(self, name, value)
        self.__post_init__()

    @classmethod
    def load(
        cls,
        urdf: str | os.PathLike[str],
        end_effector: str | None = None,
        eMc: ArrayLike | None = None,
        base_pose: ArrayLike | None = None,
        **options: object,
    ) -> Arm:
        """From a URDF (path or built-in NAME) and pose vectors ``eMc``, ``base_pose`` = wMb, each
        (t [m], theta u [rad]) (default: identity). Raises ScenarioError on bad input."""
        robot = load_robot(urdf, end_effector)
        mats = {}
        for key, value in (("eMc", eMc), ("base_pose", base_pose)):
            if value is None:
                mats[key] = np.eye(4)
                continue
            try:
                r = np.asarray(value, dtype=float)
            except (TypeError, ValueError):
                raise ScenarioError(f"robot.{key}", f"must be 6 numbers (t, theta u), got {describe(value)}") from None
            if r.shape != (6,) or not np.all(np.isfinite(r)):
                raise ScenarioError(
                    f"robot.{key}", f"must be 6 finite numbers (t [m], theta u [rad]), got {describe(value)}"
                )
            mats[key] = pose_to_matrix(r)
        return cls(robot, mats["eMc"], mats["base_pose"], **options)  # type: ignore[arg-type]

    # ---- the model --------------------------------------------------------------------------------
    @property
    def chain(self) -> KinematicChain:
        return self.robot.chain

    @property
    def joint_names(self) -> tuple[str, ...]:
        return self.robot.joint_names

    def joint_label(self, i: int) -> str:
        """Actuated joint ``i`` as a message names it: a built-in robot's by its name, a user's URDF's
        by its number in the file (``<joint> 5``: its names are the file's content, never shown)."""
        return self.robot.names.joint(self.joint_names[i])

    @property
    def n_joints(self) -> int:
        return self.robot.n_joints

    @property
    def lower(self) -> FloatArray:
        return self.robot.lower

    @property
    def upper(self) -> FloatArray:
        return self.robot.upper

    @property
    def max_velocity(self) -> FloatArray:
        return self.robot.max_velocity

    def check_q(self, q: ArrayLike, where: str = "robot.q0") -> FloatArray:
        """q validated against the joint count and, if enforced, the position limits (ScenarioError)."""
        if self.position_limits:
            return self.robot.check_q(q, where)
        return dataclasses.replace(
            self.robot, lower=np.full(self.n_joints, -np.inf), upper=np.full(self.n_joints, np.inf)
        ).check_q(q, where)

    # ---- kinematics --------------------------------------------------------------------------------
    def camera_state(self, q: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """``(cMw(q), J_c(q))`` in one pass: what one servo iteration needs (the sensor sees the world
        from cMw, :meth:`joint_velocities` takes J_c). One q runs in Python floats (:mod:`.single_q`),
        a batch (..., n) on arrays (:func:`~.kinematics.camera_kinematics`)."""
        q = np.asarray(q, dtype=float)
        if q.shape == (self.chain.n_q,):
            cMw, J = self._one_q(q.tolist())  # type: ignore[attr-defined]
            return np.array(cMw).reshape(4, 4), np.array(J).reshape(6, self.chain.n_q)
        cMb, J = camera_kinematics(self.chain, q, self.eMc, self._tip_eMc)
        return cMb @ self._bMw, J

    def camera_pose(self, q: ArrayLike) -> FloatArray:
        """``cMw(q) = (wMb bMe(q) eMc)^-1`` (..., 4, 4): the world in the camera frame, the scenario's cMo."""
        return self.camera_state(q)[0]

    def world_camera(self, q: ArrayLike) -> FloatArray:
        """``wMc(q) = wMb bMe(q) eMc`` (..., 4, 4): the camera in the world frame (for drawing)."""
        return inverse(self.camera_pose(q))

    def camera_jacobian(self, q: ArrayLike) -> FloatArray:
        """J_c(q) (..., 6, n): the camera twist (camera frame) per unit qdot."""
        return self.camera_state(q)[1]

    def well_conditioned_q(self, samples: int = 256, seed: int = 0) -> FloatArray:
        """A start for an arm of no known home: of the middle of the joint limits and ``samples``
        seeded draws in the middle half of each joint's range (away from its limits; an unbounded
        joint: [-pi, pi]), the q of the largest sigma_min(J_c) (the middle is q = 0 for symmetric
        limits, often a singularity: an uploaded UR5e's sigma_min ~ 1e-17); the same q on every call."""
        lo = np.where(np.isfinite(self.lower), self.lower, -np.pi)
        hi = np.where(np.isfinite(self.upper), self.upper, np.pi)
        mid, half = (lo + hi) / 2, (hi - lo) / 4
        draws = np.random.default_rng(seed).uniform(mid - half, mid + half, (samples, self.n_joints))
        qs = np.vstack([mid, draws])
        sigma_min = np.linalg.svd(self.camera_jacobian(qs), compute_uv=False)[:, -1]
        return qs[int(np.argmax(sigma_min))]

    # ---- control ------------------------------------------------------------------------------------
    def joint_velocities(self, T: ArrayLike, q: ArrayLike, J_c: FloatArray | None = None) -> JointVelocities:
        """``qdot = J_c(q)^+ T`` by damped least squares, then the velocity limits (module docstring).
        ``J_c``: the Jacobian at q if already computed (:meth:`camera_state`)."""
        J = self.camera_jacobian(q) if J_c is None else J_c
        T = np.asarray(T, dtype=float).reshape(6)
        qdot = _certified_pseudo_inverse(J, T, self.singular_threshold)
        if qdot is not None:
            return self._velocity_limits(qdot, 0.0, None, [], J)
        U, S, Vt = np.linalg.svd(J, full_matrices=False)
        sigma_min = float(S[-1]) if len(S) else 0.0
        eps = self.singular_threshold
        warnings = []
        if sigma_min >= eps and sigma_min > 0.0:  # the pseudo-inverse: sum_i (u_i . T) / sigma_i v_i
            damping = 0.0
            qdot = ((T @ U) / S) @ Vt
        else:
            lam2 = (1.0 - (sigma_min / eps) ** 2) * self.max_damping**2 if eps > 0 else 0.0
            damping = math.sqrt(lam2)
            denom = S * S + lam2
            gains = np.divide(S, denom, out=np.zeros_like(S), where=denom > 1e-300)
            qdot = ((T @ U) * gains) @ Vt
            warnings.append(
                f"near a singularity: sigma_min(J_c) = {sigma_min:.3g} < {eps:.3g}; "
                f"damped least squares, lambda = {damping:.3g}"
            )
        return self._velocity_limits(qdot, damping, sigma_min, warnings, J)

    def _velocity_limits(
        self, qdot: FloatArray, damping: float, sigma_min: float | None, warnings: list[str], J: FloatArray
    ) -> JointVelocities:
        """:class:`JointVelocities` after the common velocity-limit scale (module docstring)."""
        scale = 1.0
        if self.velocity_limits:
            ratios = [abs(x) / v for x, v in zip(qdot.tolist(), self._vmax)]
            worst = max(range(len(ratios)), key=ratios.__getitem__) if ratios else 0
            if ratios and ratios[worst] > 1.0:
                scale = 1.0 / ratios[worst]
                qdot = qdot * scale
                warnings.append(
                    f"joint velocities scaled by {scale:.3g} ({self.joint_label(worst)} at its limit "
                    f"{self._vmax[worst]:.4g} rad/s)"
                )
        return JointVelocities(qdot, damping, scale, tuple(warnings), sigma_min, J)

    def step(self, q: ArrayLike, qdot: ArrayLike, dt: float) -> JointStep:
        """Integrate q exactly over dt [s] with constant qdot; a joint reaching a position limit stops
        at it (named in a warning)."""
        q = np.asarray(q, dtype=float)
        qdot = np.asarray(qdot, dtype=float)
        q_new = q + qdot * dt
        if not self.position_limits:
            return JointStep(q_new, qdot)
        out = [
            (i, x, "upper" if x > hi else "lower")
            for i, (x, lo, hi) in enumerate(zip(q_new.tolist(), self._lower, self._upper))
            if x > hi or x < lo
        ]
        if not out:
            return JointStep(q_new, qdot)
        q_new = np.minimum(np.maximum(q_new, self.lower), self.upper)
        stopped = tuple(self.joint_names[i] for i, _, _ in out)
        word = "joint " if self.robot.names.trusted else ""  # "joint elbow_joint", "<joint> 3"
        warnings = tuple(
            f"{word}{self.joint_label(i)} stopped at its {side} limit {q_new[i]:.6g}" for i, _, side in out
        )
        return JointStep(q_new, (q_new - q) / dt, stopped, warnings)

    def servo_step(self, T: ArrayLike, q: ArrayLike, dt: float, J_c: FloatArray | None = None) -> ArmStep:
        """One iteration of the arm: J_c(q), damped least squares, velocity limits, exact integration
        with the position limits."""
        v = self.joint_velocities(T, q, J_c)
        return ArmStep(v, self.step(q, v.qdot, dt))


def _certified_pseudo_inverse(J: FloatArray, T: FloatArray, eps: float) -> FloatArray | None:
    """``J^+ T`` when sigma_min(J) >= eps > 0 is certified cheaply, else None (then the SVD decides).

    J (6, n), n >= 6, full row rank: ``J^+ = J^-1`` (n = 6) or ``J^T (J J^T)^-1``. The certificate:
    ``sigma_min(J) >= 1 / |J^-1|_F`` (``sigma_min^2 >= 1 / |(J J^T)^-1|_F``), which is within a factor
    sqrt(6) of sigma_min: between eps and ~2.5 eps the SVD path is taken (same result, slower).
    """
    if eps <= 0.0 or J.shape[0] != 6 or J.shape[1] < 6:
        return None
    square = J.shape[1] == 6
    try:
        inv = np.linalg.inv(J if square else J @ J.T)
    except np.linalg.LinAlgError:
        return None
    bound = math.fsum(x * x for x in inv.ravel().tolist())  # |inv|_F^2
    if not bound * (eps**2 if square else eps**4) <= 1.0:  # also refuses nan
        return None
    return inv @ T if square else J.T @ (inv @ T)
