"""Raw websocket GUI updates against every control of the app (issue 19, item 4).

A page's widgets are not the only way in: any websocket client can send viser's
``GuiUpdateMessage(uuid, updates)`` with any value. These tests build that message for EVERY
input of the app's GUI (enumerated from the server's handles, so a control added later is
covered) and await ``server.gui._handle_gui_updates(client_id, message)``, the coroutine the
websocket runs (viser 1.1.1), with hostile values. A refused value must leave the session, its
recording and the control as they were, tell the page once, and send the control's value in
force again; nothing may raise and no traceback may be logged or printed.

The oracle of "must be refused" is the widget itself (its min/max, its options, a checkbox's
bool, a button's click), not the app's declarations.
"""

from __future__ import annotations

import asyncio
import logging
import math
import re
import types
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import viser
from fake_page import run_inline_and_record
from run_async import run_async
from viser._messages import GuiUpdateMessage

from paraservo_viz.app import AppConfig, ServoApp
from paraservo_viz.scenario.scenario import Scenario
from paraservo_viz.scenario.scenario_file import load_scenario

ROOT = Path(__file__).resolve().parents[2]
CLIENT_ID = 4242
MEGA = "x" * (1 << 20)
NOT_OFFERED = "../../etc/passwd"
HOSTILE: list[Any] = [
    math.nan, math.inf, -math.inf, -5, 1e308, 0, "abc", MEGA, [4, 4, 4], None, NOT_OFFERED,
    {"a": 1}, [math.nan, 0.0, 1.0], [1e308, 0.0, 0.0], "1e9",
]  # fmt: skip


class Note:
    def __init__(self, title: str, body: str) -> None:
        self.title, self.body = title, body
        self._impl = types.SimpleNamespace(removed=False)

    def remove(self) -> None:
        self._impl.removed = True


class FakePage:
    """What the app uses of a viser ClientHandle in a GUI callback: notifications, downloads."""

    def __init__(self) -> None:
        self.client_id = CLIENT_ID
        self.notes: list[Note] = []
        self.downloads: list[str] = []
        self.received: list[Any] = []  # messages queued for this page alone
        self.gui = types.SimpleNamespace(_websock_interface=types.SimpleNamespace(queue_message=self.received.append))

    def add_notification(self, title: str, body: str, **_: Any) -> Note:
        note = Note(title, body)
        if title.startswith(("Refused", "Internal error")):  # not the servo's warnings and pauses
            self.notes.append(note)
        return note

    def send_file_download(self, name: str, *_: Any, **__: Any) -> None:
        self.downloads.append(name)


@pytest.fixture(scope="module")
def app():
    a = ServoApp(AppConfig(port=0)).start()
    page = FakePage()
    a.server._connected_clients[CLIENT_ID] = page  # type: ignore[assignment]
    a.controls.typing_seconds = 0.0  # a text box's refusal at once (see test_typing_*)
    a.page, a.sent = page, run_inline_and_record(a)  # type: ignore[attr-defined]
    yield a
    del a.server._connected_clients[CLIENT_ID]
    a.stop()


def send(app: ServoApp, handle: Any, updates: Any) -> None:
    run_async(app.server.gui._handle_gui_updates(CLIENT_ID, GuiUpdateMessage(handle._impl.uuid, updates)))


def must_refuse(handle: Any, value: Any) -> bool | None:
    """True when the widget itself says the value is not one it can hold; None: it may be."""
    num = isinstance(value, (int, float)) and not isinstance(value, bool)
    if isinstance(handle, (viser.GuiButtonHandle, viser.GuiUploadButtonHandle)):
        return True  # a click is `true`, an upload comes by file transfer
    if isinstance(handle, viser.GuiCheckboxHandle):
        return not isinstance(value, bool)
    if isinstance(handle, viser.GuiDropdownHandle):
        return value not in handle.options
    if isinstance(handle, (viser.GuiSliderHandle, viser.GuiNumberHandle)):
        if value == "1e9":
            return not (handle.max is not None and 1e9 <= handle.max)
        return not (num and math.isfinite(value) and handle.min <= value <= handle.max)
    if isinstance(handle, viser.GuiTextHandle):  # a number box: its label says its range
        lo, hi = map(float, re.search(r"\(([-\d.e]+)-([-\d.e]+)", handle.label).groups())
        try:
            x = float(value) if isinstance(value, (int, float, str)) and not isinstance(value, bool) else math.nan
        except ValueError:
            x = math.nan
        return not (lo <= x <= hi)
    if isinstance(handle, viser.GuiVector3Handle):
        ok = isinstance(value, list) and len(value) == 3 and all(map(math.isfinite, value))
        if ok and handle.label.startswith("theta u*"):
            return math.hypot(*value) > math.pi or None
        return True if not ok else None
    return None


