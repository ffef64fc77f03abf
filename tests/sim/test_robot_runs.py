"""Eye-in-hand runs (issue 15): the scenario's "robot" key, the simulator stepping the arm's joints,
the recorded camera pose equal to the forward kinematics of q, limits, unreachable targets, exports
with q and qdot, and the CLI on a robot scenario."""

from __future__ import annotations

import copy
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from paraservo_viz import Scenario, ScenarioError, Simulator, Trajectory, simulate
from paraservo_viz.core.se3 import inverse, matrix_to_pose, pose_to_matrix
from paraservo_viz.errors import ParaservoError
from paraservo_viz.export import csv_columns, read_table, sidecar_path, write_trajectory
from paraservo_viz.robot import forward_kinematics
from paraservo_viz.scenario.scenario_file import load_scenario, save_scenario, scenario_from_dict
from paraservo_viz.sim.recording import Recorder

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "assets" / "robot_scenario.json"
UR5E = ROOT / "assets" / "robots" / "ur5e.urdf"


def example_dict() -> dict:
    return json.loads(EXAMPLE.read_text())


@pytest.fixture(scope="module")
def example() -> Scenario:
    return load_scenario(EXAMPLE)


@pytest.fixture(scope="module")
def example_run(example):
    return simulate(example)


def narrowed_ur5e(folder: Path, lower_elbow: float) -> Path:
    """A copy of the built-in UR5e whose elbow cannot go below ``lower_elbow`` [rad]."""
    text = UR5E.read_text()
    i = text.index('<joint name="elbow_joint"')
    old = 'lower="-3.141592653589793"'
    j = text.index(old, i)
    path = folder / "arm.urdf"
    path.write_text(text[:j] + f'lower="{lower_elbow}"' + text[j + len(old) :])
    return path


def test_robot_scenario_loads_and_saves_as_version_2(example, tmp_path):
    arm = example.robot.arm
    wMb, eMc = pose_to_matrix(example.robot.base_pose), pose_to_matrix(example.robot.eMc)
    cMo = inverse(wMb @ forward_kinematics(arm.chain, example.robot.q0) @ eMc)  # (wMb bMe(q0) eMc)^-1
    assert np.allclose(example.initial_pose, matrix_to_pose(cMo), atol=1e-12)
    d = example.to_dict()
    assert d["version"] == 2 and "initial_pose" not in d
    assert d["robot"] == {**example_dict()["robot"], "limits": True}
    save_scenario(example, tmp_path / "again.json")
    back = load_scenario(tmp_path / "again.json")
    assert back.to_dict() == d and np.array_equal(back.initial_pose, example.initial_pose)


def test_files_without_robot_are_unchanged(paper):
    d = paper.to_dict()
    assert d["version"] == 1 and "robot" not in d and "initial_pose" in d
    tr = simulate(paper.replace(noise_px=0.0), steps=5)
    assert tr.q is None and tr.array_names == Trajectory.ARRAYS
    assert csv_columns(3)[13] == "s1_x"


def test_a_relative_urdf_path_is_taken_from_the_scenario_folder(tmp_path, monkeypatch):
    narrowed_ur5e(tmp_path, -3.0)
    d = example_dict()
    d["robot"]["urdf"] = "arm.urdf"
    (tmp_path / "s.json").write_text(json.dumps(d))
    monkeypatch.chdir(ROOT)  # not the scenario's folder
    sc = load_scenario(tmp_path / "s.json")
    assert sc.robot.arm.robot.path == tmp_path / "arm.urdf"
    assert sc.robot.to_dict()["urdf"] == str((tmp_path / "arm.urdf").resolve())


