"""What a run records: one :class:`Step` per servo iteration, and the per-step arrays of a whole run
(:class:`Trajectory`). Units: s, m, rad, m/s, rad/s; the features' are the sensor's
(:class:`~paraservo_viz.sensors.FeatureUnits`: 1/m for the paper's camera, 1 for the unified
camera's, (1, rad) for the perspective camera's).

A run reaches the desired pose when its final pose is within :data:`POSE_TOLERANCE_M` and
:data:`POSE_TOLERANCE_RAD` of it (the basin maps' and ``compare``'s success, one definition).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..control import ControlOutput
from ..core.kernels import FloatArray
from ..core.se3 import matrix_to_pose, pose_error, pose_to_matrix
from ..sensors import PARACATADIOPTRIC_FEATURES, FeatureUnits, Measurement

#: Final translation error [m] under which a run has reached the desired pose (1 mm).
POSE_TOLERANCE_M = 1e-3
#: Final rotation error [rad] under which a run has reached the desired pose (0.1 degree).
POSE_TOLERANCE_RAD = math.radians(0.1)


def pose_reached(
    translation_error: float | FloatArray,
    rotation_error: float | FloatArray,
    translation_tol: float = POSE_TOLERANCE_M,
    rotation_tol: float = POSE_TOLERANCE_RAD,
) -> bool | np.ndarray:
    """Final pose errors (translation [m], rotation [rad], scalars or arrays) within the tolerances."""
    return (translation_error < translation_tol) & (rotation_error < rotation_tol)


@dataclass(frozen=True)
class RunTotals:
    """What a whole run did, when its recording may have dropped rows (a capped recording):
    iterations, simulated time at the final pose [s], smallest rank and largest cond(L) over
    every step, and how many rows were dropped."""

    steps: int
    time: float
    min_rank: int
    max_cond: float
    decimated: int = 0


@dataclass(frozen=True, slots=True)
class Step:
    """One servo iteration at time t: pose cMo (vector), features, error, twist and L report; with an
    arm, the joint values q at t [rad or m] and the joint velocities qdot applied from t [rad/s or m/s]."""

    k: int
    t: float
    cMo: FloatArray
    s: FloatArray
    error: FloatArray
    error_norm: float
    control: ControlOutput
    measurement: Measurement | None
    warnings: tuple[str, ...]
    q: FloatArray | None = None
    qdot: FloatArray | None = None

    @property
    def T(self) -> FloatArray:
        return self.control.T

    @property
    def pose(self) -> FloatArray:
        """cMo at this step as a pose vector (t [m], theta u [rad])."""
        return matrix_to_pose(self.cMo)


@dataclass
class Trajectory:
    """Per-step arrays of a run (K steps, N lines of k features). Units: s, m, rad, m/s, rad/s and,
    for s, s - s*, |e|, s*, those of ``feature_units`` (the sensor's; default the paper's camera).

    ``s``, ``error`` (K, k N) and ``s_star`` (k N,) hold line 1's k features first.
    ``feature_kind`` (K,): with "mixed" features (a live session that changed sensors), each row's
    index into ``feature_units.parts``; None otherwise.
    ``pose[k]`` is cMo at ``t[k]`` and ``twist[k]`` the velocity applied from there;
    ``final_pose`` is cMo after the last step. ``totals``: the whole run's figures when the
    arrays hold only some of its steps (a capped recording); None: the arrays hold every step.
    With an arm (eye-in-hand): ``q[k]`` (K, n) the joints at ``t[k]`` [rad or m], ``qdot[k]`` the
    joint velocities applied from there [rad/s or m/s], ``joint_names`` and ``joint_units`` ("rad"
    or "m" per joint); without one q and qdot are None.
    With tracked features (feature source "tracked"): ``good_sites`` (K, N) each line's good
    moving-edge sites and ``residual_px`` (K, N) the tracker fit's RMS residual [px]; else None.
    """

    t: FloatArray
    pose: FloatArray
    twist: FloatArray
    s: FloatArray
    error: FloatArray
    error_norm: FloatArray
    rank: NDArray[np.int64]
    cond: FloatArray
    gain: FloatArray
    s_star: FloatArray
    final_pose: FloatArray
    desired_pose: FloatArray
    stop_reason: str
    events: list[str] = field(default_factory=list)
    #: what changed during the run (:data:`~paraservo_viz.sim.recording.LIVE_CHANGES`): its
    #: scenario holds the values at its end
    changed: tuple[str, ...] = ()
    totals: RunTotals | None = None
    q: FloatArray | None = None
    qdot: FloatArray | None = None
    joint_names: tuple[str, ...] = ()
    joint_units: tuple[str, ...] = ()
    feature_units: FeatureUnits = PARACATADIOPTRIC_FEATURES
    feature_kind: NDArray[np.int8] | None = None
    good_sites: NDArray[np.int64] | None = None
    residual_px: FloatArray | None = None

    ARRAYS = ("t", "pose", "twist", "s", "error", "error_norm", "rank", "cond", "gain")
    #: every per-step array in the exports' column order (q and qdot only with an arm, the
    #: tracker's good_sites and residual_px only with tracked features)
    ALL_ARRAYS = ("t", "pose", "twist", "q", "qdot", "s", "error", "error_norm", "rank", "cond", "gain")
    ALL_ARRAYS += ("good_sites", "residual_px")

    @property
    def array_names(self) -> tuple[str, ...]:
        """The per-step arrays this run has, in the exports' column order."""
        return tuple(a for a in self.ALL_ARRAYS if a in self.ARRAYS or getattr(self, a) is not None)

    def __len__(self) -> int:
        return len(self.t)

    @property
    def n_lines(self) -> int:
        return len(self.s_star) // self.feature_units.per_line

    @property
    def final_pose_error(self) -> tuple[float, float]:
        """(translation [m], rotation [rad]) of the final pose from the desired one."""
        dt, dr = pose_error(pose_to_matrix(self.final_pose), pose_to_matrix(self.desired_pose))
        return float(dt), float(dr)

    def summary(self) -> dict:
        """steps, time_s (at the final pose), final |e|, final pose errors [m], [rad], stop reason,
        min rank and max cond(L) over the run; NaN where a run of 0 steps has no value."""
        te, re = self.final_pose_error
        n = len(self)
        tot = self.totals
        if tot is None:
            time = float(self.t[-1] + (self.t[1] - self.t[0] if n > 1 else 0.0)) if n else 0.0
            tot = RunTotals(n, time, int(self.rank.min()) if n else 0, float(self.cond.max()) if n else float("nan"))
        return {
            "steps": tot.steps,
            "time_s": tot.time,
            "final_error_norm": float(self.error_norm[-1]) if n else float("nan"),
            "translation_error_m": te,
            "rotation_error_rad": re,
            "stop_reason": self.stop_reason,
            "min_rank": tot.min_rank,
            "max_cond": tot.max_cond,
        }

    def reached_desired(self) -> bool:
        """The final pose is within :data:`POSE_TOLERANCE_M` and :data:`POSE_TOLERANCE_RAD` of the
        desired one (whether or not |e| reached the stop tolerance: with noise it never does)."""
        return bool(pose_reached(*self.final_pose_error))
