import numpy as np
import pytest

from paraservo_viz import ControlLaw, simulate
from paraservo_viz.batch import CONVERGED, LOST, random_initial_poses, simulate_batch
from paraservo_viz.perspective import PerspectiveCamera, PerspectiveLineSensor
from paraservo_viz.se3 import pose_to_matrix, pose_error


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
