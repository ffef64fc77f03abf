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


def test_downloads_are_named_after_the_scenario_and_what_they_hold():
    """Runs of several scenarios downloaded to one folder keep apart: the scenario's name (reduced
    to letters, digits, '.', '-', '_'; nothing of a path; never empty or hidden) and what the file is."""
    import types

    from paraservo_viz.app.downloads import NAME_CHARS, download_image, download_name

    assert download_name("paper", "trajectory", "csv") == "paper_trajectory.csv"
    assert download_name("paper", "", "json") == "paper.json"
    assert download_name("Fig. 4 run", "figures", "pdf") == "Fig._4_run_figures.pdf"
    assert download_name("../../etc/passwd", "trajectory", "zip") == "etc_passwd_trajectory.zip"
    assert download_name("Übung 3", "trajectory", "npz") == "Übung_3_trajectory.npz"
    for empty in ("", "...", "/", " "):
        assert download_name(empty, "trajectory", "csv") == "scenario_trajectory.csv"
    long = download_name("x" * 200, "image_step3", "png")
    assert long == "x" * NAME_CHARS + "_image_step3.png"
    sent = []
    client = types.SimpleNamespace(send_file_download=lambda name, data, save_immediately: sent.append((name, data)))
    download_image(types.SimpleNamespace(client=client), np.zeros((4, 4, 3), np.uint8), "paper", 12)
    assert sent[0][0] == "paper_image_step12.png" and sent[0][1].startswith(b"\x89PNG")
