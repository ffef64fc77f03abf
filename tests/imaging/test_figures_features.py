"""Figures and image overlays of runs with other sensors: k components per line in the s - s*
panel with the sensor's unit, and trails drawn from the normals whatever the features."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from paraservo_viz import Scenario, UnifiedCamera, pose_to_matrix, simulate
from paraservo_viz.core.unified_features import sphere_features
from paraservo_viz.export import features_of, metadata, read_table, write_trajectory
from paraservo_viz.imaging.background import background
from paraservo_viz.imaging.curves import normal_conic_centres_px, trajectory_normals
from paraservo_viz.imaging.figures import RunData, RunInfo, run_figure
from paraservo_viz.imaging.omni import render_image, render_scenario
from paraservo_viz.imaging.omni_figure import omni_figure
from paraservo_viz.imaging.style import RenderStyle, line_colors
from paraservo_viz.sensors import PerspectiveCamera, PerspectiveLineSensor, UnifiedLineSensor


@pytest.fixture(scope="module")
def sphere_run():
    sc = Scenario.paper().replace(camera=UnifiedCamera(0.3), noise_px=0.0, max_steps=400)  # centres in the image
    return sc, simulate(sc, sensor=UnifiedLineSensor(sc.camera, "sphere", name="omni"))


def test_the_error_panel_has_three_components_per_line_and_a_dimensionless_label(sphere_run):
    sc, tr = sphere_run
    fig = run_figure(RunData.from_trajectory(tr), RunInfo.from_scenario(sc, tr.stop_reason))
    errors, norm = fig.axes[0], fig.axes[3]
    assert errors.get_ylabel() == r"$s - s^*$ [1]" and norm.get_ylabel() == r"$\|s - s^*\|$ [1]"
    assert len(errors.lines) == 9
    colours = line_colors(3) / 255.0
    for i in range(3):
        for j, (axis, style) in enumerate(zip("xyz", ("-", "--", ":"))):
            ln = errors.lines[3 * i + j]
            assert np.array_equal(ln.get_ydata(), tr.error[:, 3 * i + j]) and ln.get_linestyle() == style
            assert ln.get_label() == f"line {i + 1}: $e_{axis}$" and np.allclose(ln.get_color(), colours[i])
    assert np.array_equal(norm.lines[0].get_ydata(), tr.error_norm)


def test_each_sensors_unit_label(paper):
    sc = paper.replace(noise_px=0.0, max_steps=30)
    persp = simulate(sc, sensor=PerspectiveLineSensor(PerspectiveCamera(fov_deg=100)))
    ax = run_figure(RunData.from_trajectory(persp), what=("errors",)).axes[0]
    assert ax.get_ylabel() == r"$s - s^*$ [$\rho$: 1, $\theta$: rad]"
    assert [ln.get_label() for ln in ax.lines[:2]] == [r"line 1: $e_{\rho}$", r"line 1: $e_{\theta}$"]
    uni = simulate(sc.replace(camera=UnifiedCamera(0.5)))
    assert run_figure(RunData.from_trajectory(uni), what=("errors",)).axes[0].get_ylabel() == r"$s - s^*$ [1]"
    assert run_figure(RunData.from_trajectory(simulate(sc)), what=("norm",)).axes[0].get_ylabel().endswith("[1/m]")


def test_run_data_of_an_exported_sphere_run_is_the_trajectorys(sphere_run, tmp_path):
    sc, tr = sphere_run
    for ext in ("csv", "json", "npz"):
        path = tmp_path / f"run.{ext}"
        write_trajectory(tr, path, sc)
        a = RunData.from_trajectory(tr)
        b = RunData.from_columns(read_table(path), sc.desired_pose, features_of(metadata(tr, sc)))
        assert b.features == a.features and b.n_lines == 3
        for name in ("t", "twist", "error", "error_norm", "pose"):
            assert np.array_equal(getattr(a, name), getattr(b, name)), (ext, name)


def test_the_image_trail_of_a_sphere_run_is_drawn_at_the_conic_centres_of_its_normals(sphere_run):
    sc, tr = sphere_run
    cam = sc.camera
    normals = trajectory_normals(cam, tr)
    N = len(sc.lines)
    assert np.allclose(normals, tr.s.reshape(len(tr), N, 3))  # h are the normals themselves
    style = RenderStyle(show_lines=False, show_conics=False, show_desired=False, show_feature_points=False)
    style = dataclasses.replace(style, show_legend=False, show_trails=True, trail_conics=0, show_grid=False)
    img = render_scenario(sc, pose_to_matrix(tr.final_pose), trajectory=tr, style=style)
    bg = background(cam, style)
    centres = normal_conic_centres_px(cam, normals)
    mids = np.rint(0.5 * (centres[:-1] + centres[1:])).astype(int).reshape(-1, 2)
    w, h = cam.image_size
    inside = mids[(mids[:, 0] >= 1) & (mids[:, 0] < w - 1) & (mids[:, 1] >= 1) & (mids[:, 1] < h - 1)]
    assert len(inside) > 1000
    near = [
        np.abs(img[y - 1 : y + 2, x - 1 : x + 2].astype(int) - bg[y - 1 : y + 2, x - 1 : x + 2]).max()
        for x, y in inside
    ]
    assert np.mean(np.array(near) > 60) > 0.95
    # the same planes given as the unified camera's ratio features (n_x, n_y)/n_z: the same trail
    ratio = (normals[..., :2] / normals[..., 2:]).reshape(len(tr), -1)
    n_c, u_c = sc.lines.in_camera(pose_to_matrix(tr.final_pose))
    again = render_image(cam, (n_c, u_c), style=style, feature_trails=ratio)
    assert np.mean(np.any(again != img, axis=-1)) < 1e-4


def test_the_print_figure_of_a_sphere_run_has_its_trail(sphere_run):
    sc, tr = sphere_run
    fig = omni_figure(sc, pose_to_matrix(tr.final_pose), trajectory=tr)
    n, _ = sc.lines.in_camera(pose_to_matrix(tr.pose))  # the true normals at the recorded poses
    centres = normal_conic_centres_px(sc.camera, sphere_features(n))
    trails = [ln for ln in fig.axes[0].lines if ln.get_alpha() == 0.8 and ln.get_linewidth() == 0.8]
    assert len(trails) == 3  # one run per line: every centre is in the image at xi = 0.3
    for i, ln in enumerate(trails):
        assert np.allclose(ln.get_xdata(), centres[:, i, 0]) and np.allclose(ln.get_ydata(), centres[:, i, 1])
