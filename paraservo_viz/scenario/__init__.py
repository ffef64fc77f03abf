"""Layer 3.75, the scenario: what a run is of (camera, lines, poses, law, sensor, robot, stop rules)
and its JSON files.

* :mod:`.scenario`: the model (:class:`Scenario`), pose and feature-source checks;
* :mod:`.scenario_file`, :mod:`.validate`: scenario files (format versions 1 and 2), the bounded
  reader and the validators of every key;
* :mod:`.camera_config`, :mod:`.robot_config`: the ``camera`` (v2 camera models, calibration files)
  and ``robot`` keys.

May import: numpy, :mod:`paraservo_viz.core`, :mod:`~paraservo_viz.sensors`,
:mod:`~paraservo_viz.control`, :mod:`~paraservo_viz.robot`, :mod:`paraservo_viz.errors`,
:mod:`paraservo_viz.outputs`; PyYAML lazily (calibration files). No OpenCV, viser or trimesh.
"""

from .scenario import Scenario
from .scenario_file import load_scenario, resolve_scenario, scenario_from_dict, scenario_from_json

__all__ = ["Scenario", "load_scenario", "resolve_scenario", "scenario_from_dict", "scenario_from_json"]
