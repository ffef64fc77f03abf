"""Layer 3.5, robot: the eye-in-hand arm that carries the camera (ViSP's vpSimulatorViper850 / Afma6).

* :mod:`.urdf`: URDF files (any path, a built-in ``assets/robots/NAME.urdf``: ``ur5e``, ``panda``, or
  ``example-robot-data:panda`` / ``:ur5``) loaded with yourdfpy (kinematics only, no meshes;
  :func:`mesh_path` resolves ``package://`` mesh names for the app), validated, reduced to the kinematic chain
  base -> end effector (:class:`RobotModel`);
* :mod:`.kinematics`: numpy forward kinematics bMe(q), the geometric Jacobian in the base frame and
  the camera-frame Jacobian J_c(q) through eMc;
* :mod:`.arm`: :class:`Arm`, the camera pose cMw(q), the joint velocities qdot = J_c^+ T by damped
  least squares, joint velocity and position limits, singularity warnings, exact integration of q.

Units: rad, m, rad/s, m/s. May import: numpy, yourdfpy, :mod:`paraservo_viz.core`,
:mod:`paraservo_viz.errors`. Nothing above (control, sim and up import this layer, not the reverse).
"""

from .arm import MAX_DAMPING, SINGULAR_THRESHOLD, Arm, ArmStep, JointStep, JointVelocities
from .kinematics import KinematicChain, base_jacobian, camera_jacobian, camera_kinematics, forward_kinematics
from .urdf import (
    ChainJoint,
    RobotModel,
    builtin_robots,
    example_robot_data_dir,
    filename_handler,
    is_robot_name,
    load_robot,
    load_with_meshes,
    looks_like_path,
    mesh_path,
    package_roots,
    resolve_urdf,
    robots_dir,
    unknown_robot,
)

__all__ = [
    "MAX_DAMPING",
    "SINGULAR_THRESHOLD",
    "Arm",
    "ArmStep",
    "ChainJoint",
    "JointStep",
    "JointVelocities",
    "KinematicChain",
    "RobotModel",
    "base_jacobian",
    "builtin_robots",
    "camera_jacobian",
    "camera_kinematics",
    "example_robot_data_dir",
    "filename_handler",
    "forward_kinematics",
    "is_robot_name",
    "load_robot",
    "load_with_meshes",
    "looks_like_path",
    "mesh_path",
    "package_roots",
    "resolve_urdf",
    "robots_dir",
    "unknown_robot",
]
