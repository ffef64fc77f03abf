"""The preset list has a robot and a hyperbolic scenario that run; the sensor line names the model."""

import numpy as np

from paraservo_viz import simulate
from paraservo_viz.app.config import presets
from paraservo_viz.app.sensor_panel import build_camera, describe
from paraservo_viz.core.unified import normalised_K


def test_the_robot_and_hyperbolic_presets_load_and_converge():
    p = presets()
    robot = p["robot: UR5e eye-in-hand (assets/robot_scenario.json)"]()
    hyper = p["hyperbolic mirror (d 0.1 m, p 0.025 m), noise-free"]()
    assert robot.robot is not None and robot.robot.urdf == "ur5e"
    assert hyper.camera.mirror == (0.1, 0.025) and hyper.noise_px == 0.0
    tr = simulate(hyper)
    assert tr.stop_reason.startswith("converged") and np.isfinite(tr.error_norm[-1])


def test_the_sensor_line_names_a_unified_xi_as_unified_and_a_mirror_as_hyperbolic(paper):
    K, size = normalised_K(paper.camera), paper.camera.image_size
    unified = describe(build_camera("unified", 0.8, 0.1, 0.025, K, size))
    mirror = describe(build_camera("hyperbolic", 0.8, 0.1, 0.025, K, size))
    assert unified.startswith("unified model, xi = 0.8;") and "hyperbolic" not in unified
    assert mirror.startswith("hyperbolic mirror, d = 0.1 m, p = 0.025 m (xi = 0.8944)")
