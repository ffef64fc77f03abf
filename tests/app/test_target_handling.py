"""A target you can grab (issue 20): undo of the last target change (a drag is one change), the
view that frames the scene, the gizmo sized to it, the desired pose drawn as the camera."""

import types

import numpy as np
import pytest

from paraservo_viz.app import AppConfig, ServoApp
from paraservo_viz.app.scene import gizmo_scale, scene_points, scene_view
from paraservo_viz.app.target import TargetHistory
from paraservo_viz.core.se3 import pose_to_matrix
from paraservo_viz.errors import ParaservoError


@pytest.fixture(scope="module")
def app():
    a = ServoApp(AppConfig(port=0))  # not started: the test drives the callbacks
    yield a
    a.server.stop()


def test_undo_goes_back_one_change_at_a_time_and_a_drag_is_one_change(app):
    r0 = app.session.scenario.desired_pose.copy()
    r1 = np.array([0.12, 0.1, 1.1, 0.39, 0.39, 0.39])
    app._set_desired(r1)
    start = pose_to_matrix(r1)
    for i in range(5):  # a drag: five gizmo messages in quick succession
        m = start.copy()
        m[:3, 3] += [0.002 * (i + 1), 0.0, 0.0]
        app._desired_dragged(m, None)
    assert not np.allclose(app.session.scenario.desired_pose, r1)
    none = types.SimpleNamespace(client=None)
    app._undo_target(none)
    np.testing.assert_allclose(app.session.scenario.desired_pose, r1, atol=1e-12)  # the whole drag undone
    app._undo_target(none)
    np.testing.assert_allclose(app.session.scenario.desired_pose, r0, atol=1e-12)
    with pytest.raises(ParaservoError, match="undo: no earlier target"):
        app._undo_target(none)
    np.testing.assert_allclose(app.desired_t.value, np.round(r0[:3], 6))  # the controls follow


def test_history_depth_and_gap():
    t = [0.0]
    h = TargetHistory(clock=lambda: t[0])
    for i in range(30):
        t[0] += 1.0
        h.before_change(np.full(6, float(i)))
    assert len(h) == 20 and h.undo()[0] == 29.0
    h.before_change(np.zeros(6), continuous=True)
    t[0] += 0.1
    h.before_change(np.ones(6), continuous=True)  # the same drag: not remembered
    assert h.undo()[0] == 0.0


def test_the_view_frames_the_scene_and_the_gizmo_is_sized_to_it(app, paper):
    pts = scene_points(paper)
    pos, look = scene_view(pts)
    assert np.all(pts.min(axis=0) <= look) and np.all(look <= pts.max(axis=0))
    d = np.linalg.norm(np.subtract(pos, look))
    assert 3.0 <= d <= 6.0 and pos[2] < look[2]  # above the lines (the viewer's up is -Z)
    assert gizmo_scale(pts) == pytest.approx(0.15 * np.linalg.norm(np.ptp(pts, axis=0)))
    assert app.scene.gizmo.scale > 0.25  # larger than before (0.25 m)
    assert app.scene.ghost_body.scale == app.scene.ghost.scale == app.scene.sensor_scale  # the camera, ghosted
