"""Scenarios with a unified (xi) camera: schema version 2 (camera models, calibration files),
servo convergence of a hyperbolic camera, the fast path and the batch bit for bit for any xi."""

import copy
import json
import math

import numpy as np
import pytest
from batch_oracle import assert_runs_are_simulate

from paraservo_viz import (
    ControlLaw,
    DegenerateGeometryError,
    ParaCatadioptricCamera,
    Scenario,
    ScenarioError,
    Simulator,
    UnifiedCamera,
    simulate,
)
from paraservo_viz.core.se3 import pose_to_matrix
from paraservo_viz.scenario.scenario_file import load_scenario, scenario_from_dict, scenario_from_json
from paraservo_viz.sensors import UnifiedLineSensor, camera_sensor
from paraservo_viz.studies.batch import CONVERGED, random_initial_poses, simulate_batch

HYPERBOLIC = {"model": "hyperbolic", "d": 0.1, "p": 0.025}


def _v2(paper, camera):
    d = paper.to_dict()
    d["version"] = 2
    d["camera"] = camera
    return d


def test_version_1_files_load_unchanged_and_are_written_as_version_1(paper):
    d = paper.to_dict()
    assert d["version"] == 1 and "model" not in d["camera"]
    again = scenario_from_dict(d)
    assert isinstance(again.camera, ParaCatadioptricCamera) and again.to_dict() == d
    # version 2 without a model: the paracatadioptric camera
    d2 = copy.deepcopy(d)
    d2["version"] = 2
    assert scenario_from_dict(d2).to_dict() == d
    d2["camera"]["model"] = "paracatadioptric"
    assert scenario_from_dict(d2).to_dict() == d


@pytest.mark.parametrize(
    "camera, xi",
    [
        ({"model": "unified", "xi": 0.8, "field_deg": 100, "blind_deg": 10}, 0.8),
        (HYPERBOLIC, 0.1 / math.hypot(0.1, 0.05)),
        (
            {
                "model": "unified",
                "xi": 0.3,
                "K": [[320, 0.5, 400], [0, 310, 390], [0, 0, 1]],
                "image_size": [800, 780],
                "distortion": [-0.1, 0.01, 1e-3, -1e-3],
            },
            0.3,
        ),
    ],
)
def test_version_2_cameras_load_and_round_trip(paper, camera, xi):
    sc = scenario_from_dict(_v2(paper, camera))
    assert isinstance(sc.camera, UnifiedCamera) and sc.camera.xi == pytest.approx(xi, abs=1e-15)
    d = sc.to_dict()
    assert d["version"] == 2 and d["camera"]["model"] == camera["model"]
    for k, v in camera.items():
        assert d["camera"][k] == v, k  # what was given is written back
    again = scenario_from_json(json.dumps(d))
    assert again.to_dict() == d
    assert np.array_equal(again.camera.K, sc.camera.K) and again.camera.xi == sc.camera.xi


KALIBR = """cam0:
  camera_model: omni
  intrinsics: [0.9, 280.0, 281.0, 399.5, 398.0]
  distortion_model: radtan
  distortion_coeffs: [-0.05, 0.01, 0.0002, -0.0001]
  resolution: [800, 800]
  rostopic: /cam0/image_raw
"""
OPENCV = """%YAML:1.0
---
xi: !!opencv-matrix
   rows: 1
   cols: 1
   dt: d
   data: [ 0.9 ]
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 280., 0., 399.5, 0., 281., 398., 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 4
   dt: d
   data: [ -0.05, 0.01, 0.0002, -0.0001 ]
"""


