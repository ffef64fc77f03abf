"""What a run records: one :class:`Step` per servo iteration, and the per-step arrays of a whole run
(:class:`Trajectory`). Units: s, m, rad, m/s, rad/s, 1/m.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..control import ControlOutput, condition_numbers
from ..core.kernels import FloatArray
from ..core.se3 import matrix_to_pose, pose_error, pose_to_matrix
from ..sensors import Measurement


@dataclass(frozen=True, slots=True)
class Step:
    """One servo iteration at time t: pose cMo (vector), features, error, twist and L report."""

    k: int
    t: float
    cMo: FloatArray
    s: FloatArray
    error: FloatArray
    error_norm: float
    control: ControlOutput
    measurement: Measurement | None
    warnings: tuple[str, ...]

    @property
    def T(self) -> FloatArray:
        return self.control.T

    @property
    def pose(self) -> FloatArray:
        """cMo at this step as a pose vector (t [m], theta u [rad])."""
        return matrix_to_pose(self.cMo)


@dataclass
class Trajectory:
    """Per-step arrays of a run (K steps, N lines). Units: s, m, rad, m/s, rad/s, 1/m.

    ``pose[k]`` is cMo at ``t[k]`` and ``twist[k]`` the velocity applied from there;
    ``final_pose`` is cMo after the last step.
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

    ARRAYS = ("t", "pose", "twist", "s", "error", "error_norm", "rank", "cond", "gain")

    def __len__(self) -> int:
        return len(self.t)

    @property
    def final_pose_error(self) -> tuple[float, float]:
        """(translation [m], rotation [rad]) of the final pose from the desired one."""
        dt, dr = pose_error(pose_to_matrix(self.final_pose), pose_to_matrix(self.desired_pose))
        return float(dt), float(dr)

    def summary(self) -> dict:
        te, re = self.final_pose_error
        return {
            "steps": len(self),
            "time": float(self.t[-1] + (self.t[1] - self.t[0] if len(self) > 1 else 0.0)) if len(self) else 0.0,
            "final_error_norm": float(self.error_norm[-1]) if len(self) else float("nan"),
            "translation_error_m": te,
            "rotation_error_rad": re,
            "stop_reason": self.stop_reason,
            "min_rank": int(self.rank.min()) if len(self) else 0,
            "max_cond": float(self.cond.max()) if len(self) else float("nan"),
        }


def trajectory_from_steps(
    steps: list[Step],
    s_star: FloatArray,
    final_pose: FloatArray,
    desired_pose: FloatArray,
    stop_reason: str,
    events: list[str],
) -> Trajectory:
    """Stack recorded steps into a :class:`Trajectory`."""
    n2 = len(s_star)

    def col(f: Callable[[Step], object], shape: tuple[int, ...], dtype: type = float) -> np.ndarray:
        return np.array([f(s) for s in steps], dtype=dtype).reshape((len(steps),) + shape)

    return Trajectory(
        t=col(lambda s: s.t, ()),
        pose=matrix_to_pose(np.array([s.cMo for s in steps]).reshape(-1, 4, 4)),
        twist=col(lambda s: s.control.T, (6,)),
        s=col(lambda s: s.s, (n2,)),
        error=col(lambda s: s.error, (n2,)),
        error_norm=col(lambda s: s.error_norm, ()),
        rank=col(lambda s: s.control.pinv.rank, (), np.int64),
        cond=condition_numbers([s.control.pinv for s in steps]),
        gain=col(lambda s: s.control.gain, ()),
        s_star=np.array(s_star, dtype=float),
        final_pose=np.array(final_pose, dtype=float),
        desired_pose=np.array(desired_pose, dtype=float),
        stop_reason=stop_reason,
        events=events,
    )
