"""The scenario's ``"robot"`` key (format version 2): the eye-in-hand arm that carries the camera.

``{"urdf": NAME_OR_PATH, "end_effector": LINK, "q0": [..], "eMc": [6], "base_pose": [6], "limits": true}``

* ``urdf``: a built-in robot (``assets/robots/NAME.urdf``: ``ur5e``, ``panda``) or a URDF file; a
  relative path is taken from the scenario file's folder;
* ``end_effector``: the link that carries the camera (default: the link farthest from the base);
* ``q0``: the initial joint vector in the URDF's actuated-joint order [rad, or m for a prismatic
  joint], within the position limits;
* ``eMc``: the camera (mirror focus frame) in the end-effector frame, ``base_pose``: the robot base
  in the world frame, both ``(t [m], theta u [rad])`` (default: identity);
* ``limits``: enforce the URDF's joint position and velocity limits (default true).

The initial camera pose follows from q0: ``cMo = (wMb bMe(q0) eMc)^-1`` (the file's
``initial_pose`` is then refused). Invalid input raises ScenarioError with the key path
(``robot.q0[2]: ...``).
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..core.kernels import FloatArray
from ..core.se3 import matrix_to_pose
from ..errors import ScenarioError
from ..inputs import describe, printable
from ..robot import Arm, builtin_robots, is_robot_name, looks_like_path, unknown_robot
from .camera_config import UPLOAD_NO_FILES
from .validate import numbers

#: Keys of the ``"robot"`` object.
ROBOT_KEYS = ("urdf", "end_effector", "q0", "eMc", "base_pose", "limits")
#: |t| of eMc and base_pose above this [m] is not a sensible robot placement.
MAX_OFFSET_M = 100.0


def _check_pose6(value: Any, where: str) -> FloatArray:
    """(t [m], theta u [rad]): 6 finite numbers, |theta u| <= pi, |t| <= :data:`MAX_OFFSET_M`."""
    r = numbers(value, where, (6,))
    rot, trans = math.hypot(*r[3:].tolist()), math.hypot(*r[:3].tolist())
    if rot > math.pi + 1e-9:
        raise ScenarioError(where, f"rotation |theta u| = {rot:.4g} rad exceeds pi")
    if trans > MAX_OFFSET_M:
        raise ScenarioError(where, f"translation |t| = {trans:.4g} m is over {MAX_OFFSET_M:g} m")
    return r


@dataclass(frozen=True, eq=False)
class RobotConfig:
    """A validated ``"robot"`` key and the :class:`~paraservo_viz.robot.Arm` it builds (``arm``).

    ``urdf`` as written (a built-in name or a path), ``urdf_path`` the file it names; ``q0``
    [rad / m]; ``eMc``, ``base_pose`` pose vectors (t [m], theta u [rad]); ``limits`` whether
    the joint limits are enforced; ``saved_as``: what :meth:`to_dict` writes for a URDF file
    instead of its absolute path (the app's downloads: its file name only, a browser is given no
    server path).
    """

    urdf: str
    q0: FloatArray
    end_effector: str | None = None
    eMc: FloatArray = dataclasses.field(default_factory=lambda: np.zeros(6))
    base_pose: FloatArray = dataclasses.field(default_factory=lambda: np.zeros(6))
    limits: bool = True
    base_dir: Path | None = None
    saved_as: str | None = None
    arm: Arm = dataclasses.field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.urdf, str) or not self.urdf.strip():
            raise ScenarioError(
                "robot.urdf", f"must be a built-in robot name or a URDF path, got {describe(self.urdf)}"
            )
        if not (is_robot_name(self.urdf) or looks_like_path(self.urdf) or os.path.lexists(self.urdf_path)):
            raise unknown_robot(self.urdf)  # a plain name (joined to the folder below): described, not repeated
        if self.end_effector is not None and not isinstance(self.end_effector, str):
            raise ScenarioError("robot.end_effector", f"must be a link name, got {describe(self.end_effector)}")
        if not isinstance(self.limits, bool):
            raise ScenarioError("robot.limits", f"must be true or false, got {describe(self.limits)}")
        if self.saved_as is not None and not (isinstance(self.saved_as, str) and self.saved_as.strip()):
            raise ScenarioError("robot.urdf", f"a URDF is saved by a name, got {describe(self.saved_as)}")
        eMc = _check_pose6(self.eMc, "robot.eMc")
        base = _check_pose6(self.base_pose, "robot.base_pose")
        arm = Arm.load(
            self.urdf_path, self.end_effector, eMc, base, position_limits=self.limits, velocity_limits=self.limits
        )
        object.__setattr__(self, "eMc", eMc)
        object.__setattr__(self, "base_pose", base)
        object.__setattr__(self, "end_effector", arm.robot.end_effector)
        object.__setattr__(self, "q0", arm.check_q(self.q0, "robot.q0"))
        object.__setattr__(self, "arm", arm)

    @property
    def urdf_path(self) -> str:
        """The URDF to load: a built-in name as is, a relative path joined to :attr:`base_dir`."""
        if is_robot_name(self.urdf) or self.base_dir is None or Path(self.urdf).expanduser().is_absolute():
            return self.urdf
        return str(self.base_dir / self.urdf)

    @property
    def initial_pose(self) -> FloatArray:
        """cMo at q0, ``(wMb bMe(q0) eMc)^-1``, as a pose vector (t [m], theta u [rad])."""
        return matrix_to_pose(self.arm.camera_pose(self.q0))

    def replace(self, **changes: Any) -> RobotConfig:
        """A copy with some fields changed (validated again; the URDF is read again)."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """The ``"robot"`` JSON object: a built-in by its name, a file by its absolute path (so that
        the saved scenario loads from any folder), or by :attr:`saved_as` when set."""
        if is_robot_name(self.urdf):
            urdf = self.urdf
        else:
            urdf = self.saved_as or str(Path(self.urdf_path).expanduser().resolve())
        return {
            "urdf": urdf,
            "end_effector": self.end_effector,
            "q0": self.q0.tolist(),
            "eMc": self.eMc.tolist(),
            "base_pose": self.base_pose.tolist(),
            "limits": self.limits,
        }


def robot_from_json(
    d: Any, base_dir: Path | None = None, upload: bool = False, urdfs: Mapping[str, str] | None = None
) -> RobotConfig:
    """Validate the ``"robot"`` object of a scenario file (module docstring); relative URDF paths
    are taken from ``base_dir`` (the scenario file's folder); ``upload``: only a robot name (a
    built-in or ``example-robot-data:NAME``), no URDF path, or a file name of ``urdfs`` (file name
    -> path of the URDFs the same user uploaded: the app's "upload URDF"; saved by that name)."""
    if not isinstance(d, dict):
        raise ScenarioError("robot", f"must be a JSON object, got {describe(d)}")
    for k in d:
        if k not in ROBOT_KEYS and not str(k).startswith("_") and k != "description":
            raise ScenarioError(f"robot.{printable(str(k))}", f"unknown key (expected one of: {', '.join(ROBOT_KEYS)})")
    if "urdf" not in d:
        raise ScenarioError("robot.urdf", "missing required key")
    if "q0" not in d:
        raise ScenarioError("robot.q0", "missing required key")
    urdf, saved_as = d["urdf"], None
    if upload and isinstance(urdf, str) and urdf in (urdfs or {}):
        urdf, saved_as = (urdfs or {})[urdf], urdf
    elif upload and not (isinstance(urdf, str) and is_robot_name(urdf)):
        names = ", ".join(builtin_robots())
        raise ScenarioError(
            "robot.urdf",
            f"{UPLOAD_NO_FILES}: name a built-in robot ({names}), or upload that URDF in the Robot folder first "
            "('upload URDF'; a scenario names it by its file name)",
        )
    q0 = d["q0"]
    if not isinstance(q0, list):
        raise ScenarioError("robot.q0", f"must be a list of joint values [rad or m], got {describe(q0)}")
    q = np.array([numbers(v, f"robot.q0[{i}]", ()) for i, v in enumerate(q0)], dtype=float)
    return RobotConfig(
        urdf=urdf,
        q0=q,
        end_effector=d.get("end_effector"),
        eMc=d.get("eMc", [0.0] * 6),
        base_pose=d.get("base_pose", [0.0] * 6),
        limits=d.get("limits", True),
        base_dir=base_dir,
        saved_as=saved_as,
    )
