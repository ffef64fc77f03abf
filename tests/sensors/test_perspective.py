import numpy as np
import pytest
from geometry import random_lines, random_pose

from paraservo_viz import ScenarioError, pose_to_matrix, simulate, transform_lines
from paraservo_viz.core.se3 import integrate_twist
from paraservo_viz.sensors.perspective import (
    PerspectiveCamera,
    PerspectiveLineSensor,
    image_segment,
    rho_theta,
    rho_theta_interaction,
)


def test_rho_theta_describe_the_projected_line(rng):
    n, u = random_lines(rng, 30)
    s = rho_theta(n)
    from paraservo_viz.core.lines import points_on_lines

    X = points_on_lines(n, u, rng.uniform(-3, 3, size=(30, 20)))
    front = X[..., 2] > 0.01
    xy = X[..., :2] / X[..., 2:3]
    res = xy[..., 0] * np.cos(s[:, None, 1]) + xy[..., 1] * np.sin(s[:, None, 1]) - s[:, None, 0]
    assert np.max(np.abs(res[front])) < 1e-9


@pytest.mark.parametrize("seed", range(3))
def test_interaction_matches_finite_differences(seed):
    rng = np.random.default_rng(seed)
    n_w, u_w = random_lines(rng, 6)
    cMo = pose_to_matrix(random_pose(rng))
    n, u = transform_lines(cMo, n_w, u_w)
    L = rho_theta_interaction(n, u)
    h = 1e-6
    fd = np.zeros_like(L)
    sensor = PerspectiveLineSensor()
    for j in range(6):
        T = np.zeros(6)
        T[j] = 1.0
        sp = rho_theta(transform_lines(integrate_twist(cMo, T, h), n_w, u_w)[0]).reshape(-1)
        sm = rho_theta(transform_lines(integrate_twist(cMo, T, -h), n_w, u_w)[0]).reshape(-1)
        fd[:, :, j] = (sensor.error(sp, sm) / (2 * h)).reshape(-1, 2)
    assert np.max(np.abs(fd - L)) < 1e-6 * np.abs(L).max()


def test_theta_error_wraps():
    e = PerspectiveLineSensor().error(np.array([0.1, np.pi - 0.01]), np.array([0.1, -np.pi + 0.01]))
    assert e[1] == pytest.approx(-0.02)


def test_frame_clipping():
    cam = PerspectiveCamera(fov_deg=90)  # normalised frame about [-1, 1]^2
    n = np.array([[0.0, 0, 0], [0, 0, 0], [0, 0, 0]])
    P = np.array([[0.0, 0, 2], [3.0, 0, 1], [0.0, 0, -1]])  # centre; far right; behind
    u = np.array([[0.0, 1, 0], [0, 1, 0], [0, 1, 0]])
    n = np.cross(P, u)
    seg, seen = image_segment(cam, n, u)
    assert seen.tolist() == [True, False, False]
    assert np.allclose(np.abs(seg[0, :, 1]), 1.0, atol=2e-3)  # clipped at the frame's top and bottom


def test_perspective_loses_lines_the_omni_camera_keeps(paper):
    # from this start a 100 degree pinhole camera does not see every line; the mirror does
    start = np.array([0.2608, 0.4565, 0.7160, 0.1820, 0.6571, -0.0210])
    sc = paper.replace(noise_px=0.0, initial_pose=start)
    omni = simulate(sc)
    assert omni.stop_reason.startswith("converged") and omni.final_pose_error[0] < 1e-6
    narrow = simulate(sc, sensor=PerspectiveLineSensor(PerspectiveCamera(fov_deg=100)))
    assert "lost" in narrow.stop_reason and "field of view" in narrow.stop_reason
    # a 60 degree camera does not even see the desired image
    from paraservo_viz import DegenerateGeometryError

    with pytest.raises(DegenerateGeometryError, match="field of view"):
        simulate(paper.replace(noise_px=0.0), sensor=PerspectiveLineSensor(PerspectiveCamera(fov_deg=60)))


def test_wide_perspective_converges_near_the_goal(paper):
    sc = paper.replace(noise_px=0.0, initial_pose=paper.desired_pose + np.array([0.02, -0.01, 0.03, 0.02, 0.0, -0.03]))
    tr = simulate(sc, sensor=PerspectiveLineSensor(PerspectiveCamera(fov_deg=120)))
    assert tr.stop_reason.startswith("converged")
    assert tr.final_pose_error[0] < 1e-6


def test_bad_fov():
    with pytest.raises(ScenarioError, match="fov"):
        PerspectiveCamera(fov_deg=200)
