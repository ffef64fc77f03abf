"""The app's server side without a browser: uploads, refusals, camera switch, basin job."""

from __future__ import annotations

import copy
import json
import types
from pathlib import Path

import numpy as np
import pytest
import viser

from paraservo_viz.app import AppConfig, ServoApp
from paraservo_viz.app.basin_panel import basin_job

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def app():
    a = ServoApp(AppConfig(port=0)).start()
    yield a
    a.stop()


def _upload_event(name: str, content: bytes):
    return types.SimpleNamespace(client=None, target=types.SimpleNamespace(value=viser.UploadedFile(name=name, content=content)))


def test_bad_uploads_are_refused_and_the_session_is_kept(app):
    from test_scenario_io import BAD, _set, base

    s = app.session
    s.reset()
    for _ in range(7):
        s.step()
    before = s.state()
    guarded = app._guard(app._uploaded)
    bad_files = [b"{not json", b"\x00\x01garbage\xff", b" " * (2 << 20)]
    for change, _, _ in BAD:
        d = copy.deepcopy(base())
        _set(d, *change)
        bad_files.append(json.dumps(d).encode())
    for content in bad_files:
        app.last_error = None
        guarded(_upload_event("bad.json", content))
        assert app.last_error and "\n" not in app.last_error and "bad.json" in app.last_error
        after = s.state()
        assert after.recorded == before.recorded == 7 and after.scenario is before.scenario
    # and a good upload replaces the scenario
    guarded(_upload_event("paper.json", (ROOT / "assets" / "paper_scenario.json").read_bytes()))
    assert s.state().recorded == 0 and s.scenario.name == "paper"


def test_refused_gui_values_keep_the_session(app):
    s = app.session
    s.reset()
    before = s.state()
    guarded = app._guard(lambda e: app._set_desired(np.array([0, 0, 1, 4.0, 0, 0])))
    guarded(types.SimpleNamespace(client=None))
    assert "exceeds pi" in app.last_error
    guarded = app._guard(lambda e: s.set_speed(1e6))
    guarded(types.SimpleNamespace(client=None))
    assert "speed" in app.last_error
    assert s.state().scenario is before.scenario


def test_switch_to_perspective_and_back(app):
    from paraservo_viz.perspective import PerspectiveCamera, PerspectiveLineSensor
    from paraservo_viz.sensors import OmniLineSensor

    s = app.session
    s.reset()
    omni_star = s.state().s_star.copy()
    s.set_sensor(PerspectiveLineSensor(PerspectiveCamera(fov_deg=120)))
    assert not np.allclose(s.state().s_star, omni_star)  # (rho, theta) features now
    img = app.render_perspective(s.state())
    assert img.shape == (800, 800, 3) and img.std() > 1
    from paraservo_viz.errors import DegenerateGeometryError

    with pytest.raises(DegenerateGeometryError, match="field of view"):
        s.set_sensor(PerspectiveLineSensor(PerspectiveCamera(fov_deg=50)))  # cannot see the desired image
    assert isinstance(s.sensor, PerspectiveLineSensor) and s.sensor.camera.fov_deg == 120
    s.set_sensor(OmniLineSensor(s.scenario.camera))
    assert np.allclose(s.state().s_star, omni_star)


def test_basin_job_runs_off_the_servo_process(paper):
    img, summary = basin_job(paper.to_json(), {"samples": 20, "max_translation": 0.1, "max_rotation": 0.2, "cameras": ("omni",), "steps": 2500})
    assert img.ndim == 3 and img.shape[2] == 3
    assert summary["omni/current"] > 0.8
