"""The app's "Upload scenario (JSON)" names no server file (issue 19): a calibration or URDF path
in an uploaded scenario is refused in one notification line that quotes nothing of the file."""

from __future__ import annotations

import copy
import json
import types

import pytest
import viser
from bad_inputs import base

from paraservo_viz.app import AppConfig, ServoApp


@pytest.fixture(scope="module")
def app():
    a = ServoApp(AppConfig(port=0)).start()
    yield a
    a.stop()


def _upload(app, monkeypatch, d: dict) -> list[tuple[str, str]]:
    seen: list[tuple[str, str]] = []
    monkeypatch.setattr(app, "_notify", lambda client, title, body, color="red": seen.append((title, body)))
    event = types.SimpleNamespace(
        client=None,
        target=types.SimpleNamespace(value=viser.UploadedFile(name="up.json", content=json.dumps(d).encode())),
    )
    (callback,) = app.upload._impl.update_cb  # what viser runs when a browser uploads
    callback(event)
    return seen


@pytest.mark.parametrize(
    "change",
    [{"camera": {"calibration": "/etc/passwd"}}, {"camera": {"calibration": "../../../../etc/passwd"}},
     {"robot": {"urdf": "/etc/passwd", "q0": [0]}}],
)  # fmt: skip
def test_an_uploaded_scenario_naming_a_server_file_is_refused(app, monkeypatch, change):
    d = copy.deepcopy(base())
    d["version"] = 2
    d.update(change)
    if "robot" in change:
        d.pop("initial_pose")
    before = app.session.scenario
    seen = _upload(app, monkeypatch, d)
    assert seen and seen[-1][0] == "Refused: scenario not loaded", seen
    body = seen[-1][1]
    assert body.startswith("up.json: ") and "an uploaded scenario may name no file on the server" in body, body
    assert "root:" not in body and "\n" not in body
    assert app.session.scenario is before
