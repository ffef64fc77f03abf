"""A target you can grab (issue 20): undo of the last target change (a drag is one change), the
view that frames the scene, the gizmo sized to it, the desired pose drawn as the camera."""

import types
from pathlib import Path

import numpy as np
import pytest
from run_async import run_async

from paraservo_viz.app import AppConfig, ServoApp
from paraservo_viz.app.scene import gizmo_scale, scene_points, scene_view
from paraservo_viz.app.target import TargetHistory
from paraservo_viz.core.se3 import pose_to_matrix
from paraservo_viz.errors import ParaservoError

ROOT = Path(__file__).resolve().parents[2]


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


def test_a_drag_from_grab_to_release_is_one_change_however_slow_its_messages():
    """A busy page's gizmo messages come > 1 s apart: between viser's grab and release of one page
    they are one change; a move handled just after the release (viser's thread pool) still is; the
    next grab is a new change; pages' drags are told apart by their client."""
    t = [0.0]
    h = TargetHistory(clock=lambda: t[0])
    h.drag_phase("start", 7)
    for i in range(5):
        t[0] += 1.5
        h.before_change(np.full(6, float(i)), continuous=True, key=7)
    h.drag_phase("end", 7)
    t[0] += 0.1
    h.before_change(np.full(6, 5.0), continuous=True, key=7)  # a last move handled after the release
    assert len(h) == 1
    h.drag_phase("start", 7)
    t[0] += 2.0
    h.before_change(np.full(6, 6.0), continuous=True, key=7)
    assert len(h) == 2 and h.undo()[0] == 6.0 and h.undo()[0] == 0.0


def test_the_gizmo_grab_and_release_reach_the_history_through_viser(app):
    """The scene's async phase callback and the drag callback, driven as viser does (phase start,
    updates seconds apart, end): one undo takes the whole drag back."""
    r1 = np.array([0.12, 0.1, 1.1, 0.39, 0.39, 0.39])
    app._set_desired(r1)
    app.targets.clear()
    gizmo = app.scene.gizmo
    client = types.SimpleNamespace(client_id=3)
    clock = [100.0]
    app.targets._clock = lambda: clock[0]
    try:

        def event(phase):
            return types.SimpleNamespace(phase=phase, client=client, client_id=3, target=gizmo)

        run_async(app.scene._gizmo_phase(event("start")))
        app.scene._gizmo_moved(event("start"))  # a grab moves nothing
        assert len(app.targets) == 0
        for i in range(4):
            clock[0] += 2.0
            m = pose_to_matrix(r1)
            m[:3, 3] += [0.01 * (i + 1), 0.0, 0.0]
            app._desired_dragged(m, client)
        run_async(app.scene._gizmo_phase(event("end")))
        assert len(app.targets) == 1
        app._undo_target(types.SimpleNamespace(client=None))
        np.testing.assert_allclose(app.session.scenario.desired_pose, r1, atol=1e-12)
    finally:
        app.targets._clock = __import__("time").monotonic


def test_the_view_frames_the_scene_and_the_gizmo_is_sized_to_it(app, paper):
    pts = scene_points(paper)
    pos, look = scene_view(pts)
    assert np.all(pts.min(axis=0) <= look) and np.all(look <= pts.max(axis=0))
    d = np.linalg.norm(np.subtract(pos, look))
    assert 3.0 <= d <= 6.0 and pos[2] < look[2]  # above the lines (the viewer's up is -Z)
    assert gizmo_scale(pts) == pytest.approx(0.15 * np.linalg.norm(np.ptp(pts, axis=0)))
    assert app.scene.gizmo.scale > 0.25  # larger than before (0.25 m)
    assert app.scene.ghost_body.scale == app.scene.ghost.scale == app.scene.sensor_scale  # the camera, ghosted


def test_the_sensor_is_drawn_true_size_or_enlarged_never_over_its_target(app, paper):
    """The "sensor in 3D" choice: true size, or enlarged as far as the sensor at the start and its ghost at
    the target do not overlap (the app starts so: x2 for the paper, where x5 hid the target); an
    arm is drawn with a true-size sensor (an enlarged one hid the wrist), and back without one
    "enlarged" follows the scene."""
    from paraservo_viz.app.scene import enlarged_scale, sensor_radius
    from paraservo_viz.scenario.scenario_file import load_scenario

    app._load(paper)
    k = enlarged_scale(paper)
    assert k == 2.0 and app.sensor_scale.value == k and app.scene.sensor_scale == k
    start, target = scene_points(paper)[:2]
    assert 2 * k * sensor_radius(paper) <= np.linalg.norm(start - target)  # no overlap
    assert 2 * (k + 1) * sensor_radius(paper) > 0.9 * np.linalg.norm(start - target)  # the largest such
    (click,) = app.sensor_drawn._impl.update_cb
    app.sensor_drawn.value = "true size"
    click(types.SimpleNamespace(client=None, target=app.sensor_drawn))
    assert app.sensor_scale.value == 1.0 and app.scene.sensor_scale == 1.0
    app.sensor_drawn.value = "enlarged"
    click(types.SimpleNamespace(client=None, target=app.sensor_drawn))
    assert app.scene.sensor_scale == k
    robot = load_scenario(ROOT / "assets" / "robot_scenario.json")
    app._load(robot)
    assert enlarged_scale(robot) == 1.0 and app.scene.sensor_scale == 1.0
    app._load(paper)
    assert app.scene.sensor_scale == k
