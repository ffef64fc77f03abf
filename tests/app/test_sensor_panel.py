"""The Sensor folder's features dropdown without a browser: labels <-> feature sets, the
paracatadioptric camera's fallback to normal ratio, the dropdown following the session (uploads,
presets), the plots' series and units after a live switch."""

from __future__ import annotations

import json
import types

import numpy as np
import pytest
import viser
from fake_page import FakePage

from paraservo_viz import Scenario
from paraservo_viz.app import AppConfig, ServoApp
from paraservo_viz.app.sensor_panel import FEATURE_LABELS, describe, feature_set_of, features_for, model_of
from paraservo_viz.errors import ScenarioError
from paraservo_viz.sensors import (
    NORMAL_RATIO_FEATURES,
    PARACATADIOPTRIC_FEATURES,
    RHO_THETA_FEATURES,
    SPHERE_FEATURES,
)
from paraservo_viz.sensors.unified import FEATURE_SETS


class FakeClient:
    """A page as the panel sees it: it only receives notifications."""

    def __init__(self) -> None:
        self.notes: list[tuple[str, str]] = []

    def add_notification(self, title: str, body: str, **_: object) -> None:
        self.notes.append((title, body))


@pytest.fixture(scope="module")
def app():
    a = ServoApp(AppConfig(port=0))  # not started: the test steps the session itself
    yield a
    a.server.stop()


@pytest.fixture
def paper(app):
    app._load(Scenario.paper())
    app.last_error = None
    return app


def pick(app, handle, value, client: FakeClient) -> None:
    """What a page does: the handle takes the value (the server's own update is ignored by the
    panel), then the page's update event reaches the guarded callback."""
    panel = app.sensor_panel
    handle.value = value
    fn = panel._features_changed if handle is panel.features else panel._changed
    refused = "Refused: features unchanged" if handle is panel.features else "Refused: camera unchanged"
    app._guard(fn, refused=refused)(types.SimpleNamespace(client=client, target=handle))


def test_the_labels_are_the_unified_cameras_feature_sets():
    assert set(FEATURE_LABELS) == set(FEATURE_SETS)
    for feature_set, label in FEATURE_LABELS.items():
        assert feature_set_of(label) == feature_set
    with pytest.raises(ScenarioError, match=r"features: must be one of .*got 'cube'") as exc:
        feature_set_of("cube")
    assert "\n" not in str(exc.value)


@pytest.mark.parametrize(
    "model, feature_set, kept",
    [
        ("paracatadioptric", "sphere", "normal_ratio"),
        ("paracatadioptric", "normal_ratio", "normal_ratio"),
        ("hyperbolic", "sphere", "sphere"),
        ("unified", "sphere", "sphere"),
        ("unified", "normal_ratio", "normal_ratio"),
    ],
)
def test_only_the_paracatadioptric_camera_drops_the_sphere_features(model, feature_set, kept):
    assert features_for(model, feature_set) == kept


def test_describe_names_the_features_and_their_unit():
    sc = Scenario.paper()
    assert describe(sc.camera).endswith("features: s = (n_x, n_y)/(a_p n_z) [1/m] (eq. 17)")
    from paraservo_viz import UnifiedCamera

    cam = UnifiedCamera(0.8, K=np.eye(3), image_size=(800, 800))
    assert "h = n/|n| [1]" in describe(cam, "sphere") and "(n_x, n_y)/n_z [1]" in describe(cam)


def test_the_features_line_follows_the_servo_camera(paper):
    """With the perspective servo camera the folder says its features, (rho, theta), not eq. 17's
    (it kept describing the omni camera's features after the switch)."""
    from paraservo_viz.imaging.image_sensor import make_sensor
    from paraservo_viz.sensors import RHO_THETA_FEATURES

    app, panel = paper, paper.sensor_panel
    app.session.set_sensor(make_sensor(app.session.scenario, "perspective", 80.0))
    try:
        panel.sync()
        line = "the servo camera is the perspective one (fov 80 deg): " + RHO_THETA_FEATURES.definition
        assert panel.info.content.endswith(line) and "s = (rho [1], theta [rad])" in line, panel.info.content
        assert "(eq. 17)" not in panel.info.content
    finally:
        app.session.set_sensor(make_sensor(app.session.scenario, "omni"))
        panel.sync()
    assert panel.info.content.endswith("features: s = (n_x, n_y)/(a_p n_z) [1/m] (eq. 17)")


