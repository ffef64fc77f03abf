"""The run monitor in the page: the gain/dt warning on the status line (lambda dt >= 2 and
1 < lambda dt < 2, also on a page opened late), a camera that flies off pausing the run with the
red notification (the server serving on), and the basin panel refusing an arm scenario in one
line (no job, the servo running on) before a basin map runs on the paper's scenario.

A gain of 120 1/s is reached the way a user can: the slider spans 0.05-5 1/s and its number box
refuses more, so a scenario file with ``"gain": 120`` is uploaded; the slider then widens to it
and the box accepts any gain up to 120.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

from pages import (
    counted_notifications,
    gui_image,
    notification_text,
    start_counting_notifications,
    status_warnings,
    type_number,
    upload_scenario,
)

from paraservo_viz.sim.monitor import control_warnings

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "assets" / "paper_scenario.json"
ROBOT = ROOT / "assets" / "robot_scenario.json"
GAIN = "gain lambda [1/s]"
UNSTABLE = "lambda dt = 2.4 (gain 120 1/s, dt 0.02 s) >= 2: the sampled loop cannot converge"
OVERSHOOT = "lambda dt = 1.5 (gain 75 1/s, dt 0.02 s) > 1: every step overshoots the target"
FLEW = re.compile(r"paused: diverging \(the camera flew ([-+.\de]+) m from the world origin, over ([-+.\de]+) m\)")
ARM_REFUSAL = "robot: batched runs (basin, sweep) move a free camera"
BASIN_IMAGE = "success rate vs initial displacement"


def paper_with_gain(gain: float) -> bytes:
    """assets/paper_scenario.json with another gain (dt stays 0.02 s)."""
    d = json.loads(PAPER.read_text())
    d["control"]["gain"] = gain
    d["name"] = f"paper_gain_{gain:g}"
    return json.dumps(d).encode()


def load_gain_120(ui) -> None:
    upload_scenario(ui, "paper_gain_120.json", paper_with_gain(120.0))
    ui.wait(lambda: ui.app.session.scenario.control.gain == 120.0, what="the gain-120 scenario to load")
    ui.wait(lambda: ui.row_inputs(GAIN).last.input_value() == "120", what="the gain box to show 120")


def warned(ui, text: str) -> bool:
    """The page's status line lists ``text`` as its first warning (the gain's comes first)."""
    w = status_warnings(ui)
    return bool(w) and w[0].startswith(f"warning: {text}")


def show_status(ui) -> None:
    """Scroll the status line (under the omni image) into view for a screenshot."""
    gui_image(ui, "omnidirectional image").scroll_into_view_if_needed()


def no_gain_warning(ui) -> bool:
    return bool(ui.status_text()) and "lambda dt" not in ui.status_text()


def test_the_gain_warning_is_on_the_status_line_while_the_gain_is_set(app, open_ui):
    ui = open_ui("gain_warning")
    assert app.session.scenario.dt == 0.02 and app.session.scenario.control.gain == 0.5
    ui.wait(lambda: ui.status_step() == 0, what="the page's status")
    assert no_gain_warning(ui), ui.status_text()

    load_gain_120(ui)
    ui.wait(lambda: warned(ui, UNSTABLE), what="the lambda dt >= 2 warning on the status line")
    # the whole warning, as the monitor words it, and the server's state lists it first
    want = control_warnings(app.session.scenario.control, app.session.scenario.dt)[0]
    assert status_warnings(ui)[0] == f"warning: {want}"
    assert app.session.state().warnings[0] == want
    assert ui.slider_thumb(GAIN).get_attribute("aria-valuemax") == "120"
    ui.notification("Warning", UNSTABLE).first.wait_for(state="visible")  # announced once, in yellow
    show_status(ui)
    ui.shot("monitor_01_gain_120_warning")

    late = open_ui("gain_warning_late")  # opened while the high gain is set
    late.wait(lambda: warned(late, UNSTABLE), what="the late page's status to show the warning")
    late.shot("monitor_02_gain_120_late_page")

    type_number(ui, GAIN, "75")  # 1 < lambda dt < 2: the other wording, on both pages
    ui.wait(lambda: app.session.scenario.control.gain == 75.0, what="gain 75")
    for page in (ui, late):
        page.wait(lambda p=page: warned(p, OVERSHOOT) and UNSTABLE not in p.status_text(), what="the > 1 warning")

    type_number(ui, GAIN, "0.5")
    ui.wait(lambda: app.session.scenario.control.gain == 0.5, what="gain 0.5")
    for page in (ui, late):
        page.wait(lambda p=page: no_gain_warning(p), what="the gain warning to be gone")
    assert not any("lambda dt" in w for w in app.session.state().warnings)
    assert app.last_error is None
    show_status(ui)
    ui.shot("monitor_03_gain_back_no_warning")


def test_a_camera_that_flies_off_pauses_the_run_and_the_server_serves_on(app, ui):
    start_counting_notifications(ui)
    load_gain_120(ui)
    ui.wait(lambda: warned(ui, UNSTABLE), what="the warning before the run")
    ui.wait(lambda: counted_notifications(ui, "Warning", UNSTABLE) == 1, what="the warning's notification")
    for _ in range(2):  # clicks at step 0 (each a new session state) are the same run: no new warning
        ui.button("Pause").click()
        ui.wait(lambda: ui.status_text().startswith("paused"), what="paused")
    ui.button("Run").click()
    ui.wait(lambda: app.session.state().message is not None, what="the run to pause itself")
    st = app.session.state()
    m = FLEW.fullmatch(st.message)
    assert m, st.message
    assert float(m[1]) > float(m[2]) >= 10.0
    assert not st.running and 0 < st.k <= 20 and st.recorded == st.k
    assert f"step {st.k}: {st.message}" in app.session.trajectory().events
    note = ui.notification("Servo paused", "diverging (the camera flew")
    try:
        note.first.wait_for(state="visible", timeout=5_000)
        assert notification_text(note.first) == st.message
        ui.wait(
            lambda: ui.status_text().startswith("paused") and st.stop_reason in ui.status_text(),
            what="the page's status to say paused and why",
        )
        ui.wait(lambda: ui.status_step() == st.k, what=f"the page at step {st.k}")
        assert warned(ui, UNSTABLE)  # the cause is still on the status line
    finally:
        ui.shot("monitor_04_flown_off_paused")
    # the gain's warning was announced once for this run, not at every state change before it
    assert counted_notifications(ui, "Warning", UNSTABLE) == 1
    assert counted_notifications(ui, "Servo paused") == 1

    # The server keeps serving: Reset (the recording asks first), then a sane gain converges.
    ui.button("Reset").click()
    ui.page.get_by_role("button", name="Reset and clear the recording", exact=True).click()
    ui.wait(lambda: app.session.state().recorded == 0, what="the reset")
    st = app.session.state()
    assert st.k == 0 and st.message is None
    ui.wait(lambda: ui.status_step() == 0 and "diverging" not in ui.status_text(), what="the page after the reset")
    # a new run: its warning is announced again (once)
    ui.wait(lambda: counted_notifications(ui, "Warning", UNSTABLE) == 2, what="the new run's warning")
    type_number(ui, GAIN, "0.5")
    ui.wait(lambda: app.session.scenario.control.gain == 0.5, what="gain 0.5")
    e0 = app.session.state().last.error_norm
    ui.button("Run").click()
    ui.wait(lambda: app.session.state().k >= 100, what="100 steps at gain 0.5")
    st = app.session.state()
    assert st.running and st.message is None and st.last.error_norm < 0.9 * e0
    ui.wait(lambda: ui.status_text().startswith("running") and no_gain_warning(ui), what="the page to show the run")
    ui.button("Pause").click()
    ui.wait(lambda: not app.session.state().running, what="pause")
    show_status(ui)
    ui.shot("monitor_05_after_reset_running")


def test_the_basin_panel_refuses_an_arm_then_maps_the_paper_scenario(app, ui):
    page = ui.page
    upload_scenario(ui, "robot_scenario.json", ROBOT.read_bytes())
    ui.wait(lambda: app.session.scenario.robot is not None, timeout=15, what="the robot scenario to load")
    ui.notification("Scenario loaded", "robot_scenario.json").first.wait_for(state="visible")
    ui.button("Run").click()
    ui.wait(lambda: app.session.state().k > 5, what="the arm's servo to run")

    ui.expand_folder("Convergence basin", "Run basin map")
    thumb = ui.slider_thumb("samples")
    thumb.focus()
    thumb.press("Home")
    ui.wait(lambda: app.basin.samples.value == 20, what="20 samples")
    ui.select("cameras", "omni")
    ui.wait(lambda: app.basin.cameras.value == "omni", what="omni only")
    before = app.basin.status.content
    ui.button("Run basin map").click()
    note = ui.notification("Refused", ARM_REFUSAL)
    note.first.wait_for(state="visible")
    body = notification_text(note.first)
    assert body.startswith(ARM_REFUSAL) and "\n" not in body and "Traceback" not in body, body
    assert app.last_error == body
    assert app.basin._future is None and not app.basin.busy  # no job
    assert app.basin.status.content == before and "in the background" not in page.inner_text("body")
    k = app.session.state().k
    ui.wait(lambda: app.session.state().k > k + 10, what="the servo to run on after the refusal")
    assert app.session.state().running and app.session.state().message is None
    ui.shot("monitor_06_basin_refuses_the_arm")

    upload_scenario(ui, "paper_scenario.json", PAPER.read_bytes())
    # the arm's run is recorded: loading another scenario asks first
    ui.page.get_by_role("button", name="Load and clear the recording", exact=True).click()
    ui.wait(lambda: app.session.scenario.robot is None, what="the paper scenario to load")
    ui.button("Run basin map").click()
    ui.wait(lambda: app.basin.busy or app.basin._future is not None, what="the basin job to start")
    # done() turns true just before the job's callback writes the result: wait for the result itself
    ui.wait(lambda: "in the background" not in app.basin.status.content, timeout=45, what="the basin result")
    want = app.basin.status.content
    assert re.fullmatch(r"success rate: omni / current \d+%", want), want
    ui.wait(lambda: want in page.inner_text("body"), what=f"the page to show {want!r}")
    chart = gui_image(ui, BASIN_IMAGE)
    chart.wait_for(state="visible")
    chart.scroll_into_view_if_needed()
    ui.shot("monitor_07_basin_map_paper")
