"""The unified camera's sphere features end to end: the run, its recording, the scenario key
``camera.feature_set``, and the batch bit for bit."""

from __future__ import annotations

import numpy as np
import pytest
from batch_oracle import assert_runs_are_simulate

from paraservo_viz import ControlLaw, Scenario, ScenarioError, Simulator, UnifiedCamera, make_sensor, simulate
from paraservo_viz.core.unified_features import sphere_features
from paraservo_viz.scenario.scenario_file import scenario_from_dict, scenario_from_json
from paraservo_viz.sensors import (
    NORMAL_RATIO_FEATURES,
    PARACATADIOPTRIC_FEATURES,
    RHO_THETA_FEATURES,
    SPHERE_FEATURES,
    PerspectiveCamera,
    PerspectiveLineSensor,
    UnifiedLineSensor,
)
from paraservo_viz.sim.recording import Recorder, default_capacity, row_bytes
from paraservo_viz.studies.batch import CONVERGED, random_initial_poses, simulate_batch


@pytest.fixture
def unified(paper) -> Scenario:
    return paper.replace(camera=UnifiedCamera(0.8), noise_px=0.0)


def _file(paper, camera: dict) -> dict:
    d = paper.to_dict()
    d["version"] = 2
    d["camera"] = camera
    d["noise"]["pixels"] = 0.0
    return d


def test_a_sphere_run_converges_from_the_papers_start_and_records_three_features_per_line(unified):
    sensor = UnifiedLineSensor(unified.camera, "sphere", name="omni")
    tr = simulate(unified, sensor=sensor)
    assert tr.stop_reason.startswith("converged") and tr.reached_desired()
    te, re = tr.final_pose_error
    assert te < 1e-6 and re < 1e-6
    N = len(unified.lines)
    assert tr.s.shape == tr.error.shape == (len(tr), 3 * N) and tr.s_star.shape == (3 * N,)
    assert tr.feature_units == SPHERE_FEATURES and tr.n_lines == N and tr.feature_kind is None
    # the recorded rows are h = n/|n| of the lines at each recorded pose, and e = s - s*
    from paraservo_viz.core.se3 import pose_to_matrix

    k = len(tr) // 2
    n_c, _ = unified.lines.in_camera(pose_to_matrix(tr.pose[k]))
    assert np.allclose(tr.s[k], sphere_features(n_c).ravel(), atol=1e-12)
    assert np.allclose(np.linalg.norm(tr.s.reshape(len(tr), N, 3), axis=-1), 1.0)
    assert np.allclose(tr.error, tr.s - tr.s_star, atol=1e-15)
    assert np.allclose(tr.error_norm, np.linalg.norm(tr.error, axis=1))
    n_d, _ = unified.lines.in_camera(pose_to_matrix(unified.desired_pose))
    assert np.allclose(tr.s_star, sphere_features(n_d).ravel())


def test_the_recorder_sizes_its_columns_from_the_sensor(unified, paper):
    sphere = UnifiedLineSensor(unified.camera, "sphere")
    rec = Recorder.for_scenario(unified, 8, sphere)
    assert rec.per_line == 3 and rec.features == SPHERE_FEATURES and rec.series("s").shape == (0, 9)
    assert Recorder.for_scenario(unified, 8).features == NORMAL_RATIO_FEATURES  # the scenario's own feature set
    assert Recorder.for_scenario(unified.replace(feature_set="sphere"), 8).features == SPHERE_FEATURES
    assert Recorder.for_scenario(paper, 8).features == PARACATADIOPTRIC_FEATURES.with_a_p(paper.camera.a_p)
    assert row_bytes(3) == 8 * (28 + 18) and row_bytes(3, per_line=3) == 8 * (28 + 27)
    held = sum(c.nbytes for c in rec._columns()) / rec.capacity
    assert held == row_bytes(3, per_line=3)
    assert default_capacity(1000, per_line=3) < default_capacity(1000)
    empty = rec.trajectory(unified.initial_pose, unified.desired_pose, "none")
    assert len(empty) == 0 and empty.s_star.shape == (9,) and empty.feature_units == SPHERE_FEATURES


def test_a_recording_spans_sensors_of_the_same_k_and_knows_each_rows(paper):
    """Units change (the app's camera switch): the rows stay, the features become "mixed" and each
    row keeps the index of its sensor; another k per line cannot be held (the caller starts anew)."""
    sim = Simulator(paper.replace(noise_px=0.0))
    rec = Recorder.for_scenario(sim.scenario, 16, sim.sensor)
    for _ in range(3):
        rec.append(sim.step(), sim.s_star)
    persp = PerspectiveLineSensor(PerspectiveCamera(fov_deg=120))
    sim.set_sensor(persp)
    assert rec.set_features(persp.feature_units, sim.k)
    for _ in range(2):
        rec.append(sim.step(), sim.s_star)
    tr = rec.trajectory(sim.pose, paper.desired_pose, "paused")
    assert tr.feature_units.parts == (PARACATADIOPTRIC_FEATURES.with_a_p(paper.camera.a_p), RHO_THETA_FEATURES)
    assert tr.feature_kind.tolist() == [0, 0, 0, 1, 1]
    assert rec.events == ["step 3: the features from here are " + RHO_THETA_FEATURES.definition]
    assert not rec.set_features(SPHERE_FEATURES, sim.k)  # 3 per line: not in these columns
    rec.clear()  # a reset: the current sensor's features only
    assert rec.features == RHO_THETA_FEATURES and rec.events == []