def test_sphere_live_then_paracatadioptric_goes_back_to_normal_ratio(paper):
    app, panel, s, page = paper, paper.sensor_panel, paper.session, FakePage()
    assert not panel.features.visible  # the paper's camera: its features are eq. 17's
    pick(app, panel.model, "unified", page)
    assert app.last_error is None and panel.features.visible
    assert panel.features.value == FEATURE_LABELS["normal_ratio"] and s.feature_units == NORMAL_RATIO_FEATURES
    for _ in range(5):
        s.step()
    pick(app, panel.features, FEATURE_LABELS["sphere"], page)
    page.answer("Switch and clear the recording")  # a new recording: asked first
    assert app.last_error is None and s.scenario.feature_set == "sphere"
    assert s.feature_units == SPHERE_FEATURES and panel.features.value == FEATURE_LABELS["sphere"]
    traj = s.trajectory()
    assert len(traj.t) == 0 and "3 features per line, not 2" in traj.events[0]  # a new recording, and why
    assert "h = n/|n|" in panel.info.content
    for _ in range(20):
        s.step()
    norms = s.recent("error_norm", 20)
    assert norms[-1] < norms[0]  # the servo runs on the sphere features
    chart = types.SimpleNamespace(client_id=424242, gui=app.server.gui)
    app.plots.attach(chart)
    app.plots.update(s)
    errors = app.plots.charts(chart.client_id)["errors"]
    assert len(errors.series) == 1 + 3 * len(s.scenario.lines) and errors.title.startswith("feature errors s - s* [1]")
    assert [x["label"] for x in errors.series[1:4]] == ["e1x", "e1y", "e1z"]

    pick(app, panel.model, "hyperbolic", page)  # the sphere features stay with a hyperbolic mirror
    assert app.last_error is None and s.scenario.feature_set == "sphere" and panel.features.visible

    pick(app, panel.model, "paracatadioptric", page)
    page.answer("Switch and clear the recording")  # 3 features per line -> 2
    assert app.last_error is None and s.scenario.feature_set == "normal_ratio"
    assert s.feature_units == PARACATADIOPTRIC_FEATURES.with_a_p(s.scenario.camera.a_p) and not panel.features.visible
    assert page.notes[-1].title == "Features: normal ratio (n_x, n_y)/n_z" and "sphere" in page.notes[-1].body
    app.plots.update(s)
    errors = app.plots.charts(chart.client_id)["errors"]
    assert len(errors.series) == 1 + 2 * len(s.scenario.lines) and "[1/m]" in errors.title
    app.plots.detach(chart)


def test_a_change_of_the_features_per_line_asks_before_it_clears_the_recording(paper):
    """The features dropdown (normal ratio -> sphere) and a camera model that changes the number of
    features per line (sphere -> paracatadioptric) start a new recording: asked first, as the
    servo-camera switch is (they cleared the recording unasked); Cancel shows the session's again."""
    app, panel, s, page = paper, paper.sensor_panel, paper.session, FakePage()
    pick(app, panel.model, "unified", page)  # the same k: at once
    assert not page.open_modals() and model_of(s.scenario.camera) == "unified"
    for _ in range(5):
        s.step()
    pick(app, panel.features, FEATURE_LABELS["sphere"], page)
    (modal,) = page.open_modals()
    assert modal.title == "Switch the features?" and "5 steps" in modal.text
    assert s.state().recorded == 5 and s.scenario.feature_set == "normal_ratio"
    page.answer("Cancel")
    assert panel.features.value == FEATURE_LABELS["normal_ratio"] and s.state().recorded == 5
    pick(app, panel.features, FEATURE_LABELS["sphere"], page)
    page.answer("Switch and clear the recording")
    assert s.scenario.feature_set == "sphere" and s.state().recorded == 0
    assert panel.features.value == FEATURE_LABELS["sphere"]
    for _ in range(5):
        s.step()
    pick(app, panel.model, "paracatadioptric", page)
    (modal,) = page.open_modals()
    assert modal.title == "Change the camera model?" and s.state().recorded == 5
    page.answer("Cancel")
    assert model_of(s.scenario.camera) == "unified" and panel.model.value == "unified"
    assert panel.features.value == FEATURE_LABELS["sphere"] and s.state().recorded == 5
    pick(app, panel.model, "hyperbolic", page)  # the sphere features stay: the same k, at once
    assert not page.open_modals() and s.state().recorded == 5 and model_of(s.scenario.camera) == "hyperbolic"
    pick(app, panel.model, "paracatadioptric", page)
    page.answer("Switch and clear the recording")
    assert model_of(s.scenario.camera) == "paracatadioptric" and s.scenario.feature_set == "normal_ratio"
    assert s.state().recorded == 0 and app.last_error is None and not page.refusals()


