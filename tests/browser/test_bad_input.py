"""Values that make no sense are refused with a visible one-line message; nothing is lost."""

from __future__ import annotations

import json

import numpy as np
import pytest

from paraservo_viz.scenario.scenario import Scenario

#: one page for the module's tests (conftest ``ui``): they check the server's answers to its controls
SHARED_PAGE = True


@pytest.fixture
def recorded(app, ui):
    """A session with a 5-step recording (what must survive every refusal)."""
    for _ in range(5):
        app.session.step()
    ui.wait(lambda: ui.status_step() == 5, what="the page to show step 5")
    return app.session.state()


def assert_refused(ui, contains: str, before) -> None:
    """A red "Refused" notification with a one-line message; the session as it was; still alive."""
    app = ui.app
    note = ui.notification("Refused", contains)
    note.first.wait_for(state="visible")
    ui.wait(lambda: (note.first.bounding_box() or {"x": -1})["x"] >= 0, what="the notification to slide in")
    body = note.first.locator(".mantine-Notification-description").inner_text().strip()
    assert "\n" not in body and 10 < len(body) < 200, repr(body)
    assert "Traceback" not in body
    st = app.session.state()
    assert app.session.scenario is before.scenario  # the very same scenario object: nothing replaced
    assert st.recorded == before.recorded == st.k
    np.testing.assert_array_equal(st.cMo, before.cMo)
    np.testing.assert_array_equal(st.s_star, before.s_star)
    assert not st.running


def assert_alive(ui, before) -> None:
    """The server still answers: a Step from the page advances the servo and the page shows it."""
    ui.button("Step").click()
    ui.wait(lambda: ui.app.session.state().k == before.k + 1, what="a step after the refusal")
    ui.wait(lambda: ui.status_step() == before.k + 1, what="the page to show the step")


def test_gain_box_refuses_absurd_values(app, ui, recorded):
    box = ui.row_inputs("gain lambda [1/s]").last
    # NaN cannot even be typed: the number box drops the letters and sends nothing.
    box.fill("NaN")
    box.press("Enter")
    ui.rendered()
    assert app.session.scenario is recorded.scenario and app.last_error is None
    box.fill("1000")  # 1000 1/s at dt = 0.02 s would blow the servo up
    assert_refused(ui, "gain lambda: must be in [0.05, 5] 1/s, got 1000", recorded)
    assert app.session.scenario.control.gain == 0.5
    ui.wait(lambda: box.input_value() == "0.5", what="the box to show the gain in force again")
    ui.shot("bad_01_gain_1000")
    box.fill("0")
    assert_refused(ui, "got 0", recorded)
    assert_alive(ui, recorded)


def test_noise_box_refuses_values_beyond_the_slider(app, ui, recorded):
    """40 px is typed in the noise box (slider 0-5 px): refused at once, nothing applied, the box
    shows the noise in force again (it used to be taken, then clamped to 5 on blur)."""
    noise = app.session.scenario.noise_px
    box = ui.row_inputs("noise [px]").last
    box.fill("40")
    assert_refused(ui, "noise: must be in [0, 5] px, got 40", recorded)
    assert app.session.scenario.noise_px == noise
    ui.wait(lambda: box.input_value() == f"{noise:g}", what="the box to show the noise in force")
    ui.page.mouse.click(5, 5)  # blur: nothing more is sent
    ui.rendered()
    assert app.session.scenario is recorded.scenario
    ui.shot("bad_04_noise_40")
    assert_alive(ui, recorded)


def test_desired_rotation_over_pi_is_refused(app, ui, recorded):
    r0 = app.session.scenario.desired_pose.copy()
    boxes = ui.row_inputs("theta u* [rad]")
    boxes.nth(0).fill("4")
    assert_refused(ui, "theta u*: must have a norm <= 3.14159, got [4, ", recorded)
    np.testing.assert_array_equal(app.session.scenario.desired_pose, r0)
    ui.wait(lambda: abs(float(boxes.nth(0).input_value()) - r0[3]) < 0.006, what="the box to show the old value")
    ui.shot("bad_02_theta_over_pi")
    ui.row_inputs("t* [m]").nth(0).fill("5000")
    assert_refused(ui, "t*: must be 3 numbers in [-1000, 1000] m, got [5000, ", recorded)
    np.testing.assert_array_equal(app.session.scenario.desired_pose, r0)
    assert_alive(ui, recorded)


def test_an_oversized_upload_is_refused_and_its_progress_ends(app, ui, recorded):
    """A 3 MB scenario (the limit is 1 MiB) is refused at its first message; the page's "Uploading
    big.json" toast spun for ever beside the refusal (no part was ever acknowledged), and the
    button stayed busy: both end now, and a good file can be uploaded next."""
    ui.expand_folder("Scenario and export", "Download trajectory")
    upload = ui.page.locator("input[type=file][accept='application/json']")
    upload.set_input_files(files=[{"name": "big.json", "mimeType": "application/json", "buffer": b" " * 3_000_000}])
    assert_refused(ui, "accepts a file of at most 1048576 bytes (1.0 MiB), got a file of 3000000 bytes", recorded)
    toast = ui.page.locator(".mantine-Notification-root", has_text="Uploading big.json")
    ui.wait(lambda: toast.count() == 0, timeout=15, what='the "Uploading big.json" toast gone')
    ui.shot("bad_02b_oversized_upload")
    upload.set_input_files(
        files=[{"name": "broken.json", "mimeType": "application/json", "buffer": b'{"version": 1, "lines": [ oops'}]
    )
    assert_refused(ui, "broken.json: malformed JSON", recorded)  # the button works again


def test_malformed_upload_is_refused(app, ui, recorded):
    ui.expand_folder("Scenario and export", "Download trajectory")
    upload = ui.page.locator("input[type=file][accept='application/json']")
    upload.set_input_files(
        files=[{"name": "broken.json", "mimeType": "application/json", "buffer": b'{"version": 1, "lines": [ oops'}]
    )
    assert_refused(ui, "broken.json: malformed JSON", recorded)
    ui.shot("bad_03_malformed_upload")
    bad = json.loads(Scenario.paper().to_json())
    bad["control"]["gain"] = float("nan")  # json.dumps writes NaN, which Python's json would read back
    upload.set_input_files(
        files=[{"name": "nan_gain.json", "mimeType": "application/json", "buffer": json.dumps(bad).encode()}]
    )
    assert_refused(ui, "nan_gain.json: control.gain", recorded)
    assert_alive(ui, recorded)