def snapshot(app: ServoApp) -> tuple:
    st = app.session.state()
    return st.scenario, st.k, st.recorded, app.session.sensor, st.speed, st.running


def handles(app: ServoApp) -> list[Any]:
    return [h for h in list(app.server.gui._gui_input_handle_from_uuid.values()) if not h._impl.removed]


def hostile_round(app: ServoApp, caplog: pytest.LogCaptureFixture) -> int:
    """Every hostile value to every control; returns the number of refusals checked."""
    checked = 0
    for handle in handles(app):
        for value in HOSTILE:
            refuse = must_refuse(handle, value)
            if refuse is None or not refuse:
                continue
            before, shown = snapshot(app), handle.value
            notes, sent = len(app.page.notes), len(app.sent)
            send(app, handle, {"value": value})
            assert snapshot(app) == before, (handle.label, value)
            assert handle.value == shown, (handle.label, value)
            new = app.page.notes[notes:]
            assert len(new) == 1, (handle.label, value, [n.body for n in new])
            body = new[0].body
            assert "\n" not in body and len(body) < 400
            if isinstance(value, str):
                assert value not in body or value in ("1e9",), (handle.label, body)  # a string is never quoted
            if not isinstance(handle, (viser.GuiButtonHandle, viser.GuiUploadButtonHandle)):
                again = [m for m in app.sent[sent:] if m.uuid == handle._impl.uuid]
                assert again and again[-1].updates == {"value": shown}, (handle.label, value)
            checked += 1
    assert not [r for r in caplog.records if r.levelno >= logging.ERROR or r.exc_info]
    return checked


def test_every_control_refuses_raw_hostile_values(app, caplog, capfd):
    app._load(Scenario.paper())
    for _ in range(3):
        app.session.step()
    with caplog.at_level(logging.INFO, logger="paraservo_viz"):
        n = hostile_round(app, caplog)
    kinds = {type(h).__name__ for h in handles(app)}
    assert {"GuiSliderHandle", "GuiTextHandle", "GuiDropdownHandle", "GuiCheckboxHandle",
            "GuiVector3Handle", "GuiButtonHandle", "GuiUploadButtonHandle"} <= kinds  # fmt: skip
    assert n > 10 * len(handles(app))
    from paraservo_viz.app.accepts import Fixed

    unknown = [h.label for h in handles(app) if isinstance(app.controls.control(h).accepts, Fixed)]
    assert not unknown  # every kind of widget of the app has its check
    err = capfd.readouterr().err
    assert "Traceback" not in err and "Task exception" not in err


def test_the_arms_controls_refuse_raw_hostile_values(app, caplog, capfd):
    """With an arm: its q0 sliders (one per joint, built at load) are covered too."""
    app._load(load_scenario(ROOT / "assets" / "robot_scenario.json"))
    try:
        assert any(h.label == "shoulder_pan_joint" for h in handles(app))
        with caplog.at_level(logging.INFO, logger="paraservo_viz"):
            hostile_round(app, caplog)
    finally:
        app._load(Scenario.paper())
    err = capfd.readouterr().err
    assert "Traceback" not in err and "Task exception" not in err


def test_other_properties_and_malformed_updates_are_refused(app, caplog):
    """A page changes only a value: min/max, options, visibility, unknown keys are refused (viser
    would store min = -1e9 and widen what the app accepts, or fail an assert in its task)."""
    app._load(Scenario.paper())
    gain, mode = app.gain, app.mode
    with caplog.at_level(logging.INFO, logger="paraservo_viz"):
        for handle, updates in [
            (gain, {"min": -1e9}), (gain, {"max": 1e9, "value": 900.0}), (mode, {"options": ["x"]}),
            (gain, {"visible": False}), (gain, {"no_such_prop": 1}), (gain, {}), (gain, ["value", 1.0]),
        ]:  # fmt: skip
            notes = len(app.page.notes)
            send(app, handle, updates)
            assert len(app.page.notes) == notes + 1 and "only its value" in app.page.notes[-1].body
        assert (gain.min, gain.max, gain.visible, mode.options) == (0.05, 5.0, True, ("current", "desired", "mean"))
        assert app.session.scenario.control.gain == 0.5 == gain.value
    assert not [r for r in caplog.records if r.levelno >= logging.ERROR]


