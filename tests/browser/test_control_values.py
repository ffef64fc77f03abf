"""What a page shows when a value is typed (issue 20 item 4; the server side is issue 19's):
a refused value gets one notification and the box shows the value in force again; a number box
takes exponent notation; typing a target key by key does not stack warnings; a page connected
late shows the values in force, also after raw websocket values were refused."""

from __future__ import annotations

import pytest
from pages import counted_notifications, send_raw, start_counting_notifications

#: one page for the module's tests (conftest ``ui``): they check the server's answers to its controls
SHARED_PAGE = True


def refused_once(ui, text: str) -> None:
    """Exactly one "Refused" notification containing ``text`` has been shown (counting started)."""
    ui.notification("Refused", text).first.wait_for(state="visible")
    ui.rendered()
    assert counted_notifications(ui, "Refused", text) == 1, ui.page.evaluate("() => window.__noteTexts")


@pytest.mark.parametrize(
    ("label", "typed", "why", "in_force"),
    [
        ("speed (x real time)", "19", "speed: must be in [0.1, 10] x, got 19", "1"),
        ("perspective fov [deg]", "500", "perspective fov: must be in [40, 170] deg, got 500", "100"),
        ("noise [px]", "1e9", "noise: must be in [0, 5] px, got 19", "1"),  # the box drops the "e"
    ],
)
def test_a_refused_number_shows_one_notification_and_the_value_in_force(app, ui, label, typed, why, in_force):
    before, sensor = app.session.state(), app.session.sensor
    start_counting_notifications(ui)
    box = ui.row_inputs(label).last
    box.fill(typed)
    refused_once(ui, why)
    ui.wait(lambda: box.input_value() == in_force, what=f"the box to show {in_force} again")
    box.press("Enter")
    ui.page.mouse.click(5, 5)  # blur: nothing else is sent (viser's box would clamp and send)
    ui.rendered()
    assert box.input_value() == in_force
    st = app.session.state()
    assert st.scenario is before.scenario and st.speed == before.speed and app.session.sensor is sensor
    assert counted_notifications(ui, "Refused") == 1


def test_a_number_box_takes_exponent_notation_and_refuses_text_once(app, ui):
    start_counting_notifications(ui)
    box = ui.row_inputs("max |v| [m/s] (0-10; 0 = off)").last
    box.fill("")
    box.press_sequentially("1e-1", delay=80)  # "1", "1e", "1e-", "1e-1": one key at a time
    ui.wait(lambda: app.session.scenario.control.max_linear_speed == pytest.approx(0.1), what="max |v| = 0.1")
    ui.page.wait_for_timeout(1200)  # the typing stopped: 0.1 is the value in force (not the one before "1e-1")
    box.fill("abc")
    refused_once(ui, "max |v|: must be a number in [0, 10] m/s, got a string of 3 characters")
    ui.wait(lambda: box.input_value() == "0.1", what="the box to show 0.1 again")
    assert app.session.scenario.control.max_linear_speed == pytest.approx(0.1)
    assert counted_notifications(ui, "Refused") == 1
    ui.shot("control_values_text_refused")


def test_a_slider_box_typed_key_by_key_takes_the_value_typed(app, ui):
    """As a user types: the first key of "0.2" (gain in [0.05, 5]) or of "60" (fov in [40, 170]) is
    out of range; it is neither refused nor put back in the box while the typing goes on (the old
    value once merged with the next keys: "0.25", "0100"). A refused value typed over a usable one
    ("1" then "15" in max |v|) leaves the value before the typing, in the box and the session."""
    start_counting_notifications(ui)
    for label, typed, value in (("gain lambda [1/s]", "0.2", 0.2), ("perspective fov [deg]", "60", 60.0)):
        box = ui.row_inputs(label).last
        box.click()
        box.press("Control+a")
        box.press_sequentially(typed, delay=120)  # one key at a time, as a person types
        handle = app.gain if label.startswith("gain") else app.fov
        ui.wait(lambda h=handle, v=value: h.value == pytest.approx(v), what=f"{label} = {typed}")
        ui.page.wait_for_timeout(1200)  # past the typing pause (1 s): nothing is put back, nothing refused
        assert box.input_value() == typed and handle.value == pytest.approx(value)
    assert app.session.scenario.control.gain == pytest.approx(0.2)
    assert counted_notifications(ui, "Refused") == 0, ui.page.evaluate("() => window.__noteTexts")
    before, shown = app.session.scenario.control.max_linear_speed, app.vmax.value
    box = ui.row_inputs("max |v| [m/s] (0-10; 0 = off)").last
    box.click()
    box.press("Control+a")
    box.press_sequentially("15", delay=120)
    refused_once(ui, "max |v|: must be in [0, 10] m/s, got 15")
    ui.wait(lambda: box.input_value() == shown, what=f"the box to show {shown} again")
    assert app.session.scenario.control.max_linear_speed == before and app.vmax.value == shown


def test_typing_a_target_key_by_key_gives_at_most_one_warning_per_kind(app, ui):
    """Typing -1.5 in t* x moves the target through -1 and -1.5: the cond(L) warning (a new
    value each time) is notified once, not once per value."""
    start_counting_notifications(ui)
    box = ui.row_inputs("t* [m]").nth(0)
    box.fill("")
    box.press_sequentially("-1.25", delay=80)
    ui.wait(lambda: app.session.scenario.desired_pose[0] == pytest.approx(-1.25), what="t* x = -1.25")
    ui.rendered()
    texts = ui.page.evaluate("() => window.__noteTexts")
    warnings = [t for t in texts if t.startswith("Warning")]
    kinds = [t.split("=")[0] for t in warnings]
    assert len(kinds) == len(set(kinds)), warnings


def test_a_page_connected_late_shows_the_values_in_force(app, open_ui):
    """Values set by one page, and raw values refused on the server, are what a later page shows."""
    first = open_ui("first")
    gain = first.row_inputs("gain lambda [1/s]").last
    gain.fill("1.5")
    first.wait(lambda: app.session.scenario.control.gain == 1.5, what="the gain to be applied")
    scale = app.sensor_scale.value
    for handle, value in ((app.speed, 1e9), (app.sensor_scale, 0), (app.vmax, "x" * 100_000), (app.mode, "fisheye")):
        send_raw(app, first.client_id, handle, value, page_gui=False)  # what a raw websocket runs
    late = open_ui("late")
    late.wait(lambda: late.row_inputs("gain lambda [1/s]").last.input_value() == "1.5", what="gain 1.5")
    assert late.row_inputs("speed (x real time)").last.input_value() == "1"
    assert late.row_inputs("max |v| [m/s] (0-10; 0 = off)").last.input_value() == "0"
    assert late.page.get_by_role("combobox", name="interaction matrix", exact=True).input_value() == "current"
    assert app.sensor_scale.value == scale and app.speed.value == 1.0
    # its own 3D rate (issue 20: per page) starts at the server's --scene-hz
    assert float(late.row_inputs("3D view updates [Hz]").last.input_value()) == app.config.scene_hz