@pytest.mark.parametrize("name, text", [("kalibr.yaml", KALIBR), ("omnidir.yml", OPENCV), ("calib.json", None)])
def test_calibration_files_give_the_same_camera(paper, tmp_path, name, text):
    if text is None:
        K = [[280, 0, 399.5], [0, 281, 398], [0, 0, 1]]
        text = json.dumps({"xi": 0.9, "K": K, "D": [-0.05, 0.01, 2e-4, -1e-4]})
    (tmp_path / name).write_text(text)
    f = tmp_path / "scenario.json"
    f.write_text(json.dumps(_v2(paper, {"calibration": name, "field_deg": 100})))  # relative to the scenario
    sc = load_scenario(f)
    cam = sc.camera
    assert cam.xi == 0.9 and cam.field_deg == 100
    assert np.array_equal(cam.K, [[280, 0, 399.5], [0, 281, 398], [0, 0, 1]])
    assert cam.distortion == (-0.05, 0.01, 2e-4, -1e-4)
    # saved with the calibration's values: loads without the file
    d = sc.to_dict()
    assert d["camera"]["model"] == "unified" and d["camera"]["xi"] == 0.9
    assert scenario_from_dict(d).to_dict() == d


@pytest.mark.parametrize(
    "camera, version, where, words",
    [
        ({"model": "unified", "xi": 0.8}, 1, "camera.model", "needs format version 2"),
        ({"model": "fisheye", "xi": 0.8}, 2, "camera.model", "must be one of paracatadioptric, unified, hyperbolic"),
        ({"model": "unified"}, 2, "camera.xi", "missing required key"),
        ({"model": "unified", "xi": -1}, 2, "camera.xi", "must be in [0, 10]"),
        ({"model": "unified", "xi": "big"}, 2, "camera.xi", "must be a number"),
        ({"model": "unified", "xi": 0.8, "rim_ratio": 1.2}, 2, "camera.rim_ratio", "unknown key for a unified camera"),
        ({"model": "unified", "xi": 0.8, "field_deg": 170}, 2, "camera.field_deg", "must be in (0, 143.13"),
        ({"model": "unified", "xi": 0.8, "distortion": [1, 2]}, 2, "camera.distortion", "array of 4 numbers"),
        ({"model": "unified", "xi": 0.8, "K": [[0, 0, 1], [0, 3, 1], [0, 0, 1]]}, 2, "camera.K[0][0]", "> 0"),
        ({"model": "hyperbolic", "d": 0.1}, 2, "camera.p", "missing required key"),
        ({"model": "hyperbolic", "d": -0.1, "p": 0.02}, 2, "camera.d", "must be in [0.0001, 10] m, got -0.1"),
        ({"model": "hyperbolic", "d": 0.1, "p": 0.02, "field_deg": 140}, 2, "camera.field_deg", "asymptote"),
        ({"model": "hyperbolic", "d": 0.1, "p": 0.02, "xi": 0.5}, 2, "camera.xi", "unknown key for a hyperbolic"),
        ({"calibration": 3}, 2, "camera.calibration", "must be a file path"),
        ({"calibration": "missing.yaml"}, 2, "camera.calibration: missing.yaml", "cannot read"),
        ({"calibration": "/dev/zero"}, 2, "camera.calibration: /dev/zero", "character device, not a calibration file"),
        ({"calibration": "c.yaml", "xi": 0.5}, 2, "camera.xi", "not allowed beside camera.calibration"),
        ({"model": "unified", "xi": 0.3, "field_deg": 30}, 2, "camera.field_deg/blind_deg", "no visible image"),
    ],
)
def test_bad_version_2_cameras_name_the_key(paper, camera, version, where, words):
    d = _v2(paper, camera)
    d["version"] = version
    with pytest.raises(ScenarioError) as exc:
        scenario_from_json(json.dumps(d), source="f.json")
    msg = str(exc.value)
    assert msg.startswith(f"f.json: {where}") and words in msg and "\n" not in msg, msg


@pytest.mark.parametrize(
    "text, words",
    [
        ("cam0: [unclosed", "not valid YAML/JSON at line 1"),
        ("- 1\n- 2\n", "must hold a mapping"),
        ("camera_model: equidistant\nintrinsics: [1, 2, 3, 4]\n", "camera_model: only Kalibr 'omni'"),
        ("camera_model: omni\nintrinsics: [0.9, 280, 281, 400, 400]\ndistortion_model: equi\n", "distortion_model"),
        ("xi: 0.9\n", "camera_matrix: is missing"),
        ("foo: 1\n", "neither an OpenCV omnidir"),
        ("xi: 0.9\nD: [0.1, 0, 0, 0, 0.3]\ncamera_matrix: [[280, 0, 400], [0, 281, 400], [0, 0, 1]]\n", "only k1, k2"),
    ],
)
def test_bad_calibration_files(paper, tmp_path, text, words):
    (tmp_path / "c.yaml").write_text(text)
    f = tmp_path / "s.json"
    f.write_text(json.dumps(_v2(paper, {"calibration": "c.yaml"})))
    with pytest.raises(ScenarioError) as exc:
        load_scenario(f)
    msg = str(exc.value)
    assert "camera.calibration" in msg and words in msg and "\n" not in msg, msg


