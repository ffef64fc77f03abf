"""The Robot folder without a browser: a URDF upload and the q0 sliders ask before they clear the
recording (README "Nothing lost unasked"), a slider moved again is the same slider (a drag goes
on), a refused q0, arm or carrier is shown on the page and the one in force shown again, and a
refused upload leaves the accepted URDF of the same name as it was.

A page's values come the way a browser sends them: viser's ``GuiUpdateMessage`` awaited on
``server.gui._handle_gui_updates`` (the app's checks in front of it), its callbacks run inline.
"""

from __future__ import annotations

import types
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import viser
from fake_page import FakePage, run_inline_and_record
from run_async import run_async
from viser._messages import GuiUpdateMessage

from paraservo_viz.app import AppConfig, ServoApp, robot_panel
from paraservo_viz.app.robot_panel import ARM, FREE, UPLOADED
from paraservo_viz.errors import ScenarioError
from paraservo_viz.scenario.scenario import Scenario
from paraservo_viz.scenario.scenario_file import load_scenario

ROOT = Path(__file__).resolve().parents[2]
ROBOT = ROOT / "assets" / "robot_scenario.json"
UR5E = (ROOT / "assets" / "robots" / "ur5e.urdf").read_bytes()


@pytest.fixture(scope="module")
def app():
    a = ServoApp(AppConfig(port=0))  # not started: the tests step the session themselves
    a.sent = run_inline_and_record(a)  # type: ignore[attr-defined]
    yield a
    a.stop()


@pytest.fixture
def page(app):
    p = FakePage()
    app.server._connected_clients[p.client_id] = p  # type: ignore[assignment]
    yield p
    del app.server._connected_clients[p.client_id]


def robot_run(app, steps: int = 5) -> None:
    """The UR5e example loaded and ``steps`` steps recorded."""
    app._load(load_scenario(ROBOT))
    for _ in range(steps):
        app.session.step()
    assert app.session.state().recorded == steps
    app.last_error = None


def send(app, page: FakePage, handle: Any, value: Any) -> None:
    """A page's new value for a control, as its websocket delivers it."""
    message = GuiUpdateMessage(handle._impl.uuid, {"value": value})
    run_async(app.server.gui._handle_gui_updates(page.client_id, message))


def upload(app, page: FakePage, name: str, content: bytes) -> None:
    """A page's "upload URDF" (what viser runs when the transfer has ended)."""
    target = types.SimpleNamespace(value=viser.UploadedFile(name=name, content=content))
    for callback in app.robot.upload._impl.update_cb:
        callback(types.SimpleNamespace(client=page, client_id=page.client_id, target=target))


def test_a_urdf_upload_asks_before_it_clears_the_recording(app, page):
    robot_run(app)
    s, before = app.session, app.session.scenario
    upload(app, page, "myarm.urdf", UR5E)
    (modal,) = page.open_modals()
    assert modal.title == "Load the uploaded arm?" and "5 steps" in modal.text
    assert s.scenario is before and s.state().recorded == 5  # nothing changed yet
    page.answer("Cancel")
    assert s.scenario is before and s.state().recorded == 5 and app.robot.arm_name.value == "ur5e"
    upload(app, page, "myarm.urdf", UR5E)
    page.answer("Load and clear the recording")
    assert Path(s.scenario.robot.urdf).name == "myarm.urdf" and s.state().recorded == 0
    assert app.robot.arm_name.value == UPLOADED and not page.refusals()
    upload(app, page, "other.urdf", UR5E)  # nothing recorded: loaded at once
    assert Path(s.scenario.robot.urdf).name == "other.urdf" and not page.open_modals()


def test_q0_asks_first_then_a_drag_goes_on_on_the_same_sliders(app, page):
    robot_run(app)
    s, robot = app.session, app.session.scenario.robot
    sliders = list(app.robot._sliders)
    wrist = sliders[3]
    q0 = robot.q0.copy()
    send(app, page, wrist, round(q0[3] + 0.1, 3))
    (modal,) = page.open_modals()
    assert modal.title == "Start from this q0?" and s.state().recorded == 5 and s.scenario.robot is robot
    send(app, page, wrist, round(q0[3] + 0.2, 3))  # the drag goes on while the question is open
    assert len(page.open_modals()) == 1 and s.scenario.robot is robot
    page.answer("Restart and clear the recording")
    assert s.state().recorded == 0 and s.scenario.robot.q0[3] == round(q0[3] + 0.2, 3)  # its last value
    np.testing.assert_array_equal(np.delete(s.scenario.robot.q0, 3), np.delete(q0, 3))
    assert app.robot._sliders == sliders and all(not h._impl.removed for h in sliders)  # the same sliders
    for i in range(3, 6):  # nothing recorded now: each step of the drag is applied at once
        send(app, page, wrist, round(q0[3] + 0.1 * i, 3))
        assert s.scenario.robot.q0[3] == round(q0[3] + 0.1 * i, 3)
    assert not page.open_modals() and app.robot._sliders == sliders and not page.refusals()
    assert [h.value for h in sliders] == pytest.approx(list(s.scenario.robot.q0))


