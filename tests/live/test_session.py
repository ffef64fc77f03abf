"""The live session without a browser: thread safety, commands, recording, failure handling."""

import threading
import time

import numpy as np
import pytest

from paraservo_viz import ControlLaw, DegenerateGeometryError, ScenarioError
from paraservo_viz.live.recording import Recorder
from paraservo_viz.live.session import ServoSession
from paraservo_viz.sim.simulator import Simulator


@pytest.fixture
def session(paper):
    s = ServoSession(paper.replace(noise_px=0.0))
    yield s
    s.stop_loop()


def test_step_and_reset(session):
    e0 = session.state().last.error_norm
    for _ in range(3):
        session.step()
    st = session.state()
    assert st.k == 3 and st.recorded == 3 and st.last.error_norm < e0
    session.reset()
    st = session.state()
    assert st.k == 0 and st.recorded == 0
    assert np.allclose(st.cMo, Simulator(session.scenario).cMo)


def test_a_step_after_a_pause_clears_its_message(session, monkeypatch):
    """A step that could not be taken pauses with its reason; once the cause is gone (here: the
    patched step), the next Step clears that line as Run does (it stayed on the status)."""
    real = Simulator.step

    def lost(self):
        raise DegenerateGeometryError("lost by the tracker (0 good sites < 10)", 1)

    monkeypatch.setattr(Simulator, "step", lost)
    assert session.step() is None
    assert "lost by the tracker" in (session.state().message or "")
    monkeypatch.setattr(Simulator, "step", real)
    assert session.step() is not None
    assert session.state().message is None and session.state().k == 1


def test_loop_runs_in_real_time_and_pauses(session):
    session.start_loop()
    session.set_speed(5.0)
    t0 = time.monotonic()
    session.run()
    deadline = t0 + 60.0  # a bound for a loaded machine: the loop must get there, not at a rate
    while session.state().k < 40 and time.monotonic() < deadline:
        time.sleep(0.01)
    session.pause()
    elapsed = time.monotonic() - t0
    k = session.state().k
    # x5 with dt = 0.02 s is 250 steps/s: the loop never runs ahead of real time (load only slows it)
    assert 40 <= k <= 250 * elapsed + 5, (k, elapsed)
    time.sleep(0.2)
    assert session.state().k == k  # paused means paused


def test_changes_keep_the_recording(session):
    for _ in range(10):
        session.step()
    session.update(control=ControlLaw(gain=2.0, interaction="mean"))
    session.update(desired_pose=np.array([0, 0, 1.2, 0, 0, 0.1]))
    session.update(noise_px=0.5)
    assert session.state().recorded == 10
    session.step()
    tr = session.trajectory()
    assert len(tr) == 11 and tr.gain[-1] == 2.0


def test_invalid_change_leaves_session_unchanged(session):
    for _ in range(5):
        session.step()
    before = session.state()
    with pytest.raises(ScenarioError):
        session.update(noise_px=-1.0)
    with pytest.raises(ScenarioError):
        session.update(desired_pose=np.array([0, 0, np.nan, 0, 0, 0]))
    with pytest.raises(DegenerateGeometryError):
        session.update(desired_pose=np.array([1.0, 0, 1, 0, 0, 0]))  # n_z = 0 for line 0 there
    after = session.state()
    assert after.recorded == before.recorded == 5
    assert np.array_equal(after.s_star, before.s_star)
    assert after.scenario is before.scenario


def test_degenerate_pose_pauses_with_reason(paper):
    s = ServoSession(paper.replace(noise_px=0.0, initial_pose=np.array([1.0, 0, 1, 0, 0, 0])))
    assert "mirror axis" in s.state().message
    assert s.step() is None
    st = s.state()
    assert not st.running and "mirror axis" in st.message