BAD_ROBOT = [
    (("initial_pose",), [0, 0, 1, 0, 0, 0], "initial_pose", "not allowed"),
    (("version",), 1, "version", "format version 2"),
    (("robot", "q0"), [0.1, 0.2], "robot.q0", "has 2 values"),
    (("robot", "q0", 2), 3.5, "robot.q0[2]", "elbow_joint's upper limit"),
    (("robot", "q0", 1), "x", "robot.q0[1]", "must be a number"),
    (("robot", "q0"), "fast", "robot.q0", "must be a list"),
    (("robot", "urdf"), "no_such_robot", "robot.urdf", "a string of 13 characters: neither a built-in robot"),
    (("robot", "urdf"), "sk-live-SECRET", "robot.urdf", "a string of 14 characters: neither a built-in robot"),
    (("robot", "urdf"), "", "robot.urdf", "got a string of 0 characters"),  # not the scenario's folder
    (("robot", "urdf"), " ", "robot.urdf", "got a string of 1 character"),
    (("robot", "urdf"), 7, "robot.urdf", "must be a built-in robot name"),
    (("robot", "end_effector"), "hand", "robot.end_effector", "a string of 4 characters is not a link of ur5e.urdf"),
    (("robot", "eMc"), [0, 0, 0.1, 0, 0], "robot.eMc", "6 numbers"),
    (("robot", "base_pose"), [0, 0, 0, 4, 0, 0], "robot.base_pose", "exceeds pi"),
    (("robot", "base_pose"), [1e3, 0, 0, 0, 0, 0], "robot.base_pose", "over 100 m"),
    (("robot", "limits"), "yes", "robot.limits", "true or false"),
    (("robot", "speed"), 1, "robot.speed", "unknown key"),
    (("robot",), [1, 2], "robot", "must be a JSON object"),
]


def set_key(d: dict, path: tuple, value) -> dict:
    d = copy.deepcopy(d)
    target = d
    for k in path[:-1]:
        target = target[k]
    target[path[-1]] = value
    return d


@pytest.mark.parametrize("path, value, where, words", BAD_ROBOT, ids=[".".join(map(str, c[0])) for c in BAD_ROBOT])
def test_bad_robot_keys_are_refused_with_the_key(path, value, where, words):
    with pytest.raises(ScenarioError) as exc:
        scenario_from_dict(set_key(example_dict(), path, value))
    assert exc.value.where == where and words in exc.value.why, str(exc.value)


def test_bad_robot_key_through_the_cli(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(set_key(example_dict(), ("robot", "q0", 2), 3.5)))
    r = subprocess.run(
        [sys.executable, "-m", "paraservo_viz", "simulate", "--scenario", str(bad)], capture_output=True, text=True
    )
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.strip().splitlines()[-1].startswith(f"error: {bad}: robot.q0[2]: 3.5 is beyond elbow_joint")


def test_the_example_converges_and_every_recorded_pose_is_the_kinematics_of_q(example, example_run):
    tr, robot = example_run, example.robot
    assert tr.summary()["stop_reason"].startswith("converged") and tr.reached_desired()
    assert tr.q.shape == tr.qdot.shape == (len(tr), 6) and np.array_equal(tr.q[0], robot.q0)
    wMb, eMc = pose_to_matrix(robot.base_pose), pose_to_matrix(robot.eMc)
    bMe = forward_kinematics(robot.arm.chain, tr.q)  # (K, 4, 4), an independent batched pass
    expected = matrix_to_pose(inverse(wMb @ bMe @ eMc))
    assert np.max(np.abs(tr.pose - expected)) < 1e-12
    # q integrates qdot exactly: q[k+1] = q[k] + qdot[k] dt
    assert np.max(np.abs(tr.q[1:] - (tr.q[:-1] + tr.qdot[:-1] * example.dt))) < 1e-15
    arm = robot.arm
    assert np.all(tr.q >= arm.lower) and np.all(tr.q <= arm.upper)
    assert np.all(np.abs(tr.qdot) <= arm.max_velocity * (1 + 1e-12))


def test_limits_are_never_exceeded_and_an_unreachable_target_names_the_joint(tmp_path):
    narrowed_ur5e(tmp_path, 0.70)  # the example's elbow goes from 0.9026 down to 0.66
    d = example_dict()
    d["robot"]["urdf"] = "arm.urdf"
    (tmp_path / "s.json").write_text(json.dumps(d))
    sc = load_scenario(tmp_path / "s.json")
    tr = simulate(sc)
    reason = tr.summary()["stop_reason"]
    elbow = sc.robot.arm.robot.names.joint("elbow_joint")  # a user's URDF: its joints by number
    assert elbow.startswith("<joint> ")
    assert reason.startswith(f"target unreachable: {elbow} at its lower limit 0.7"), reason
    assert tr.q[:, 2].min() == 0.70 and len(tr) < 1000
    assert any(f"{elbow} stopped at its lower limit" in e for e in tr.events)


def test_a_singular_configuration_warns_and_stops_as_unreachable(example):
    """The base 5 cm nearer: the target pose stretches the elbow straight (elbow_joint -> 0), a
    singularity of the UR5e: damped least squares with a warning, then the run stops."""
    sc = example.replace(robot=example.robot.replace(base_pose=np.array([0.45, -0.2, -0.2, np.pi, 0, 0])))
    tr = simulate(sc)
    assert any("near a singularity: sigma_min(J_c) = " in e and "lambda = " in e for e in tr.events)
    assert tr.summary()["stop_reason"].startswith("target unreachable: near a singularity")


