"""The controls, driven from the page, checked against the server-side session."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import viser.transforms as vtf

from paraservo_viz.app.scene import world_pose
from paraservo_viz.core.se3 import inverse, matrix_to_pose, pose_to_matrix
from paraservo_viz.export import csv_columns, read_table, trajectory_table

#: one page for the module's tests (conftest ``ui``): they check the server's answers to its controls
SHARED_PAGE = True


def error_norm(app) -> float:
    last = app.session.state().last
    assert last is not None
    return float(last.error_norm)


def test_run_pause_step(app, ui):
    e0 = error_norm(app)
    ui.button("Run").click()
    ui.wait(lambda: app.session.state().k >= 150, what="150 steps")
    assert app.session.state().running
    assert error_norm(app) < 0.7 * e0, (e0, error_norm(app))  # |e| falls
    ui.wait(lambda: ui.status_text().startswith("running"), what="the page to show 'running'")
    ui.shot("controls_01_running")

    ui.button("Pause").click()
    ui.wait(lambda: not app.session.state().running, what="pause")
    k = app.session.state().k
    time.sleep(0.5)  # 25 loop periods: nothing may happen
    st = app.session.state()
    assert st.k == k and st.recorded == k and not st.running
    ui.wait(
        lambda: ui.status_step() == k and ui.status_text().startswith("paused"), what=f"the page to show paused at {k}"
    )
    ui.page.get_by_text("translational velocity [m/s] (Fig. 4a)").scroll_into_view_if_needed()
    ui.shot("controls_01b_plots")

    ui.button("Step").click()
    ui.wait(lambda: app.session.state().k == k + 1, what="one step")
    time.sleep(0.3)
    st = app.session.state()
    assert st.k == k + 1 and st.recorded == k + 1 and not st.running  # exactly one iteration
    ui.wait(lambda: ui.status_step() == k + 1, what="the page to show the step")
    ui.shot("controls_02_paused_after_step")


def test_reset_asks_then_restores_the_initial_pose(app, ui):
    for _ in range(25):
        app.session.step()
    assert app.session.state().recorded == 25
    moved = app.session.state().cMo
    initial = pose_to_matrix(app.session.scenario.initial_pose)
    assert not np.allclose(moved, initial)

    ui.button("Reset").click()
    dialog = ui.page.get_by_role("dialog")
    dialog.get_by_text("The recording holds 25 steps").wait_for()
    ui.shot("controls_03_reset_confirmation")
    dialog.get_by_role("button", name="Cancel", exact=True).click()
    dialog.wait_for(state="hidden")
    st = app.session.state()
    assert st.k == 25 and st.recorded == 25  # cancelled: nothing lost

    ui.button("Reset").click()
    ui.page.get_by_role("button", name="Reset and clear the recording", exact=True).click()
    ui.wait(lambda: app.session.state().recorded == 0, what="the recording to be cleared")
    st = app.session.state()
    assert st.k == 0 and st.t == 0.0 and not st.running
    np.testing.assert_allclose(st.cMo, initial, atol=1e-12)
    assert len(app.session.trajectory()) == 0
    ui.page.get_by_role("dialog").wait_for(state="hidden")
    ui.wait(lambda: ui.status_step() == 0, what="the page to show step 0")
    ui.shot("controls_04_after_reset")

    # With an empty recording Reset needs no confirmation.
    ui.button("Reset").click()
    time.sleep(0.5)
    assert ui.page.get_by_role("dialog").count() == 0


def test_gain_slider_and_its_number_box_set_the_gain(app, ui):
    gain = lambda: app.session.scenario.control.gain  # noqa: E731
    assert gain() == 0.5
    thumb = ui.slider_thumb("gain lambda [1/s]")
    thumb.focus()
    thumb.press("ArrowRight")
    ui.wait(lambda: abs(gain() - 0.55) < 1e-9, what="gain 0.55")
    thumb.press("End")
    ui.wait(lambda: gain() == 5.0, what="gain 5")
    assert thumb.get_attribute("aria-valuenow") == "5"
    thumb.press("Home")
    ui.wait(lambda: abs(gain() - 0.05) < 1e-9, what="gain 0.05")

    box = ui.row_inputs("gain lambda [1/s]").last
    box.fill("1.25")
    box.press("Enter")
    ui.wait(lambda: gain() == 1.25, what="gain 1.25")
    ui.page.mouse.click(5, 5)  # blur
    # the servo really uses it: the next step is recorded with lambda = 1.25
    ui.button("Step").click()
    ui.wait(lambda: app.session.state().k == 1, what="a step")
    assert app.session.trajectory().gain[-1] == 1.25
    ui.wait(lambda: "lambda = 1.25" in ui.status_text(), what="the status to show the gain")
    ui.shot("controls_05_gain")


def test_uploaded_gain_beyond_the_slider_is_shown_and_kept(app, ui):
    """A scenario's gain of 12 1/s (valid, above the slider's 5) is shown as 12, not clamped, and
    changing the interaction mode from the page keeps 12 in force."""
    from paraservo_viz.control import ControlLaw
    from paraservo_viz.scenario.scenario import Scenario

    fast = Scenario.paper().replace(control=ControlLaw(gain=12.0), name="fast")
    ui.expand_folder("Scenario and export", "Download trajectory")
    ui.page.locator("input[type=file][accept='application/json']").set_input_files(
        files=[{"name": "fast.json", "mimeType": "application/json", "buffer": fast.to_json().encode()}]
    )
    ui.wait(lambda: app.session.scenario.name == "fast", what="the upload to load")
    box = ui.row_inputs("gain lambda [1/s]").last
    ui.wait(lambda: box.input_value() == "12", what="the gain box to show 12")
    assert ui.slider_thumb("gain lambda [1/s]").get_attribute("aria-valuemax") == "12"
    ui.select("interaction matrix", "mean")
    ui.wait(lambda: app.session.scenario.control.interaction == "mean", what="mode mean")
    assert app.session.scenario.control.gain == 12.0
    ui.button("Step").click()
    ui.wait(lambda: app.session.state().k == 1, what="a step")
    assert app.session.trajectory().gain[-1] == 12.0
    ui.shot("controls_05b_gain_12")


def test_gizmo_update_message_sets_the_desired_pose(app, ui):
    st0 = app.session.state()
    wxyz, pos = world_pose(st0.cdMo)
    new_pos = np.array(pos) + np.array([0.06, -0.04, 0.03])
    ui.page.evaluate(
        """([wxyz, pos]) => window.__viserMutable.sendMessage({type: 'TransformControlsUpdateMessage',
             name: '/desired_gizmo', wxyz: wxyz, position: pos, owner: ''})""",
        [list(wxyz), new_pos.tolist()],
    )
    ui.wait(lambda: not np.allclose(app.session.state().s_star, st0.s_star), what="s* to change")
    wMcd = inverse(app.session.state().cdMo)
    np.testing.assert_allclose(wMcd[:3, 3], new_pos, atol=1e-9)
    np.testing.assert_allclose(wMcd[:3, :3], inverse(st0.cdMo)[:3, :3], atol=1e-9)
    sent = np.eye(4)
    sent[:3, :3] = vtf.SO3(np.array(wxyz)).as_matrix()
    sent[:3, 3] = new_pos
    np.testing.assert_allclose(app.session.scenario.desired_pose, matrix_to_pose(inverse(sent)), atol=1e-9)
    # the 6 numbers in the page follow the gizmo (shown with 2 decimals)
    t_box = ui.row_inputs("t* [m]")
    want = app.session.scenario.desired_pose[:3]
    assert not np.allclose(want, st0.scenario.desired_pose[:3], atol=0.01)
    ui.wait(
        lambda: np.allclose([float(t_box.nth(i).input_value()) for i in range(3)], want, atol=0.0051),
        what=f"t* boxes to show {want}",
    )
    # the image is redrawn with the new desired conics (a new frame although the servo is paused)
    assert st0.revision < app.session.state().revision
    # and the desired ghost (/desired) follows the gizmo in the page's 3D scene (moved by the
    # viewer right after that image)
    ghost = "() => window.__viserMutable.nodeRefFromName['/desired'].position.toArray()"
    ui.wait(lambda: np.allclose(ui.page.evaluate(ghost), new_pos, atol=1e-6), what="the ghost to move to the gizmo")
    ui.rendered()
    ui.shot("controls_06_gizmo_message")


def test_gizmo_mouse_drag_sets_the_desired_pose(app, ui):
    st0 = app.session.state()
    _, gpos = world_pose(st0.cdMo)
    gpos = np.array(gpos)
    cam = app.server.get_clients()[ui.client_id].camera
    cam.look_at = tuple(gpos)
    cam.position = tuple(gpos + np.array([0.35, -0.45, -0.30]))
    ui.wait(
        lambda: np.allclose(
            ui.page.evaluate("() => window.__viserMutable.camera.position.toArray()"),
            ui.page.evaluate(
                "() => new Promise(r => setTimeout(() => r(window.__viserMutable.camera.position.toArray()), 150))"
            ),
            atol=1e-5,
        ),
        what="the camera to settle",
    )
    ui.rendered()
    scale = 0.25  # Scene3D's gizmo scale
    (ox, oy) = ui.project("/desired_gizmo")
    (x0, y0) = ui.project("/desired_gizmo", (0.75 * scale, 0.0, 0.0))  # on the local +X arrow
    assert np.hypot(x0 - ox, y0 - oy) > 30, "gizmo too small on screen to grab"
    ui.shot("controls_07_before_drag")
    page = ui.page
    page.mouse.move(x0, y0)
    page.mouse.down()
    for i in range(1, 11):
        page.mouse.move(x0 + (x0 - ox) * 0.08 * i, y0 + (y0 - oy) * 0.08 * i)
        time.sleep(0.03)
    page.mouse.up()
    ui.wait(lambda: not np.allclose(app.session.state().s_star, st0.s_star), what="s* to change after the drag")
    # wait for the last update of the gesture
    last = []

    def stable() -> bool:
        last.append(inverse(app.session.state().cdMo)[:3, 3].copy())
        time.sleep(0.15)
        return len(last) > 1 and np.allclose(last[-1], last[-2])

    ui.wait(stable, what="the drag to end")
    wMcd0, wMcd1 = inverse(st0.cdMo), inverse(app.session.state().cdMo)
    d = wMcd1[:3, 3] - wMcd0[:3, 3]
    assert np.linalg.norm(d) > 0.02, f"moved only {np.linalg.norm(d) * 1000:.1f} mm"
    assert d @ wMcd0[:3, 0] > 0.95 * np.linalg.norm(d), "an X-arrow drag moves along the gizmo's X axis"
    np.testing.assert_allclose(wMcd1[:3, :3], wMcd0[:3, :3], atol=1e-6)  # a translation only
    ui.rendered()
    ui.shot("controls_08_after_drag")


def test_typed_desired_pose_sets_s_star(app, ui):
    st0 = app.session.state()
    r0 = app.session.scenario.desired_pose.copy()
    t_box = ui.row_inputs("t* [m]")
    assert t_box.count() == 3
    t_box.nth(0).fill("0.15")
    ui.wait(lambda: abs(app.session.scenario.desired_pose[0] - 0.15) < 1e-12, what="t*x = 0.15")
    r1 = app.session.scenario.desired_pose
    # only the edited number changed (the GUI mirrors the pose rounded to 6 decimals)
    np.testing.assert_allclose(r1[1:], r0[1:], atol=1e-6)
    assert not np.allclose(app.session.state().s_star, st0.s_star)
    # the desired frame and the gizmo moved in the page's 3D scene
    _, pos = world_pose(app.session.state().cdMo)
    ui.wait(
        lambda: np.allclose(
            ui.page.evaluate("() => window.__viserMutable.nodePoseData['/desired_gizmo'].position"), pos, atol=1e-6
        ),
        what="the gizmo to move",
    )
    ui.shot("controls_09_typed_pose")


def test_download_trajectory_matches_the_recording(app, ui, tmp_path: Path):
    ui.button("Run").click()
    ui.wait(lambda: app.session.state().k >= 40, what="40 steps")
    ui.button("Pause").click()
    ui.wait(lambda: not app.session.state().running, what="pause")
    ui.expand_folder("Scenario and export", "Download trajectory")

    table = trajectory_table(app.session.trajectory())
    assert len(table) == app.session.state().recorded >= 40
    with ui.page.expect_download() as dl:
        ui.button("Download trajectory").click()
    assert dl.value.suggested_filename == f"{app.session.scenario.name}_trajectory.csv"
    path = tmp_path / "trajectory.csv"
    dl.value.save_as(path)
    header = path.read_text().splitlines()[0].split(",")
    assert header == csv_columns(len(app.session.scenario.lines))
    got = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)  # the plain CSV (the zip choice adds its side-car)
    assert np.array_equal(got, table)  # row for row, bit for bit

    ui.select("trajectory format", "json")
    ui.wait(lambda: app.export_format.value == "json", what="format json")
    with ui.page.expect_download() as dl:
        ui.button("Download trajectory").click()
    assert dl.value.suggested_filename == f"{app.session.scenario.name}_trajectory.json"
    jpath = tmp_path / "trajectory.json"
    dl.value.save_as(jpath)
    got = read_table(jpath)
    assert np.array_equal(np.column_stack([got[c] for c in header]), table)
    ui.shot("controls_10_export")
