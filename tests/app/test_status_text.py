"""The status texts of a live run (``app/images.py``): which step |e| was measured at, and a
pose error in a unit a person reads."""

from __future__ import annotations

import math

import pytest

from paraservo_viz import Scenario, Simulator
from paraservo_viz.app.images import length_text, status_line, status_markdown
from paraservo_viz.live.session import ServoSession


def test_the_status_names_the_step_its_error_was_measured_at():
    """After k steps the pose is step k's, the last measurement step k-1's (it moved the camera):
    the status says so, and its |e| is that measurement's (the single simulator's first |e|)."""
    sc = Scenario.paper().replace(noise_px=0.0)
    s = ServoSession(sc)
    s.step()
    st = s.state()
    first = Simulator(sc).step()
    assert st.k == 1 and st.last.k == 0
    text = status_markdown(st, s.pose_error())
    assert "step 1, t = 0.02 s" in text, text
    assert f"|e| = {first.error_norm:.3e} (step 0)" in text, text
    line = status_line(st)
    assert line.startswith(f"step 1   |e| = {first.error_norm:.3e} (step 0)   cond(L) = "), line


@pytest.mark.parametrize(
    "metres, text",
    [(0.57159, "571.59 mm"), (0.0, "0.00 mm"), (2.5, "2.500 m"), (34232.30878, "3.42e+04 m"), (math.inf, "inf m")],
)
def test_a_pose_error_is_in_mm_below_a_metre_and_in_m_above(metres, text):
    assert length_text(metres) == text


def test_a_stop_line_names_the_step_once_as_simulate_does():
    """The line gives simulate's reason and step (0-based, the step whose measurement stopped the
    run), the kind in bold once: not "converged at step 2407: converged ... at step 2406"."""
    from paraservo_viz import simulate
    from paraservo_viz.app.announce import stop_line

    sc = Scenario.paper().replace(noise_px=0.0)
    tr = simulate(sc)
    s = ServoSession(sc)
    while s.state().stop_reason is None:
        s.step()
    st = s.state()
    assert st.stop_reason == tr.stop_reason, (st.stop_reason, tr.stop_reason)
    line = stop_line(st)
    assert line == f"**converged**: |e| < 1e-09 at step {len(tr) - 1} - the servo paused there; Run continues", line
    assert line.count("converged") == 1 and line.count("at step") == 1


def test_a_name_is_shown_as_typed_in_markdown():
    """A preset named "desired L*" broke the bold around it: markdown's characters are escaped."""
    from paraservo_viz.app.announce import markdown_literal

    text = markdown_literal("paper, desired L* (mode_desired) `x` [y]")
    assert text == "paper, desired L\\* (mode\\_desired) \\`x\\` \\[y\\]"
    assert markdown_literal("paper") == "paper"


def test_many_warnings_of_one_kind_are_one_notification_and_a_short_status():
    """An arm's "joint velocities scaled by X" with a new X at each step was a new kind each time
    (524 kinds, 57 notifications in 40 s); a 1000-line scenario's warning per line was a
    notification per line and a status text of 51 warning lines."""
    import dataclasses

    from paraservo_viz.app.announce import Announcer

    scaled = [f"joint velocities scaled by {x:.3g} (shoulder_lift_joint at its limit 3.142 rad/s)" for x in (0.5, 0.24)]
    per_line = [f"line {i}: near the mirror's axis (|n_z| / |n| = 0.{i:03d})" for i in range(1, 1001)]
    notes: list[tuple[str, str, str]] = []
    announcer = Announcer(lambda *note: notes.append(note))
    s = ServoSession(Scenario.paper().replace(noise_px=0.0))
    s.step()
    st = s.state()
    for warnings in (scaled[:1], scaled[1:], per_line):
        announcer.announce(dataclasses.replace(st, warnings=tuple(warnings)))
    assert [n[1] for n in notes] == [scaled[0], per_line[0]], notes  # one per kind, whatever the figures
    text = status_markdown(dataclasses.replace(st, warnings=tuple(per_line)), s.pose_error())
    shown = [ln for ln in text.split("  \n") if ln.startswith("warning: ")]
    assert len(shown) == 3 and "... and 997 more warnings at this step" in text, text
    s.stop_loop()