def test_accepted_raw_values_are_applied(app):
    """In range, in the handle's own type: applied like a page's value (numeric text included)."""
    app._load(Scenario.paper())
    send(app, app.gain, {"value": 1.5})
    assert app.session.scenario.control.gain == 1.5 and app.gain.value == 1.5
    send(app, app.speed, {"value": "1e-1"})  # exponent notation: 0.1, a float in the handle
    assert app.session.state().speed == pytest.approx(0.1) and app.speed.value == pytest.approx(0.1)
    assert type(app.speed.value) is float
    send(app, app.desired_t, {"value": [0.0, 0.05, 1.0]})
    np.testing.assert_allclose(app.session.scenario.desired_pose[:3], [0.0, 0.05, 1.0])
    send(app, app.basin.samples, {"value": 40.0})  # an integer slider keeps an int
    assert app.basin.samples.value == 40 and type(app.basin.samples.value) is int
    send(app, app.speed, {"value": 1.0})
    app._load(Scenario.paper())


def test_a_refusal_typed_key_by_key_shows_one_notification(app):
    """Typing -15 in t* x sends -1, then -15: each refused, the second replaces the first."""
    app._load(Scenario.paper())
    before = len(app.page.notes)
    for v in (-1500.0, -15000.0, -150000.0):
        send(app, app.desired_t, {"value": [v, 0.0, 1.0]})
    new = app.page.notes[before:]
    assert len(new) == 3 and [n._impl.removed for n in new] == [True, True, False]


async def type_keys(app: ServoApp, box: Any, *values: Any, pause: float = 0.5) -> None:
    """What a page sends while a user types ``values`` in ``box`` one key every 50 ms, then a pause."""
    for v in values:
        await app.server.gui._handle_gui_updates(CLIENT_ID, GuiUpdateMessage(box._impl.uuid, {"value": v}))
        await asyncio.sleep(0.05)
    await asyncio.sleep(pause)


def test_typing_in_a_number_box_waits_for_the_typing_to_stop(app):
    """A number box sends its whole text at each key: "1e" and "1e-" on the way to "1e-1" are
    not refused (the typing goes on), "1e-1" is applied as 0.1; text left unusable ("abc") is
    refused once, after the typing stopped, and the box shows the value in force again."""
    box = app.vmax
    app._load(Scenario.paper())
    app.controls.typing_seconds = 0.3
    try:
        notes = len(app.page.notes)
        run_async(type_keys(app, box, "1", "1e", "1e-", "1e-1"))
        assert app.session.scenario.control.max_linear_speed == pytest.approx(0.1)
        assert len(app.page.notes) == notes, [n.body for n in app.page.notes[notes:]]
        sent = len(app.sent)
        run_async(type_keys(app, box, "a", "ab", "abc"))
        assert (
            len(app.page.notes) == notes + 1 and "max |v|: must be a number in [0, 10] m/s" in app.page.notes[-1].body
        )
        assert "abc" not in app.page.notes[-1].body
        assert [m.updates for m in app.sent[sent:] if m.uuid == box._impl.uuid] == [{"value": "0.1"}]
        assert app.session.scenario.control.max_linear_speed == pytest.approx(0.1)
    finally:
        app.controls.typing_seconds = 0.0
        app._load(Scenario.paper())


def test_a_value_typed_key_by_key_is_judged_when_the_typing_stops(app):
    """A slider's number box too sends each key: "0" on the way to "0.2" (gain in [0.05, 5]) and "6"
    on the way to "60" (fov in [40, 170]) are not refused, nor put back in the box while the user
    types (which once merged with the next keys: "0.25", "0100"); the value typed is applied. A
    refused value typed over a usable one ("1" then "15" in max |v| in [0, 10]) leaves the session
    at the value before the typing (it stayed at 1, a speed limit the user never chose)."""
    app._load(Scenario.paper())
    app.controls.typing_seconds = 0.3
    try:
        notes, sent = len(app.page.notes), len(app.sent)
        run_async(type_keys(app, app.gain, 0.0, 0.2))
        run_async(type_keys(app, app.fov, 6.0, 60.0))
        assert app.session.scenario.control.gain == pytest.approx(0.2) and app.gain.value == pytest.approx(0.2)
        assert app.fov.value == pytest.approx(60.0)
        assert len(app.page.notes) == notes, [n.body for n in app.page.notes[notes:]]
        refused_keys = [(app.gain._impl.uuid, 0.0), (app.fov._impl.uuid, 6.0)]
        assert not [m for m in app.sent[sent:] if (m.uuid, m.updates.get("value")) in refused_keys]
        assert app.session.scenario.control.max_linear_speed is None
        before = app.vmax.value
        run_async(type_keys(app, app.vmax, "1", "15"))
        assert app.session.scenario.control.max_linear_speed is None and app.vmax.value == before
        assert len(app.page.notes) == notes + 1
        assert "max |v|: must be in [0, 10] m/s, got 15" in app.page.notes[-1].body, app.page.notes[-1].body
        assert [m.updates for m in app.sent[sent:] if m.uuid == app.vmax._impl.uuid][-1] == {"value": before}
    finally:
        app.controls.typing_seconds = 0.0
        app._load(Scenario.paper())


