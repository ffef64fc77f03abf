import numpy as np
import pytest
from batch_oracle import assert_runs_are_simulate

from paraservo_viz import AdaptiveGain, ControlLaw
from paraservo_viz.core.se3 import pose_error, pose_to_matrix
from paraservo_viz.sensors.perspective import PerspectiveCamera, PerspectiveLineSensor
from paraservo_viz.studies.batch import CONVERGED, DIVERGED, FLOWN_OFF, LOST, random_initial_poses, simulate_batch


@pytest.mark.parametrize("mode", ["current", "desired", "mean"])
def test_batch_is_bit_for_bit_the_single_simulator(paper, mode):
    sc = paper.replace(noise_px=0.0, control=ControlLaw(interaction=mode), max_steps=3000)
    rng = np.random.default_rng(1)
    poses, _, _ = random_initial_poses(sc.desired_pose, 6, 0.3, 0.5, rng)
    res = simulate_batch(sc, poses)
    assert_runs_are_simulate(res, sc, poses)
    assert (res.status == CONVERGED).sum() >= 3


def test_batch_perspective_bit_for_bit_and_loses_lines(paper):
    sensor = PerspectiveLineSensor(PerspectiveCamera(fov_deg=100.0))
    sc = paper.replace(noise_px=0.0, max_steps=1500)
    poses, _, _ = random_initial_poses(sc.desired_pose, 6, 0.2, 0.3, np.random.default_rng(2))
    res = simulate_batch(sc, poses, sensor)
    for i, tr in enumerate(assert_runs_are_simulate(res, sc, poses, sensor)):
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
    assert_runs_are_simulate(res, sc, poses, sensor)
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


def _noisy_single(sc, pose, seed, sensor=None):
    """The single noisy simulator stepped by hand: (final pose, steps, last |e|, stopped on a lost line)."""
    from paraservo_viz import Simulator
    from paraservo_viz.errors import DegenerateGeometryError
    from paraservo_viz.sim.monitor import DivergenceWatch, distance_scale, origin_distance

    sim = Simulator(sc.replace(initial_pose=pose, seed=int(seed)), sensor)
    watch = DivergenceWatch(distance_scale=distance_scale(sim.cMo, sim.cdMo))  # as simulate
    norm, lost = np.nan, False
    for _ in range(sc.max_steps):
        try:
            st = sim.step()
        except DegenerateGeometryError:
            lost = True
            break
        norm = st.error_norm
        if norm < sc.stop_tolerance or watch.update(norm, origin_distance(sim.cMo)) is not None:
            break
    return sim.pose, sim.k, norm, lost


@pytest.mark.parametrize("camera", ["omni", "perspective"])
def test_noisy_batch_is_the_single_noisy_simulator(paper, camera):
    """Noise at scale: each batched run draws from default_rng(its seed) as Simulator does."""
    from paraservo_viz.sensors import camera_sensor

    sensor = camera_sensor(camera, paper.camera, 100.0)
    sc = paper.replace(noise_px=1.0, max_steps=120, points_per_line=20)
    poses, _, _ = random_initial_poses(sc.desired_pose, 5, 0.2, 0.3, np.random.default_rng(7))
    seeds = np.array([3, 11, 2**40 + 5, 0, 9])
    res = simulate_batch(sc, poses, sensor, seeds=seeds)
    for i in range(len(poses)):
        pose, k, norm, lost = _noisy_single(sc, poses[i], seeds[i], sensor)
        assert res.steps[i] == k, i
        assert np.array_equal(res.final_pose[i], pose), i
        assert res.error_norm[i] == norm or (np.isnan(norm) and np.isnan(res.error_norm[i])), i
        assert (res.status[i] == LOST) == lost
    other = simulate_batch(sc, poses[::-1], sensor, seeds=seeds[::-1])  # order and batch make no difference
    assert np.array_equal(other.final_pose[::-1], res.final_pose)
    noise_free = simulate_batch(sc.replace(noise_px=0.0), poses, sensor)
    assert not np.array_equal(noise_free.final_pose, res.final_pose)


@pytest.mark.parametrize("mode", ["current", "desired", "mean"])
def test_fast_batch_step_keeps_the_bits_from_wide_starts(paper, mode, monkeypatch):
    """The batch's contiguous-layout step (studies/batch_step.py, from FAST_MIN running scenarios) is
    taken for the paper's case and matches the single simulator, also where runs drift far off and
    the law falls back to its second bound or the SVD."""
    from paraservo_viz.studies import batch_step
    from paraservo_viz.studies.batch import FAST_MIN

    calls = []
    law = batch_step.BatchStep.law
    monkeypatch.setattr(batch_step.BatchStep, "law", lambda self, e: calls.append(e[0].shape[1]) or law(self, e))
    sc = paper.replace(noise_px=0.0, control=ControlLaw(interaction=mode), max_steps=300)
    near, _, _ = random_initial_poses(sc.desired_pose, FAST_MIN, 0.1, 0.2, np.random.default_rng(10))
    wide, _, _ = random_initial_poses(sc.desired_pose, 8, 0.8, 1.5, np.random.default_rng(11))
    poses = np.concatenate([near, wide])
    res = simulate_batch(sc, poses)
    for i in range(len(poses)):  # stepped by hand: simulate() would also stop on divergence
        pose, k, norm, lost = _noisy_single(sc, poses[i], 0)
        assert res.steps[i] == k and np.array_equal(res.final_pose[i], pose) and res.error_norm[i] == norm, i
    assert len(calls) == 300 and min(calls) >= FAST_MIN
    assert res.translation_error.min() < 0.02 and res.translation_error.max() > 0.1  # closing in, and far off
    flown = np.count_nonzero(res.status == FLOWN_OFF)  # stopped in the fast step, as the single run
    diverged = np.count_nonzero(res.status == DIVERGED)
    assert flown + diverged == FAST_MIN + 8 - min(calls) and (flown > 0 or mode != "current")


