"""The live session (the app's servo) with an eye-in-hand arm: joints in its state, the camera at the
kinematics of q, an unreachable target pauses the run with the joint named (issue 15)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from paraservo_viz.live.session import ServoSession
from paraservo_viz.scenario.scenario_file import load_scenario

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "assets" / "robot_scenario.json"


def test_the_session_steps_the_arm_and_shows_its_joints():
    sc = load_scenario(EXAMPLE)
    s = ServoSession(sc)
    st = s.state()
    assert np.array_equal(st.q, sc.robot.q0) and st.arm_step is None
    for _ in range(5):
        s.step()
    st = s.state()
    assert st.k == 5 and not np.array_equal(st.q, sc.robot.q0)
    assert np.allclose(st.cMo, sc.robot.arm.camera_pose(st.q), atol=1e-15)
    assert st.arm_step is not None and st.arm_step.velocities.damping == 0.0
    tr = s.trajectory()
    assert tr.q.shape == (5, 6) and np.array_equal(tr.q[0], sc.robot.q0)
    q = st.q
    s.restart_from_current()
    st = s.state()
    assert st.k == 0 and np.array_equal(st.q, q) and s.trajectory().q.shape == (0, 6)
    s.reset()
    assert np.array_equal(s.state().q, sc.robot.q0)


def test_an_unreachable_target_pauses_the_session_with_the_joint_named(tmp_path):
    text = (ROOT / "assets" / "robots" / "ur5e.urdf").read_text()
    i = text.index('<joint name="elbow_joint"')
    j = text.index('lower="-3.141592653589793"', i)
    (tmp_path / "arm.urdf").write_text(text[:j] + 'lower="0.70"' + text[j + len('lower="-3.141592653589793"') :])
    d = json.loads(EXAMPLE.read_text())
    d["robot"]["urdf"] = "arm.urdf"
    (tmp_path / "s.json").write_text(json.dumps(d))
    s = ServoSession(load_scenario(tmp_path / "s.json"))
    s.run()
    with s._lock:  # step the loop's way, without waiting for real time
        for _ in range(1000):
            if not s.running:
                break
            s._step_locked()
    st = s.state()
    elbow = s.scenario.robot.arm.robot.names.joint("elbow_joint")  # a user's URDF: by its number in the file
    assert not st.running and st.message.startswith(f"paused: target unreachable: {elbow} at its lower limit")
    assert st.q[2] == 0.70


def test_a_free_camera_session_has_no_joints(paper):
    st = ServoSession(paper.replace(noise_px=0.0)).state()
    assert st.q is None and st.arm_step is None
