"""paraservo-viz: paracatadioptric visual servoing from lines (model, simulator, renderer, app).

The math core (camera, lines, features, measurement, control, se3, scenario, simulation) is pure
numpy; rendering (OpenCV) and the viser app are imported only when used.
"""

from .camera import ParaCatadioptricCamera
from .control import AdaptiveGain, ControlLaw, control_law, pseudo_inverse, saturate
from .errors import DegenerateGeometryError, ParaservoError, ScenarioError
from .features import conic_to_pixel, line_conic, line_features, line_interaction, stack_interaction
from .lines import Lines, lines_from_points, normalize_pluecker, transform_lines
from .measurement import measure_features
from .scenario import Scenario
from .se3 import exp_twist, integrate_twist, matrix_to_pose, pose_error, pose_to_matrix
from .simulation import Simulator, Trajectory, simulate

__version__ = "0.1.0"

__all__ = [
    "AdaptiveGain", "ControlLaw", "DegenerateGeometryError", "Lines", "ParaCatadioptricCamera",
    "ParaservoError", "Scenario", "ScenarioError", "Simulator", "Trajectory", "__version__",
    "conic_to_pixel", "control_law", "exp_twist", "integrate_twist", "line_conic", "line_features",
    "line_interaction", "lines_from_points", "matrix_to_pose", "measure_features", "normalize_pluecker",
    "pose_error", "pose_to_matrix", "pseudo_inverse", "saturate", "simulate", "stack_interaction",
    "transform_lines",
]
