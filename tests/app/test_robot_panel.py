"""The Robot folder without a browser: a URDF upload asks before it clears the recording (README
"Nothing lost unasked").

A page's values come the way a browser sends them: viser's ``GuiUpdateMessage`` awaited on
``server.gui._handle_gui_updates`` (the app's checks in front of it), its callbacks run inline.
"""

from __future__ import annotations

import types
from concurrent.futures import Future
from pathlib import Path
from typing import Any

import pytest
import viser
from fake_page import FakePage
from run_async import run_async
from viser._messages import GuiUpdateMessage

from paraservo_viz.app import AppConfig, ServoApp
from paraservo_viz.app.robot_panel import UPLOADED
from paraservo_viz.scenario.scenario_file import load_scenario

ROOT = Path(__file__).resolve().parents[2]
ROBOT = ROOT / "assets" / "robot_scenario.json"
UR5E = (ROOT / "assets" / "robots" / "ur5e.urdf").read_bytes()


class Inline:
    """viser's thread pool replaced by a synchronous call: each callback has run when the handler returns."""

    def submit(self, fn: Any, *args: Any) -> Future:
        f: Future = Future()
        f.set_result(fn(*args))
        return f


@pytest.fixture(scope="module")
def app():
    a = ServoApp(AppConfig(port=0))  # not started: the tests step the session themselves
    a.server.gui._thread_executor = Inline()  # type: ignore[assignment]
    sent: list[GuiUpdateMessage] = []
    iface = a.server.gui._websock_interface
    real_queue = iface.queue_message

    def record(message: Any) -> None:
        if isinstance(message, GuiUpdateMessage):
            sent.append(message)
        real_queue(message)

    iface.queue_message = record  # type: ignore[method-assign]
    a.sent = sent  # type: ignore[attr-defined]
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