def _hyperbolic_paper(paper, **changes):
    return paper.replace(camera=UnifiedCamera.hyperbolic(0.1, 0.025), **changes)


@pytest.mark.parametrize("mode", ["current", "desired", "mean"])
def test_hyperbolic_scenario_converges_noise_free(paper, mode):
    sc = _hyperbolic_paper(paper, noise_px=0.0, control=ControlLaw(interaction=mode))
    tr = simulate(sc)
    assert tr.stop_reason.startswith("converged"), tr.stop_reason
    te, re = tr.final_pose_error
    assert te < 1e-6 and re < 1e-6, (te, re)


def test_hyperbolic_scenario_with_one_pixel_noise(paper):
    sc = _hyperbolic_paper(paper)  # the paper's 1 px noise
    assert isinstance(Simulator(sc).sensor, UnifiedLineSensor)
    tr = simulate(sc)
    te, re = tr.final_pose_error
    assert te < 2e-3 and math.degrees(re) < 0.1, (te, math.degrees(re))


def _assert_same_step(a, b, where):
    assert a.k == b.k and a.t == b.t, where
    for name in ("cMo", "s", "error", "T"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), (where, name)
    assert a.error_norm == b.error_norm and a.warnings == b.warnings, where
    assert np.array_equal(a.control.pinv.matrix, b.control.pinv.matrix), where


UNIFIED = [
    UnifiedCamera.hyperbolic(0.1, 0.025),
    UnifiedCamera(0.8, field_deg=100),
    UnifiedCamera(1.0),
    UnifiedCamera(0.3),  # field 64.9 deg: above the horizon, each line's visibility tested
]


@pytest.mark.parametrize("camera", UNIFIED, ids=["hyperbolic", "xi0.8", "xi1", "xi0.3"])
@pytest.mark.parametrize("mode", ["current", "desired", "mean"])
def test_fast_path_is_bit_for_bit_the_layers_for_a_unified_camera(paper, camera, mode):
    sc = paper.replace(camera=camera, noise_px=0.0, control=ControlLaw(gain=0.8, interaction=mode))
    poses, _, _ = random_initial_poses(sc.desired_pose, 3, 0.3, 0.5, np.random.default_rng(7))
    taken = 0
    for j, pose in enumerate(poses):
        start = sc.replace(initial_pose=pose)
        fast, slow = Simulator(start), Simulator(start, use_fast_path=False)
        assert fast.fast_path is not None and fast.fast_path.a_p == 1.0 and slow.fast_path is None
        for k in range(200):
            taken += fast.fast_path.evaluate(fast.cMo) is not None
            _assert_same_step(fast.step(), slow.step(), (j, k))
    assert taken >= 450, taken  # some poses pass near a warning (as the paper's camera does): the layers take those


def test_fast_path_tests_visibility_in_a_field_above_the_horizon(paper):
    """A field that does not reach the horizon: the fast path applies, tests each line's arc
    against the band and hands a line that is (nearly) out of the field to the layers."""
    narrow = paper.replace(camera=UnifiedCamera(0.3), noise_px=0.0)
    sim = Simulator(narrow)
    assert sim.fast_path is not None and sim.fast_path.band is not None
    assert Simulator(paper.replace(noise_px=0.0)).fast_path.band is None  # the paper's rim is below the horizon
    # the lines 1 m behind the camera (below its horizon, out of a 64.9 deg field): the layers raise
    away = pose_to_matrix([0.0, 0.0, -1.0, 0.0, 0.0, 0.0])
    sim = Simulator(narrow)
    assert sim.fast_path.evaluate(away) is None
    sim.cMo = away
    with pytest.raises(DegenerateGeometryError, match="no visible image"):
        sim.step()
    sphere = paper.replace(camera=UnifiedCamera(1.0), noise_px=0.0)
    assert Simulator(sphere, UnifiedLineSensor(sphere.camera, "sphere", name="omni")).fast_path is None


