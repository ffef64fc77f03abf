"""Layer 4, the simulator: scenarios and their files, the simulated free-flying camera
(ViSP's vpSimulatorCamera) with its fast path, the batched simulator and convergence-basin maps.

* :mod:`.scenario`, :mod:`.scenario_file`, :mod:`.validate`: the scenario model, its JSON files;
* :mod:`.simulator`, :mod:`.trajectory`, :mod:`.fast_path`: one run, what it records;
* :mod:`.batch`, :mod:`.basin`: B runs at once, basin maps.

May import: numpy, :mod:`paraservo_viz.core`, :mod:`~paraservo_viz.sensors`,
:mod:`~paraservo_viz.control`, :mod:`paraservo_viz.errors`. No OpenCV, viser or trimesh.
"""

from .scenario import Scenario
from .scenario_file import load_scenario, resolve_scenario, scenario_from_dict, scenario_from_json
from .simulator import Simulator, simulate
from .trajectory import Step, Trajectory

__all__ = [
    "Scenario",
    "Simulator",
    "Step",
    "Trajectory",
    "load_scenario",
    "resolve_scenario",
    "scenario_from_dict",
    "scenario_from_json",
    "simulate",
]
