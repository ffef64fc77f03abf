import numpy as np
import pytest

from paraservo_viz import AdaptiveGain, ControlLaw, simulate
from paraservo_viz.core.se3 import pose_error, pose_to_matrix
from paraservo_viz.sensors.perspective import PerspectiveCamera, PerspectiveLineSensor
from paraservo_viz.sim.batch import CONVERGED, LOST, random_initial_poses, simulate_batch


@pytest.mark.parametrize("mode", ["current", "desired", "mean"])
def test_batch_is_bit_for_bit_the_single_simulator(paper, mode):
    sc = paper.replace(noise_px=0.0, control=ControlLaw(interaction=mode), max_steps=3000)
    rng = np.random.default_rng(1)
    poses, _, _ = random_initial_poses(sc.desired_pose, 6, 0.3, 0.5, rng)
    res = simulate_batch(sc, poses)
    for i in range(len(poses)):
        tr = simulate(sc.replace(initial_pose=poses[i]))
        assert res.steps[i] == len(tr)
        assert np.array_equal(res.final_pose[i], tr.final_pose), i
        assert res.error_norm[i] == tr.error_norm[-1]
    assert (res.status == CONVERGED).sum() >= 3


def test_batch_perspective_bit_for_bit_and_loses_lines(paper):
    sensor = PerspectiveLineSensor(PerspectiveCamera(fov_deg=100.0))
    sc = paper.replace(noise_px=0.0, max_steps=1500)
    poses, _, _ = random_initial_poses(sc.desired_pose, 6, 0.2, 0.3, np.random.default_rng(2))
    res = simulate_batch(sc, poses, sensor)
    for i in range(len(poses)):
        tr = simulate(sc.replace(initial_pose=poses[i]), sensor=sensor)
        assert res.steps[i] == len(tr)
        assert np.array_equal(res.final_pose[i], tr.final_pose)
        assert (res.status[i] == LOST) == ("lost" in tr.stop_reason)


def test_random_initial_poses_have_the_asked_displacement(paper):
    poses, t_mag, r_mag = random_initial_poses(paper.desired_pose, 200, 0.4, 0.6, np.random.default_rng(0))
    te, re = pose_error(pose_to_matrix(poses), pose_to_matrix(paper.desired_pose))
    assert np.allclose(te, t_mag) and np.allclose(re, r_mag)
    assert t_mag.max() <= 0.4 and r_mag.max() <= 0.6


def test_success_criterion(paper):
    sc = paper.replace(noise_px=0.0)
    res = simulate_batch(sc, np.array([paper.initial_pose, paper.desired_pose]))
    assert res.success().all()
    assert res.translation_error.max() < 1e-6


def _assert_batch_matches_single(sc, poses, sensor=None):
    res = simulate_batch(sc, poses, sensor)
    for i in range(len(poses)):
        tr = simulate(sc.replace(initial_pose=poses[i]), sensor=sensor)
        assert res.steps[i] == len(tr), i
        assert np.array_equal(res.final_pose[i], tr.final_pose), i
        assert res.error_norm[i] == tr.error_norm[-1], i
    return res


def test_batch_bit_for_bit_with_adaptive_gain_and_saturation(paper):
    law = ControlLaw(
        gain=AdaptiveGain(gain_at_zero=2.0, gain_at_infinity=0.4, slope_at_zero=10.0),
        max_linear_speed=0.05,
        max_angular_speed=0.1,
    )
    sc = paper.replace(noise_px=0.0, control=law, max_steps=2000)
    poses, _, _ = random_initial_poses(sc.desired_pose, 5, 0.3, 0.5, np.random.default_rng(3))
    res = _assert_batch_matches_single(sc, poses)
    assert (res.status == CONVERGED).sum() >= 3


def test_batch_bit_for_bit_with_segments_and_wide_starts(paper):
    """Finite segments (visibility of each arc), and starts far enough that some runs lose a line
    and some steps go through the SVD fallback of the law."""
    from paraservo_viz import lines_from_points
    from paraservo_viz.core.lines import Lines, closest_point

    P0 = closest_point(paper.lines.n, paper.lines.u)
    seg = np.stack([P0 - 0.7 * paper.lines.u, P0 + 0.7 * paper.lines.u], axis=1)
    n, u = lines_from_points(seg[:, 0], seg[:, 1])
    sc = paper.replace(lines=Lines(n=n, u=u, segments=seg), noise_px=0.0, max_steps=1500)
    poses, _, _ = random_initial_poses(sc.desired_pose, 8, 0.5, 1.0, np.random.default_rng(4))
    _assert_batch_matches_single(sc, poses)


def test_few_and_many_lines_give_the_same_bits(paper):
    """A few lines of one pose are computed in Python floats, many (or a batch) on arrays."""
    from paraservo_viz.core.features import line_features, line_interaction
    from paraservo_viz.core.kernels import SCALAR_LINES
    from paraservo_viz.core.lines import Lines
    from paraservo_viz.core.se3 import cross

    rng = np.random.default_rng(5)
    u = rng.normal(size=(SCALAR_LINES + 4, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    many = Lines(n=cross(rng.normal(size=u.shape) * 0.5 + [0, 0, -1.0], u), u=u)
    poses, _, _ = random_initial_poses(paper.desired_pose, 40, 0.3, 0.5, rng)
    cMo = pose_to_matrix(poses)
    for lines in (paper.lines, many):
        n_c, u_c = lines.in_camera(cMo)
        assert n_c.size > 3 * SCALAR_LINES
        L, s = line_interaction(n_c, u_c, 0.05), line_features(n_c, 0.05)
        for i in range(len(cMo)):
            n1, u1 = lines.in_camera(cMo[i : i + 1])
            assert np.array_equal(n1[0], n_c[i]) and np.array_equal(u1[0], u_c[i])
            assert np.array_equal(line_interaction(n1, u1, 0.05)[0], L[i])
            assert np.array_equal(line_features(n1, 0.05)[0], s[i])