def test_divergence_pauses(paper):
    # a wrong-signed law: negate the features error via an absurd desired-but-valid pose is not
    # enough, so drive it with a negative effective gain by swapping L for -L
    # (saturation on: the simulator composes its layers, so the patched control_law is the one used)
    s = ServoSession(paper.replace(noise_px=0.0, control=ControlLaw(gain=1.0, max_linear_speed=100.0)))
    import paraservo_viz.sim.simulator as sim_mod

    assert s._sim.fast_path is None

    real = sim_mod.control_law

    def inverted(law, error, L, L_star):
        return real(law, -error, L, L_star)

    sim_mod.control_law = inverted
    try:
        for _ in range(400):
            if s.step() is None or s.state().message is not None:
                break
    finally:
        sim_mod.control_law = real
    assert s.state().message and "diverging" in s.state().message
    assert s.state().recorded > 100  # the recording up to there is kept
    assert len(s.trajectory()) == s.state().recorded


def test_concurrent_readers_and_writers(session):
    session.start_loop()
    session.set_speed(10.0)
    session.run()
    errors = []

    def hammer():
        try:
            for i in range(200):
                session.state()
                session.recent("error", 50)
                session.update(control=ControlLaw(gain=0.5 + 0.001 * i))
        except Exception as exc:  # pragma: no cover - the assertion reports it
            errors.append(exc)

    threads = [threading.Thread(target=hammer) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    session.pause()
    assert not errors
    st = session.state()
    assert st.message is None or st.stop_kind == "converged", st.message  # it may converge meanwhile
    tr = session.trajectory()
    assert np.all(np.diff(tr.t) > 0)


def test_recorder_cap_decimates_old_samples(paper):
    sim = Simulator(paper.replace(noise_px=0.0))
    rec = Recorder(3, capacity=100)
    for _ in range(350):
        rec.append(sim.step(), sim.s_star)
    assert len(rec) <= 100 and rec.decimated == 350 - len(rec)
    k = rec.series("k")
    assert np.all(np.diff(k) > 0) and k[0] == 0 and k[-1] == 349
    assert np.all(np.diff(k)[-40:] == 1)  # the newest samples are at full rate
    assert "dropped" in rec.notice
    tr = rec.trajectory(sim.pose, paper.desired_pose, "x")
    assert len(tr) == len(rec) and any("dropped" in e for e in tr.events)


def test_camera_positions_subsample_keeps_the_ends(paper):
    """The 3D trajectory reads at most max_points camera centres, spread over the whole run."""
    s = ServoSession(paper.replace(noise_px=0.0))
    for _ in range(500):
        s.step()
    full = s.camera_positions()
    part = s.camera_positions(50)
    assert full.shape == (500, 3) and part.shape == (50, 3)
    np.testing.assert_array_equal(part[0], full[0])
    np.testing.assert_array_equal(part[-1], full[-1])
    assert all(any(np.array_equal(p, q) for q in full) for p in part)  # real samples, not interpolated
    np.testing.assert_array_equal(s.camera_positions(1000), full)


def test_exploding_run_pauses_as_diverging(paper):
    """The session and simulate() share the divergence rule (paraservo_viz.sim.monitor): a run
    whose |e| jumps by orders of magnitude without growing steadily (lambda dt = 1000) pauses too."""
    from paraservo_viz import simulate

    sc = paper.replace(noise_px=0.0, dt=1.0, control=ControlLaw(gain=1000.0))
    s = ServoSession(sc)
    for _ in range(300):
        if s.step() is None or s.state().message is not None:
            break
    msg = s.state().message
    assert msg and msg.startswith("paused: diverging"), msg
    assert s.state().recorded == len(simulate(sc))


def test_gain_warning_shows_while_the_gain_is_unstable(paper):
    """The session's state carries the gain/dt warning (the app shows state.warnings) for as long as
    lambda dt >= 2 (here set by changing the gain on a running session), and not otherwise; a
    camera that flies off pauses the session."""
    s = ServoSession(paper.replace(noise_px=0.0))
    assert not any(w.startswith("lambda dt") for w in s.state().warnings)
    s.update(control=ControlLaw(gain=120.0))
    assert s.state().warnings[0].startswith("lambda dt = 2.4 (gain 120 1/s, dt 0.02 s) >= 2")
    for _ in range(200):
        if s.step() is None or s.state().message is not None:
            break
    assert s.state().message.startswith("paused: diverging (the camera flew"), s.state().message
    s.update(control=ControlLaw(gain=0.5))
    assert not any(w.startswith("lambda dt") for w in s.state().warnings)
