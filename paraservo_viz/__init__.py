"""paraservo-viz: paracatadioptric visual servoing from lines (model, simulator, renderer, app).

Layers, lowest first (each imports only those below it; ``tests/test_layers.py`` enforces it):
:mod:`.core` (pure numpy model) -> :mod:`.sensors` -> :mod:`.control` -> :mod:`.robot` ->
:mod:`.scenario` -> :mod:`.sim` -> :mod:`.studies` -> :mod:`.imaging` (OpenCV) -> :mod:`.live` ->
:mod:`.app` (viser), with :mod:`.cli` and :mod:`.export` on top. Importing this package loads
nothing but its version: each public name is loaded on first use (:func:`make_sensor`: the
imaging layer, OpenCV).
"""

from typing import TYPE_CHECKING, Any

from .version import __version__

#: Each public name and the module it comes from, imported when the name is first used (PEP 562):
#: importing the package itself loads nothing else, so the command line's start-up handles Ctrl-C
#: from its first instant (``__main__``) and ``make_sensor`` (OpenCV) costs only its user.
_PUBLIC = {
    "AdaptiveGain": ".control",
    "ControlLaw": ".control",
    "control_law": ".control",
    "pseudo_inverse": ".control",
    "saturate": ".control",
    "ParaCatadioptricCamera": ".core.camera",
    "conic_to_pixel": ".core.features",
    "line_conic": ".core.features",
    "line_features": ".core.features",
    "line_interaction": ".core.features",
    "stack_interaction": ".core.features",
    "Lines": ".core.lines",
    "lines_from_points": ".core.lines",
    "normalize_pluecker": ".core.lines",
    "transform_lines": ".core.lines",
    "exp_twist": ".core.se3",
    "integrate_twist": ".core.se3",
    "matrix_to_pose": ".core.se3",
    "pose_error": ".core.se3",
    "pose_to_matrix": ".core.se3",
    "UnifiedCamera": ".core.unified",
    "DegenerateGeometryError": ".errors",
    "ParaservoError": ".errors",
    "ScenarioError": ".errors",
    "Scenario": ".scenario",
    "load_scenario": ".scenario",
    "measure_features": ".sensors.noise",
    "Simulator": ".sim",
    "Trajectory": ".sim",
    "simulate": ".sim",
    "make_sensor": ".imaging",
}

if TYPE_CHECKING:  # what type checkers and editors see
    from .control import AdaptiveGain, ControlLaw, control_law, pseudo_inverse, saturate
    from .core.camera import ParaCatadioptricCamera
    from .core.features import conic_to_pixel, line_conic, line_features, line_interaction, stack_interaction
    from .core.lines import Lines, lines_from_points, normalize_pluecker, transform_lines
    from .core.se3 import exp_twist, integrate_twist, matrix_to_pose, pose_error, pose_to_matrix
    from .core.unified import UnifiedCamera
    from .errors import DegenerateGeometryError, ParaservoError, ScenarioError
    from .imaging import make_sensor
    from .scenario import Scenario, load_scenario
    from .sensors.noise import measure_features
    from .sim import Simulator, Trajectory, simulate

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
    """A public name (:data:`_PUBLIC`), imported from its module when first asked for."""
    module = _PUBLIC.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_PUBLIC))