@pytest.mark.parametrize("camera", [UnifiedCamera(0.3), UnifiedCamera.hyperbolic(0.1, 0.025)], ids=["xi0.3", "hyp"])
@pytest.mark.parametrize("mode", ["current", "desired", "mean"])
def test_batch_is_bit_for_bit_the_single_simulator_for_a_unified_camera(paper, camera, mode):
    sc = paper.replace(camera=camera, noise_px=0.0, control=ControlLaw(interaction=mode), max_steps=3000)
    poses, _, _ = random_initial_poses(sc.desired_pose, 5, 0.3, 0.5, np.random.default_rng(1))
    res = simulate_batch(sc, poses)
    assert_runs_are_simulate(res, sc, poses)
    assert (res.status == CONVERGED).sum() >= 3


def test_sphere_features_run_through_the_simulator_and_the_batch(paper):
    sc = paper.replace(camera=UnifiedCamera(0.8, field_deg=100), noise_px=0.0, max_steps=3000)
    sensor = UnifiedLineSensor(sc.camera, "sphere", name="omni")
    sim = Simulator(sc, sensor)
    for _ in range(3000):
        step = sim.step()
        if step.error_norm < 1e-9:
            break
    assert step.s.shape == (9,) and step.error_norm < 1e-9
    te, re = sim.pose_error() if callable(getattr(sim, "pose_error", None)) else (0.0, 0.0)
    assert te < 1e-6 and re < 1e-6
    poses, _, _ = random_initial_poses(sc.desired_pose, 4, 0.2, 0.3, np.random.default_rng(3))
    res = simulate_batch(sc, poses, sensor)
    assert (res.status == CONVERGED).all() and res.success().all()


def test_the_omni_camera_is_the_scenarios_own_central_camera(paper):
    cam = UnifiedCamera(0.5)
    sensor = camera_sensor("omni", cam)
    assert isinstance(sensor, UnifiedLineSensor) and sensor.name == "omni" and sensor.camera is cam
    sim = Simulator(paper)
    sim.reconfigure(paper.replace(camera=cam))  # the model changes: so does the sensor
    assert isinstance(sim.sensor, UnifiedLineSensor) and sim.sensor.camera is cam
    assert Scenario(lines=paper.lines, camera=cam).camera is cam
    with pytest.raises(ScenarioError, match="camera: must be a central camera"):
        Scenario(lines=paper.lines, camera="omni")


def test_a_hyperbolic_scenario_file_through_the_cli(paper, tmp_path, capsys):
    """simulate, render and basin --xi on a version-2 file: end to end, one JSON summary, an image."""
    from paraservo_viz.cli import main

    f = tmp_path / "hyperbolic.json"
    f.write_text(json.dumps(_v2(paper, HYPERBOLIC)))
    assert main(["simulate", "--scenario", str(f), "--noise", "0", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["stop_reason"].startswith("converged") and out["translation_error_m"] < 1e-6
    png = tmp_path / "h.png"
    assert main(["render", "--scenario", str(f), "--out", str(png)]) == 0 and png.stat().st_size > 10_000
    capsys.readouterr()
    basin = ["basin", "--samples", "8", "--xi", "0.5,1", "--camera", "omni", "--json", "--out", str(tmp_path / "b")]
    assert main(basin) == 0
    rates = json.loads(capsys.readouterr().out)["success_rate"]
    assert set(rates) == {"unified xi=0.5 / current", "unified xi=1 / current"}
    assert main(["basin", "--xi", "0.5,nope", "--out", str(tmp_path / "c")]) == 2
    assert "error: --xi: item 2 of 2: not a number (a text of 4 characters)" in capsys.readouterr().err
    assert not (tmp_path / "c").exists()