def test_q0_sliders_are_made_again_only_for_other_joints(app, page):
    robot_run(app, 0)
    sliders = list(app.robot._sliders)
    app._load(app.session.scenario.replace(robot=app.session.scenario.robot.replace(q0=np.zeros(6))))
    assert app.robot._sliders == sliders and [h.value for h in sliders] == [0.0] * 6  # values set in place
    app.robot.arm_name.value = "panda"
    assert len(app.robot._sliders) == 7 and all(h._impl.removed for h in sliders)
    assert [h.label for h in app.robot._sliders] == list(app.session.scenario.robot.arm.joint_names)


@pytest.mark.parametrize("recorded", [0, 5])
def test_a_refused_q0_is_shown_and_the_value_in_force_put_back(app, page, monkeypatch, recorded):
    robot_run(app, recorded)
    s, robot = app.session, app.session.scenario.robot
    wrist = app.robot._sliders[3]

    def refuse(_scenario: Scenario) -> None:
        raise ScenarioError("lines[1]", "not seen from that start (for the test)")

    monkeypatch.setattr(s, "load_scenario", refuse)
    sent = len(app.sent)
    send(app, page, wrist, round(robot.q0[3] + 0.3, 3))
    if recorded:
        page.answer("Restart and clear the recording")
    (note,) = page.refusals()
    assert note.title.startswith("Refused") and "not seen from that start" in note.body and "\n" not in note.body
    assert s.scenario.robot is robot and s.state().recorded == recorded
    assert wrist.value == pytest.approx(robot.q0[3])  # the box shows the q0 in force again
    again = [m for m in app.sent[sent:] if m.uuid == wrist._impl.uuid]
    assert again and again[-1].updates["value"] == pytest.approx(robot.q0[3])