def test_the_scenario_key_is_parsed_saved_and_builds_the_sensor(paper):
    d = _file(paper, {"model": "unified", "xi": 0.8, "feature_set": "sphere"})
    sc = scenario_from_dict(d)
    assert sc.feature_set == "sphere" and isinstance(sc.camera, UnifiedCamera)
    sensor = make_sensor(sc)
    assert isinstance(sensor, UnifiedLineSensor) and sensor.feature_set == "sphere" and sensor.name == "omni"
    assert make_sensor(sc.replace(feature_source="image")).features_per_line == 3
    assert sc.to_dict()["camera"]["feature_set"] == "sphere"
    assert scenario_from_dict(sc.to_dict()).to_dict() == sc.to_dict()
    ratio = scenario_from_dict(_file(paper, {"model": "unified", "xi": 0.8}))
    assert ratio.feature_set == "normal_ratio" and "feature_set" not in ratio.to_dict()["camera"]
    explicit = _file(paper, {"model": "hyperbolic", "d": 0.1, "p": 0.025, "feature_set": "normal_ratio"})
    assert scenario_from_dict(explicit).feature_set == "normal_ratio"
    tr = simulate(sc, sensor=make_sensor(sc))
    assert tr.feature_units == SPHERE_FEATURES and tr.stop_reason.startswith("converged")
    assert paper.replace(camera=UnifiedCamera(0.8), feature_set="sphere").feature_set == "sphere"


@pytest.mark.parametrize(
    "version, camera, message",
    [
        (2, {"model": "unified", "xi": 0.8, "feature_set": "spheres"}, "must be one of normal_ratio, sphere, got"),
        (2, {"model": "unified", "xi": 0.8, "feature_set": 3}, "must be one of normal_ratio, sphere, got 3"),
        (2, {"model": "unified", "xi": 0.8, "feature_set": None}, "must be one of normal_ratio, sphere, got null"),
        (2, {"model": "unified", "xi": 0.8, "feature_set": ["sphere"]}, "must be one of normal_ratio, sphere"),
        (2, {"model": "paracatadioptric", "p": 0.025, "feature_set": "sphere"}, "needs a unified or hyperbolic"),
        (2, {"p": 0.025, "feature_set": "sphere"}, "needs a unified or hyperbolic camera"),
        (1, {"p": 0.025, "feature_set": "sphere"}, 'needs format version 2 ("version": 2)'),
    ],
)
def test_bad_feature_sets_are_refused_in_one_line_naming_the_key(paper, version, camera, message):
    d = _file(paper, camera)
    d["version"] = version
    with pytest.raises(ScenarioError) as err:
        scenario_from_json(__import__("json").dumps(d), source="f.json")
    text = str(err.value)
    assert text.startswith("f.json: camera.feature_set: ") and message in text and "\n" not in text
    with pytest.raises(ScenarioError, match="camera.feature_set: 'sphere' needs a unified"):
        paper.replace(feature_set="sphere")


def test_a_live_change_of_camera_model_keeps_the_feature_set_or_refuses(unified):
    sc = unified.replace(feature_set="sphere")
    sim = Simulator(sc, make_sensor(sc))
    sim.reconfigure(sc.replace(camera=UnifiedCamera(0.5)))  # another xi: still the sphere features
    assert sim.sensor.feature_set == "sphere" and sim.s_star.shape == (9,)
    with pytest.raises(ScenarioError, match="camera.feature_set"):
        sc.replace(camera=Scenario.paper().camera)  # the paper's camera has no sphere features


@pytest.mark.parametrize("mode", ["current", "desired", "mean"])
def test_the_batch_with_the_sphere_sensor_is_bit_for_bit_the_single_simulator(unified, mode):
    sc = unified.replace(control=ControlLaw(interaction=mode), max_steps=3000)
    sensor = UnifiedLineSensor(sc.camera, "sphere", name="omni")
    poses, _, _ = random_initial_poses(sc.desired_pose, 5, 0.3, 0.5, np.random.default_rng(4))
    res = simulate_batch(sc, poses, sensor)
    assert_runs_are_simulate(res, sc, poses, sensor)
    assert (res.status == CONVERGED).sum() >= 3
    # the scenario key gives the same runs as the explicit sensor
    keyed = sc.replace(feature_set="sphere")
    res_key = simulate_batch(keyed, poses, make_sensor(keyed))
    assert np.array_equal(res_key.final_pose, res.final_pose) and np.array_equal(res_key.steps, res.steps)


def test_a_sweep_of_a_sphere_scenario_runs_the_sphere_features(unified):
    """sweep / basin chunks build the omni sensor with the scenario's feature set: the same runs as
    the batch with the explicit sphere sensor (steps and final |e| bit for bit)."""
    from paraservo_viz.studies.sweep import SweepContext, SweepDesign, displaced_poses, run_chunk, sample_draws

    sc = unified.replace(feature_set="sphere")
    design = SweepDesign(samples=3, steps=1500)
    got = run_chunk(SweepContext(sc, design), (0, 0, 0, 3))
    draws = sample_draws(0, 0, 3)
    t = draws["dir_t"] * (draws["u_t"] * design.max_translation)[:, None]
    r = draws["dir_r"] * (draws["u_r"] * design.max_rotation)[:, None]
    ref = simulate_batch(
        sc.replace(max_steps=1500), displaced_poses(sc.desired_pose, t, r), UnifiedLineSensor(sc.camera, "sphere")
    )
    assert np.array_equal(got["steps"], ref.steps) and np.array_equal(got["final_error_norm"], ref.error_norm)
    assert got["success"].all()