def test_the_dropdown_follows_uploads_and_presets(paper):
    app, panel = paper, paper.sensor_panel
    d = Scenario.paper().to_dict()
    d["version"] = 2
    d["camera"] = {"model": "hyperbolic", "d": 0.1, "p": 0.025, "feature_set": "sphere"}
    upload = viser.UploadedFile(name="sphere.json", content=json.dumps(d).encode())
    app._guard(app._uploaded)(types.SimpleNamespace(client=None, target=types.SimpleNamespace(value=upload)))
    assert app.last_error is None and app.session.scenario.feature_set == "sphere"
    assert panel.features.value == FEATURE_LABELS["sphere"] and panel.features.visible
    assert panel.model.value == "hyperbolic"
    app._load(Scenario.paper())  # what "Load preset" does
    assert panel.features.value == FEATURE_LABELS["normal_ratio"] and not panel.features.visible


def test_a_refused_feature_change_keeps_the_session(paper, monkeypatch):
    app, panel, page = paper, paper.sensor_panel, FakeClient()
    pick(app, panel.model, "unified", page)
    before = app.session.scenario

    def refuse(**_: object) -> None:
        raise ScenarioError("camera.feature_set", "refused for the test")

    monkeypatch.setattr(app.session, "update", refuse)
    pick(app, panel.features, FEATURE_LABELS["sphere"], page)
    assert app.last_error == "camera.feature_set: refused for the test"
    assert page.notes[-1] == ("Refused: features unchanged", app.last_error)
    assert app.session.scenario is before and panel.features.value == FEATURE_LABELS["normal_ratio"]


def test_with_the_perspective_servo_camera_the_pick_waits_for_the_omni_camera(paper):
    app, panel, s, page = paper, paper.sensor_panel, paper.session, FakeClient()
    pick(app, panel.model, "unified", page)
    app.servo_camera.value = "perspective"
    app._camera_changed(types.SimpleNamespace(client=None))
    for _ in range(3):
        s.step()
    pick(app, panel.features, FEATURE_LABELS["sphere"], page)
    assert app.last_error is None and s.scenario.feature_set == "sphere"
    assert s.feature_units == RHO_THETA_FEATURES and s.state().recorded == 3  # (rho, theta): nothing changed
    app.servo_camera.value = "omni"
    app._camera_changed(types.SimpleNamespace(client=None))
    assert s.feature_units == SPHERE_FEATURES and s.state().recorded == 0  # the omni camera's h, a new recording


def test_new_pages_start_on_the_camera_view_only_while_the_features_are_tracked(paper):
    """Choosing tracked features turns every page and each new page to the camera view (the
    tracker's image); back on analytic features new pages start with the schematic image again
    (they kept the camera view for ever), the open ones keep what they show."""
    app = paper
    assert app.pages.initial_view == "schematic"
    app.session.update(feature_source="tracked")
    app.camera_view.sync()
    assert app.pages.initial_view == "camera"
    app.session.update(feature_source="analytic")
    app.camera_view.sync()
    assert app.pages.initial_view == "schematic"