def test_a_refused_urdf_upload_keeps_the_accepted_one_of_the_same_name(app, page):
    robot_run(app, 0)
    s = app.session
    upload(app, page, "myarm.urdf", UR5E)
    accepted = Path(s.scenario.robot.urdf)
    assert accepted.name == "myarm.urdf" and not page.refusals()
    upload(app, page, "myarm.urdf", UR5E[: len(UR5E) // 2])  # truncated: not valid XML
    (note,) = page.refusals()
    assert "myarm.urdf" in note.body and "not valid XML" in note.body
    assert Path(s.scenario.robot.urdf) == accepted and accepted.read_bytes() == UR5E  # intact
    app.robot.arm_name.value = "panda"
    assert s.scenario.robot.urdf == "panda"
    app.robot.arm_name.value = UPLOADED  # back to the accepted upload: it still loads
    assert Path(s.scenario.robot.urdf) == accepted and len(page.refusals()) == 1
    send(app, page, app.robot._sliders[0], 0.5)  # and its q0 still moves
    assert s.scenario.robot.q0[0] == 0.5 and len(page.refusals()) == 1
    dirs = [p for p in app.robot._upload_dir.iterdir()]
    assert len(dirs) == 1  # the refused upload left nothing behind


def test_a_refused_arm_or_carrier_choice_shows_the_one_in_force_again(app, page, monkeypatch):
    robot_run(app, 0)
    s, before = app.session, app.session.scenario

    def refuse(*_: Any, **__: Any) -> None:
        raise ScenarioError("robot", "refused for the test")

    monkeypatch.setattr(robot_panel, "placed_robot", refuse)
    send(app, page, app.robot.arm_name, "panda")
    assert page.refusals()[-1].body == "robot: refused for the test"
    assert s.scenario is before and app.robot.arm_name.value == "ur5e"  # not the refused "panda"
    app._load(Scenario.paper())
    app.robot.arm_name.value = "panda"  # (the free camera: the choice for the next arm)
    send(app, page, app.robot.mode, ARM)
    assert len(page.refusals()) == 2 and s.scenario.robot is None
    assert app.robot.mode.value == FREE  # not the refused "arm"


def test_a_scenarios_own_urdf_is_shown_in_the_arm_dropdown_and_can_be_chosen_again(app, page, tmp_path):
    """An arm of a scenario file's own URDF (``python app.py --scenario mine.json``) is neither built
    in nor uploaded: the dropdown gets an entry for it (it kept showing another arm's name)."""
    import json

    (tmp_path / "myrobot.urdf").write_bytes(UR5E)
    d = json.loads(ROBOT.read_text())
    d["robot"]["urdf"] = "myrobot.urdf"  # beside the scenario file
    (tmp_path / "mine.json").write_text(json.dumps(d))
    app._load(load_scenario(tmp_path / "mine.json"))
    entry = "myrobot.urdf (scenario file)"
    assert app.robot.arm_name.value == entry and entry in app.robot.arm_name.options
    app.robot.arm_name.value = "panda"
    assert app.session.scenario.robot.urdf == "panda"
    app.robot.arm_name.value = entry
    assert Path(app.session.scenario.robot.urdf_path) == tmp_path / "myrobot.urdf"
    assert app.robot.arm_name.value == entry and not page.refusals()
    app._load(load_scenario(ROBOT))


def click(page: FakePage, button: Any) -> None:
    for callback in button._impl.update_cb:
        callback(types.SimpleNamespace(client=page, client_id=page.client_id, target=button))


def upload_scenario(app, page: FakePage, name: str, content: bytes) -> None:
    target = types.SimpleNamespace(value=viser.UploadedFile(name=name, content=content))
    for callback in app.upload._impl.update_cb:
        callback(types.SimpleNamespace(client=page, client_id=page.client_id, target=target))


def test_downloads_name_an_uploaded_urdf_by_its_file_name_and_the_scenario_loads_back(app, page, tmp_path):
    """What a browser downloads names no server path: "Download scenario" with an uploaded arm wrote
    the server's temporary path (/tmp/paraservo-urdf-.../myarm.urdf), which no upload could load.
    It writes the file name, with a note, and says so on the page; the scenario loads again beside
    the URDF (command line) and in the app once that URDF is uploaded."""
    import io
    import json
    import zipfile

    robot_run(app, 0)
    upload(app, page, "myarm.urdf", UR5E)
    s, up = app.session, str(app.robot._upload_dir)
    q0 = s.scenario.robot.q0.copy()
    assert up not in app.loaded.content and "myarm.urdf arm" in app.loaded.content  # the page's "loaded:" line
    click(page, app.download_scenario)
    name, data = page.downloads[-1]
    text = data.decode()
    assert up not in text and "paraservo-urdf" not in text
    d = json.loads(text)
    assert d["robot"]["urdf"] == "myarm.urdf" and "upload" in d["robot"]["_note"]
    note = page.notes[-1]
    assert "myarm.urdf" in note.body and "\n" not in note.body and not page.refusals()
    click(page, app.download)  # the trajectory's side-car holds the scenario too
    with zipfile.ZipFile(io.BytesIO(page.downloads[-1][1])) as z:
        assert all(up not in z.read(n).decode() for n in z.namelist())

    (tmp_path / "myarm.urdf").write_bytes(UR5E)  # the command line: the URDF beside the scenario file
    (tmp_path / name).write_bytes(data)
    sc = load_scenario(tmp_path / name)
    assert Path(sc.robot.urdf_path) == tmp_path / "myarm.urdf"
    np.testing.assert_array_equal(sc.robot.q0, q0)

    app._load(Scenario.paper())  # the app: the URDF uploaded there, then the scenario
    upload_scenario(app, page, name, data)
    assert not page.refusals() and Path(s.scenario.robot.urdf).name == "myarm.urdf"
    assert app.robot.arm_name.value == UPLOADED
    np.testing.assert_array_equal(s.scenario.robot.q0, q0)

    d["robot"]["urdf"] = "other.urdf"  # a URDF file name that was not uploaded: refused, saying what to do
    upload_scenario(app, page, "other.json", json.dumps(d).encode())
    (refusal,) = page.refusals()
    assert "an uploaded scenario may name no file on the server" in refusal.body
    assert "upload that URDF in the Robot folder first" in refusal.body and "other.urdf" not in refusal.body


def test_the_first_arm_of_a_free_camera_is_the_one_that_converges(app, page):
    """The carrier switched to "arm" on the paper's scene took the panda (the first name), whose
    start ends "target unreachable" at step 690: the default arm is the UR5e, which converges."""
    from paraservo_viz.app.robot_panel import DEFAULT_ARM

    fresh = ServoApp(AppConfig(port=0))
    try:
        assert fresh.robot.arm_name.value == DEFAULT_ARM == "ur5e"
        fresh._load(Scenario.paper().replace(noise_px=0.0))
        fresh.robot.mode.value = ARM
        s = fresh.session
        assert s.scenario.robot is not None and s.scenario.robot.urdf == "ur5e"
        while s.state().stop_reason is None and s.state().k < 5000:
            s.step()
        assert s.state().stop_kind == "converged", s.state().stop_reason
    finally:
        fresh.stop()
