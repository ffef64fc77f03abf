"""paraservo-viz: paracatadioptric visual servoing from lines (model, simulator, renderer, app).

Layers, lowest first (each imports only those below it; ``tests/test_layers.py`` enforces it):
:mod:`.core` (pure numpy model) -> :mod:`.sensors` -> :mod:`.control` -> :mod:`.robot` ->
:mod:`.scenario` -> :mod:`.sim` -> :mod:`.studies` -> :mod:`.imaging` (OpenCV) -> :mod:`.live` ->
:mod:`.app` (viser), with :mod:`.cli` and :mod:`.export` on top. Importing this package loads the
numpy layers only; :func:`make_sensor` (the imaging layer) is loaded on first use.
"""

from typing import Any

from .control import AdaptiveGain, ControlLaw, control_law, pseudo_inverse, saturate
from .core.camera import ParaCatadioptricCamera
from .core.features import conic_to_pixel, line_conic, line_features, line_interaction, stack_interaction
from .core.lines import Lines, lines_from_points, normalize_pluecker, transform_lines
from .core.se3 import exp_twist, integrate_twist, matrix_to_pose, pose_error, pose_to_matrix
from .core.unified import UnifiedCamera
from .errors import DegenerateGeometryError, ParaservoError, ScenarioError
from .scenario import Scenario, load_scenario
from .sensors.noise import measure_features
from .sim import Simulator, Trajectory, simulate
from .version import __version__

__all__ = [
    "AdaptiveGain",
    "ControlLaw",
    "DegenerateGeometryError",
    "Lines",
    "ParaCatadioptricCamera",
    "ParaservoError",
    "Scenario",
    "ScenarioError",
    "Simulator",
    "Trajectory",
    "UnifiedCamera",
    "__version__",
    "conic_to_pixel",
    "control_law",
    "exp_twist",
    "integrate_twist",
    "line_conic",
    "line_features",
    "line_interaction",
    "lines_from_points",
    "load_scenario",
    "make_sensor",
    "matrix_to_pose",
    "measure_features",
    "normalize_pluecker",
    "pose_error",
    "pose_to_matrix",
    "pseudo_inverse",
    "saturate",
    "simulate",
    "stack_interaction",
    "transform_lines",
]


def __getattr__(name: str) -> Any:
    """``make_sensor`` from the imaging layer (OpenCV), imported when first asked for."""
    if name == "make_sensor":
        from .imaging import make_sensor

        return make_sensor
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