def test_fast_batch_step_stops_runs_and_hands_over(paper, monkeypatch):
    """In the fast step's row layout, runs that lose a line at once (the camera on a line) stop
    unmoved, runs that converge at different steps stop with the single simulator's bits, and
    the last FAST_MIN - 1 runs finish on the composed path with the same bits."""
    from paraservo_viz.core.se3 import cross, matrix_to_pose
    from paraservo_viz.studies import batch_step
    from paraservo_viz.studies.batch import FAST_MIN

    calls = []
    law = batch_step.BatchStep.law
    monkeypatch.setattr(batch_step.BatchStep, "law", lambda self, e: calls.append(e[0].shape[1]) or law(self, e))
    sc = paper.replace(noise_px=0.0, stop_tolerance=1e-4, max_steps=3000)
    near, _, _ = random_initial_poses(sc.desired_pose, FAST_MIN + 10, 0.15, 0.3, np.random.default_rng(12))
    cdMo = pose_to_matrix(sc.desired_pose)
    on_line = []
    for i in (0, 1):  # the camera centre on line i (its closest point to the world origin): n = 0
        n, u = sc.lines.n[i], sc.lines.u[i]
        M = cdMo.copy()
        M[:3, 3] = -M[:3, :3] @ (cross(u, n) / (u @ u))
        on_line.append(matrix_to_pose(M))
    poses = np.concatenate([near[:5], on_line, near[5:]])
    res = simulate_batch(sc, poses)
    assert list(res.status[5:7]) == [LOST, LOST] and list(res.steps[5:7]) == [0, 0]
    assert np.allclose(res.final_pose[5:7], poses[5:7], atol=1e-12)
    runs = [i for i in range(len(poses)) if i not in (5, 6)]
    for i in runs:
        pose, k, norm, _ = _noisy_single(sc, poses[i], 0)
        assert res.status[i] == CONVERGED and res.steps[i] == k, i
        assert np.array_equal(res.final_pose[i], pose) and res.error_norm[i] == norm, i
    assert calls[0] == len(runs) and min(calls) == FAST_MIN  # the fast step, shrinking as runs stop
    assert len(calls) < res.steps.max() and len(set(res.steps[runs])) > 5  # then the composed path


@pytest.mark.parametrize("xi", [None, 0.3], ids=["paper", "xi0.3"])
def test_fast_batch_usability_is_the_sensors(paper, xi):
    """The fast step's usable-line test is the sensor's (dist, n_z/|n| and, for a field that does
    not reach the horizon, the arc against the band; skipped where the field sees every infinite
    line, as the single fast path does) at wide, lost and out-of-field poses; rows round-trip."""
    from paraservo_viz import Simulator, UnifiedCamera
    from paraservo_viz.core.se3 import cross
    from paraservo_viz.sensors import camera_sensor
    from paraservo_viz.studies.batch_step import BatchStep

    sc = paper.replace(noise_px=0.0) if xi is None else paper.replace(camera=UnifiedCamera(xi), noise_px=0.0)
    sensor = camera_sensor("omni", sc.camera)
    step = BatchStep.build(sc, sensor, Simulator(sc, sensor).fast_path)
    assert (step.fast.band is None) == (xi is None)
    poses, _, _ = random_initial_poses(sc.desired_pose, 400, 2.0, 3.0, np.random.default_rng(13))
    poses[:3] = [[0.0, 0.0, -1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, np.pi / 2, 0.0, 0.0]]
    cMo = pose_to_matrix(poses)
    for i in (0, 1):  # the camera centre on line i: n = 0
        n, u = sc.lines.n[i], sc.lines.u[i]
        cMo[3 + i, :3, 3] = -cMo[3 + i, :3, :3] @ (cross(u, n) / (u @ u))
    rows = BatchStep.rows(cMo)
    assert np.array_equal(BatchStep.matrices(rows), cMo)
    _, seen = step.lines(rows)
    n_c, u_c = sc.lines.in_camera(cMo)
    ok, _ = sensor.usable(n_c, u_c)
    assert np.array_equal(seen, ok.all(axis=-1))
    assert 2 <= np.count_nonzero(~seen) < len(seen) / 2


@pytest.mark.parametrize("mode", ["desired", "mean"])
def test_batch_stops_diverging_runs_as_simulate(paper, mode):
    """Wide starts where simulate() stops on |e| growing for 100 steps (its watch's first rule):
    the batch stops each of them as "diverging" at the same step, with the same pose; the others
    end as simulate's do."""
    sc = paper.replace(noise_px=0.0, control=ControlLaw(interaction=mode), max_steps=3000)
    poses, _, _ = random_initial_poses(sc.desired_pose, 60, 0.8, 1.5, np.random.default_rng(11))
    poses = poses[[1, 7, 8, 17, 0, 2]]
    res = simulate_batch(sc, poses)
    reasons = [tr.stop_reason for tr in assert_runs_are_simulate(res, sc, poses)]
    for i, reason in enumerate(reasons):
        assert (res.status[i] == DIVERGED) == reason.startswith("diverging (|e|"), (i, reason)
    assert np.count_nonzero(res.status == DIVERGED) >= 2, reasons
