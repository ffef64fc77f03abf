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


def test_the_figures_velocity_colours_are_the_app_charts(paper):
    from matplotlib.colors import to_hex

    from paraservo_viz.app import plots
    from paraservo_viz.imaging.figures import RunData, run_figure

    fig = run_figure(RunData.from_trajectory(simulate(paper.replace(noise_px=0.0), steps=20)))
    axes = [ax for ax in fig.axes if ax.get_ylabel().startswith(("translational", "rotational"))]
    assert len(axes) == 2
    for ax in axes:
        assert tuple(to_hex(line.get_color()) for line in ax.get_lines()) == plots.AXIS_COLORS