def test_uploads_larger_than_accepted_or_lying_about_their_size_keep_nothing(app):
    """A raw transfer declaring 1 GB is refused before any byte is kept; one whose parts outgrow
    the size it declared is dropped; a file within the limit still arrives."""
    from viser._messages import FileTransferPart, FileTransferStartUpload

    app._load(Scenario.paper())  # nothing recorded (else the upload asks first): the test alone decides
    api, uuid = app.server.gui, app.upload._impl.uuid
    states = api._current_file_upload_states

    def incoming(message: Any) -> None:  # the websocket's dispatch, every handler of the message
        run_async(api._websock_interface._handle_incoming_message(CLIENT_ID, message))

    from viser._messages import FileTransferPartAck, RemoveNotificationMessage

    notes, received = len(app.page.notes), len(app.page.received)
    incoming(FileTransferStartUpload(uuid, "t1", "big.json", "application/json", 1000, 10**9))
    assert "t1" not in states and len(app.page.notes) == notes + 1
    assert (
        "Upload scenario: accepts a file of at most 1048576 bytes (1.0 MiB), got a file of 1000000000 bytes (953.7 MiB)"
        in app.page.notes[-1].body
    )
    # the page's upload ends there: its button's progress complete, its "Uploading big.json" toast removed
    # (it spun for ever, the parts never acknowledged)
    assert app.page.received[received:] == [
        FileTransferPartAck(uuid, "t1", 10**9, 10**9),
        RemoveNotificationMessage("upload-t1"),
    ]
    incoming(FileTransferStartUpload(uuid, "t2", "liar.json", "application/json", 2, 10))
    assert "t2" in states
    incoming(FileTransferPart(uuid, "t2", 0, b"x" * 5000))
    assert "t2" not in states
    incoming(FileTransferPart(uuid, "t2", 1, b"x" * 5))  # parts of a dropped transfer are ignored
    assert "t2" not in states
    before = app.session.scenario
    data = (ROOT / "assets" / "paper_scenario.json").read_bytes()
    incoming(FileTransferStartUpload(uuid, "t3", "paper.json", "application/json", 1, len(data)))
    incoming(FileTransferPart(uuid, "t3", 0, data))
    assert "t3" not in states and app.session.scenario is not before and app.session.scenario.name == "paper"


# ---- property tests (Hypothesis, bounded and derandomized: the same examples on every run) ----
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

VALUES = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.booleans(),
    st.none(),
    st.text(max_size=40),
    st.sampled_from(["1e-1", "0.5", "2", "-1", " 3 ", "1e", "nan", "inf", "current", "omni", "csv", "both"]),
    st.lists(st.one_of(st.floats(), st.integers(-10, 10), st.text(max_size=3)), max_size=4),
    st.dictionaries(st.text(max_size=3), st.integers(), max_size=2),
)
PROPERTY = settings(
    max_examples=120, derandomize=True, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)


def in_force_agrees(app: ServoApp) -> None:
    """The controls of the session show the session's values (what the servo uses)."""
    sc, st_ = app.session.scenario, app.session.state()
    law = sc.control
    assert app.gain.value == law.gain or app.adaptive.value
    assert app.mode.value == law.interaction and app.source.value == sc.feature_source
    assert float(app.vmax.value) == (law.max_linear_speed or 0.0)
    assert app.noise.value == sc.noise_px and app.speed.value == st_.speed
    np.testing.assert_allclose([*app.desired_t.value, *app.desired_r.value], sc.desired_pose, atol=1e-6)


@PROPERTY
@given(index=st.integers(0, 10_000), value=VALUES)
def test_property_any_value_to_any_control_keeps_the_controls_and_the_session_consistent(app, index, value):
    """Whatever value reaches whichever control: nothing raises, no error is logged, every control
    holds a value its widget can hold, and the session's controls show the session's values."""
    if index == 0:
        app._load(Scenario.paper())
    hs = [h for h in handles(app) if not isinstance(h, viser.GuiButtonHandle)]  # clicks: loads, downloads
    handle = hs[index % len(hs)]
    errors: list[logging.LogRecord] = []
    handler = logging.Handler(logging.ERROR)
    handler.emit = errors.append  # type: ignore[method-assign]
    logging.getLogger("paraservo_viz").addHandler(handler)
    try:
        send(app, handle, {"value": value})
    finally:
        logging.getLogger("paraservo_viz").removeHandler(handler)
    assert not errors, [r.getMessage() for r in errors]
    for h in handles(app):
        if not isinstance(h, (viser.GuiButtonHandle, viser.GuiUploadButtonHandle)):
            assert not must_refuse(h, list(h.value) if isinstance(h.value, tuple) else h.value), h.label
    in_force_agrees(app)