def test_without_limits_the_arm_passes_them(tmp_path):
    narrowed_ur5e(tmp_path, 0.70)
    d = example_dict()
    d["robot"].update(urdf="arm.urdf", limits=False)
    (tmp_path / "s.json").write_text(json.dumps(d))
    tr = simulate(load_scenario(tmp_path / "s.json"))
    assert tr.summary()["stop_reason"].startswith("converged") and tr.q[:, 2].min() < 0.69


@pytest.mark.parametrize("fmt", ["csv", "json", "npz"])
def test_exports_hold_q_and_qdot_bit_for_bit(example, tmp_path, fmt):
    tr = simulate(example, steps=40)
    path = tmp_path / f"run.{fmt}"
    write_trajectory(tr, path, example)
    table = read_table(path)
    names = [f"q{i}" for i in range(1, 7)] + [f"qdot{i}" for i in range(1, 7)]
    assert list(table)[13:25] == names
    assert np.array_equal(np.column_stack([table[n] for n in names]), np.column_stack([tr.q, tr.qdot]))
    assert np.array_equal(table["e3_y"], tr.error[:, 5]) and np.array_equal(table["vx"], tr.twist[:, 0])
    meta = (
        json.loads(sidecar_path(path).read_text())
        if fmt == "csv"
        else json.loads(path.read_text())
        if fmt == "json"
        else json.loads(str(np.load(path)["metadata"]))
    )
    assert meta["units"]["q3"] == "rad" and meta["units"]["qdot3"] == "rad/s" and meta["joints"][2] == "elbow_joint"
    assert meta["scenario"]["robot"]["urdf"] == "ur5e"
    if fmt == "npz":
        with np.load(path) as z:
            assert z["q"].shape == z["qdot"].shape == (40, 6)


def test_the_recording_keeps_q_aligned_when_thinned(example):
    sim = Simulator(example)
    rec = Recorder.for_scenario(example, capacity=16)
    for _ in range(40):
        rec.append(sim.step(), sim.s_star)
    tr = rec.trajectory(sim.pose, example.desired_pose, "test")
    assert rec.decimated > 0 and len(tr) <= 16
    assert np.max(np.abs(tr.pose - matrix_to_pose(example.robot.arm.camera_pose(tr.q)))) < 1e-12


def test_the_simulator_resets_to_joints_and_refuses_a_pose(example):
    sim = Simulator(example)
    for _ in range(3):
        sim.step()
    q = sim.q.copy()
    sim.reset(q=q)
    assert sim.k == 0 and np.array_equal(sim.q, q)
    with pytest.raises(ParaservoError, match="joint values q, not to a pose"):
        sim.reset(pose=example.desired_pose)
    sim.reconfigure(example.replace(control=example.control.__class__(gain=1.0)))
    assert np.array_equal(sim.q, q)  # a new gain keeps the joints


def test_simulate_and_render_take_a_robot_scenario(tmp_path):
    run = [sys.executable, "-m", "paraservo_viz"]
    out = tmp_path / "run.csv"
    r = subprocess.run([*run, "simulate", "--scenario", str(EXAMPLE), "--json", "--out", str(out)], capture_output=True)
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    assert summary["stop_reason"].startswith("converged") and summary["steps"] == 2463
    assert read_table(out)["q6"].shape == (2463,)
    png = tmp_path / "q0.png"
    r = subprocess.run([*run, "render", "--scenario", str(EXAMPLE), "--out", str(png)], capture_output=True)
    assert r.returncode == 0 and png.stat().st_size > 1000, r.stderr


def test_batched_runs_refuse_an_arm(example):
    """The batch moves a free camera: a scenario with an arm is refused by simulate_batch, the sweep
    engine (so basin and the app's panel) with one line naming the robot key, before any run."""
    from paraservo_viz.studies.batch import simulate_batch
    from paraservo_viz.studies.sweep import SweepDesign, run_sweep

    with pytest.raises(ScenarioError, match=r"robot: batched runs \(basin, sweep\) move a free camera"):
        simulate_batch(example, example.initial_pose[None])
    with pytest.raises(ScenarioError, match="run it with simulate"):
        run_sweep(example, SweepDesign(samples=4, steps=5))
    free = example.replace(robot=None)
    assert simulate_batch(free, free.initial_pose[None], steps=3).steps[0] == 3
