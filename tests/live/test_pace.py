"""The achieved speed of a live run (live/pace.py) and the status line that says a run is behind."""

import dataclasses
import time

import pytest

from paraservo_viz.app.images import status_markdown
from paraservo_viz.live.pace import BEHIND_FRACTION, PACE_WINDOW_S, PaceMeter
from paraservo_viz.live.session import ServoSession, SessionState
from paraservo_viz.sim.simulator import Simulator


def test_the_achieved_speed_is_servo_time_over_wall_time_after_a_second():
    m = PaceMeter()
    for i in range(11):  # 0.1 s of wall time per sample, 0.05 s of servo time: x0.5
        m.add(100.0 + 0.1 * i, 0.05 * i)
        if i < 10:
            assert m.achieved() is None  # less than PACE_MIN_S of wall time
    assert m.achieved() == pytest.approx(0.5)
    m.add(101.1, 0.0)  # servo time back to 0 (a reset while running): starts over
    assert m.achieved() is None
    m.clear()
    assert m.achieved() is None


def test_the_meter_keeps_the_last_window_and_bounded_samples():
    m = PaceMeter()
    wall = 0.0
    for i in range(200_000):  # 20 s at a sample every 0.1 ms: x1 first, then x0.25 for the last 5 s
        wall = i * 1e-4
        m.add(wall, wall if wall < 15.0 else 15.0 + 0.25 * (wall - 15.0))
    assert m.achieved() == pytest.approx(0.25, rel=1e-3)  # only the last PACE_WINDOW_S count
    assert len(m) <= 1.2 * PACE_WINDOW_S / 1e-3  # about one sample per millisecond


def measured_run(session: ServoSession, speed: float) -> SessionState:
    """Run ``session`` at ``speed`` until it has an achieved speed (a bound, not a rate: 60 s)."""
    session.set_speed(speed)
    session.run()
    t0 = time.monotonic()
    while session.state().achieved_speed is None:
        assert time.monotonic() - t0 < 60, "no achieved speed after 60 s of running"
        time.sleep(0.05)
    return session.state()


def test_a_run_whose_steps_cost_more_than_dt_over_speed_is_behind(paper, monkeypatch):
    step = Simulator.step

    def slow_step(self, *args, **kw):
        time.sleep(0.01)  # 10 ms per step: at x10 (2 ms per step asked) at most x2 is reachable
        return step(self, *args, **kw)

    monkeypatch.setattr(Simulator, "step", slow_step)
    s = ServoSession(paper.replace(noise_px=0.0))
    s.start_loop()
    try:
        st = measured_run(s, 10.0)
        assert 0 < st.achieved_speed <= 2.0 + 1e-9, st.achieved_speed  # load can only lower it
        text = status_markdown(st, s.pose_error())
        assert "behind real time: x" in text and "of x10" in text, text
        s.pause()
        assert s.state().achieved_speed is None
    finally:
        s.stop_loop()


def test_a_run_never_goes_faster_than_asked(paper):
    s = ServoSession(paper.replace(noise_px=0.0))
    s.start_loop()
    try:
        assert measured_run(s, 0.5).achieved_speed <= 0.5 * 1.1
    finally:
        s.stop_loop()


def test_the_status_says_behind_only_for_a_running_run_below_the_fraction(paper):
    s = ServoSession(paper)
    st = dataclasses.replace(s.state(), running=True, speed=1.0)
    pose_error = s.pose_error()
    first = status_markdown(st, pose_error).split("  \n")[0]
    for achieved, running, shown in [
        (0.3, True, True),
        (BEHIND_FRACTION * 0.99, True, True),
        (BEHIND_FRACTION * 1.01, True, False),
        (None, True, False),
        (0.3, False, False),
    ]:
        text = status_markdown(dataclasses.replace(st, achieved_speed=achieved, running=running), pose_error)
        lines = text.split("  \n")
        assert ("behind real time: x" in text) == shown, (achieved, running, text)
        if shown:
            assert lines[0] == first and lines[1].startswith(f"behind real time: x{achieved:.2g} of x1 ")
