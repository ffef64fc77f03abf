"""The app's server side with a sphere-feature scenario: upload, servo, plots (series and units),
image overlays (trails from the normals), downloads; bad feature sets refused in one line."""

from __future__ import annotations

import json
import types

import numpy as np
import pytest
import viser

from paraservo_viz import Scenario
from paraservo_viz.app import AppConfig, ServoApp
from paraservo_viz.app.figures_download import figures_pdf
from paraservo_viz.app.plots import chart_data
from paraservo_viz.export import export_bytes
from paraservo_viz.sensors import PARACATADIOPTRIC_FEATURES, RHO_THETA_FEATURES, SPHERE_FEATURES


@pytest.fixture(scope="module")
def app():
    a = ServoApp(AppConfig(port=0, render_without_clients=True)).start()
    yield a
    a.stop()


def _upload(app, camera: dict, name: str = "sphere.json") -> None:
    d = Scenario.paper().to_dict()
    d["version"] = 2
    d["camera"] = camera
    d["noise"]["pixels"] = 0.0
    content = json.dumps(d).encode()
    event = types.SimpleNamespace(
        client=None, target=types.SimpleNamespace(value=viser.UploadedFile(name=name, content=content))
    )
    app.last_error = None
    app._guard(app._uploaded)(event)


def test_a_sphere_scenario_runs_in_the_app_with_its_plots_images_and_downloads(app):
    _upload(app, {"model": "unified", "xi": 0.8, "feature_set": "sphere"})
    s = app.session
    assert app.last_error is None and s.scenario.feature_set == "sphere"
    assert s.sensor.feature_units == SPHERE_FEATURES
    for _ in range(30):
        s.step()
    page = types.SimpleNamespace(client_id=987654, gui=app.server.gui)  # a browser's charts (in the server GUI)
    app.plots.attach(page)
    app.plots.update(s)  # new charts: other series, other units
    assert app.plots.features == SPHERE_FEATURES
    charts = app.plots.charts(page.client_id)
    errors, norm = charts["errors"], charts["norm"]
    assert errors.title == "feature errors s - s* [1] (Fig. 5)" and norm.title == "|s - s*| [1] (log scale)"
    labels = [series["label"] for series in errors.series]
    assert labels[:4] == ["t [s]", "e1x", "e1y", "e1z"] and len(labels) == 10
    assert [series.get("dash") for series in errors.series[1:4]] == [None, (5, 4), (1, 3)]
    assert len(errors.data) == 10 and np.array_equal(errors.data[3], chart_data(s)["errors"][3])
    data = chart_data(s)
    assert len(data["errors"]) == 1 + 9 and np.array_equal(data["errors"][9], s.trajectory().error[:, 8])
    img = app.render(s.state())
    assert img.shape == (800, 800, 3) and img.std() > 1
    assert app.render_perspective(s.state()).shape == (800, 800, 3)
    assert figures_pdf(s).startswith(b"%PDF")
    csv = export_bytes(s.trajectory(), "csv", s.scenario)
    assert b"e3_z" in csv.splitlines()[0] and len(csv.splitlines()) == 31
    app.plots.detach(page)


def test_the_plots_follow_the_sensors_features(app):
    _upload(app, {"p": 0.025})  # the paper's camera
    s = app.session
    for _ in range(5):
        s.step()
    app.plots.update(s)
    paper_units = PARACATADIOPTRIC_FEATURES.with_a_p(s.scenario.camera.a_p)
    assert app.plots.features == paper_units
    app.servo_camera.value = "perspective"
    app._camera_changed(types.SimpleNamespace(client=None))
    for _ in range(5):
        s.step()
    app.plots.update(s)
    assert app.plots.features.parts == (paper_units, RHO_THETA_FEATURES)  # one recording, two units
    page = types.SimpleNamespace(client_id=987655, gui=app.server.gui)
    app.plots.attach(page)
    title = app.plots.charts(page.client_id)["errors"].title
    assert title == "feature errors s - s* [x/rho: 1/m or 1, y/theta: 1/m or rad] (Fig. 5)"
    app.plots.detach(page)
    assert app.render(s.state()).std() > 1  # trails of both parts, from their normals
    app.servo_camera.value = "omni"
    app._camera_changed(types.SimpleNamespace(client=None))


@pytest.mark.parametrize(
    "camera, words",
    [
        (
            {"model": "unified", "xi": 0.8, "feature_set": "cube"},
            "camera.feature_set: must be one of normal_ratio, sphere",
        ),
        ({"model": "paracatadioptric", "p": 0.025, "feature_set": "sphere"}, "needs a unified or hyperbolic camera"),
    ],
)
def test_bad_feature_sets_are_refused_and_the_session_is_kept(app, camera, words):
    before = app.session.scenario
    _upload(app, camera, "bad.json")
    assert app.last_error and "\n" not in app.last_error and words in app.last_error and "bad.json" in app.last_error
    assert app.session.scenario is before
