"""The app's server side without a browser: uploads, refusals, camera switch, basin job."""

from __future__ import annotations

import copy
import json
import types
from pathlib import Path

import numpy as np
import pytest
import viser
from run_async import run_async

from paraservo_viz.app import AppConfig, ServoApp
from paraservo_viz.app.basin_panel import basin_job

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def app():
    a = ServoApp(AppConfig(port=0, render_without_clients=True)).start()
    yield a
    a.stop()


def _upload_event(name: str, content: bytes):
    return types.SimpleNamespace(
        client=None, target=types.SimpleNamespace(value=viser.UploadedFile(name=name, content=content))
    )


def test_bad_uploads_are_refused_and_the_session_is_kept(app):
    from bad_inputs import BAD, base, set_key

    s = app.session
    s.reset()
    for _ in range(7):
        s.step()
    before = s.state()
    guarded = app._guard(app._uploaded)
    bad_files = [b"{not json", b"\x00\x01garbage\xff", b" " * (2 << 20)]
    for change, _, _ in BAD:
        d = copy.deepcopy(base())
        set_key(d, *change)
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
    from paraservo_viz.sensors import OmniLineSensor
    from paraservo_viz.sensors.perspective import PerspectiveCamera, PerspectiveLineSensor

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
    img, summary = basin_job(
        paper.to_json(),
        {"samples": 20, "max_translation": 0.1, "max_rotation": 0.2, "cameras": ("omni",), "steps": 2500},
    )
    assert img.ndim == 3 and img.shape[2] == 3
    assert summary["omni / current"] > 0.8


def _client_event(target):
    """A GUI update as a browser sends it (the app ignores updates with client=None)."""
    return types.SimpleNamespace(client=object(), target=target)


def test_a_scenario_gain_beyond_the_slider_is_shown_and_kept(app):
    """An uploaded gain above the slider's range widens the slider (not clamped); changing
    another control of the law keeps the gain in force; loading a default scenario narrows it back."""
    from paraservo_viz.app import GAIN_RANGE
    from paraservo_viz.control import ControlLaw
    from paraservo_viz.scenario.scenario import Scenario

    s = app.session
    fast = Scenario.paper().replace(control=ControlLaw(gain=12.0), name="fast")
    app._guard(app._uploaded)(_upload_event("fast.json", fast.to_json().encode()))
    assert s.scenario.control.gain == 12.0
    assert app.gain.value == 12.0 and app.gain.max == 12.0
    app.mode.value = "mean"  # as a browser would: the dropdown changes, its callback runs
    app._guard(app._law_changed)(_client_event(app.mode))
    assert s.scenario.control.interaction == "mean" and s.scenario.control.gain == 12.0
    app.gain.value = 3.0
    app._guard(app._law_changed)(_client_event(app.gain))
    assert s.scenario.control.gain == 3.0
    app._load(Scenario.paper())
    assert (app.gain.min, app.gain.max) == GAIN_RANGE and app.gain.value == 0.5


def test_noise_box_refuses_values_out_of_the_slider_range(app):
    from paraservo_viz.scenario.scenario import Scenario

    app._load(Scenario.paper())
    s = app.session
    before = s.scenario
    app.last_error = None

    from viser._messages import GuiUpdateMessage

    def typed(value: float) -> None:  # what the number box beside the slider sends
        run_async(app.server.gui._handle_gui_updates(0, GuiUpdateMessage(app.noise._impl.uuid, {"value": value})))

    seconds, app.controls.typing_seconds = app.controls.typing_seconds, 0.0  # refused at once, not after a pause
    try:
        typed(40.0)
    finally:
        app.controls.typing_seconds = seconds
    assert "noise: must be in [0, 5] px, got 40" in app.last_error
    assert s.scenario is before and app.noise.value == 1.0  # the box shows the noise in force again
    app.noise.value = 2.5  # (no page connected: the handler stores it, the callback is the app's)
    app.controls.control(app.noise).apply(_client_event(app.noise))
    assert s.scenario.noise_px == 2.5
    # a scenario with more noise than the slider shows widens it
    app._load(Scenario.paper().replace(noise_px=8.0))
    assert app.noise.max == 8.0 and app.noise.value == 8.0
    app._load(Scenario.paper())
    assert app.noise.max == 5.0


def test_upload_refusal_says_the_scenario_was_not_loaded(app, monkeypatch):
    seen = []
    monkeypatch.setattr(app, "_notify", lambda client, title, body, color="red": seen.append((title, body)))
    (callback,) = app.upload._impl.update_cb  # what viser runs when a browser uploads
    callback(_upload_event("x.json", b"{oops"))
    assert seen and seen[-1][0] == "Refused: scenario not loaded" and seen[-1][1].startswith("x.json: ")


def test_sensor_scale_is_display_only(app):
    from paraservo_viz.scenario.scenario import Scenario

    app._load(Scenario.paper())
    st = app.session.state()
    app.sensor_scale.value = 10.0
    app._display_changed(_client_event(app.sensor_scale))
    a_p = app.session.scenario.camera.a_p
    assert app.scene.mirror.scale == 10.0 and app.scene.ghost.scale == 10.0
    assert app.scene.camera.axes_length == pytest.approx(30 * a_p)
    assert app.session.state().s_star is st.s_star or np.array_equal(app.session.state().s_star, st.s_star)
    np.testing.assert_array_equal(app.session.state().cMo, st.cMo)
    app.sensor_scale.value = 5.0
    app._display_changed(_client_event(app.sensor_scale))
    assert app.scene.mirror.scale == 5.0


def test_the_3d_rate_with_no_page_is_a_live_setting(app):
    """The 3D view's update rate is read by the viewer at every tick: with no page (this app's
    ``render_without_clients`` mode: the shared nodes, at ``PageScenes.shared_hz``, which is
    ``scene_hz``; each page's own rate: tests/browser/test_page_scene.py) at 2 Hz the scene is
    sent about twice a second while running, and at 10 Hz at once more often. Intervals between the
    next updates, not counts in a fixed time: a loaded machine slows the viewer's passes (and
    shifts each update within its pass by up to a pass), never to below the rate's period on average."""
    import time as _time

    from paraservo_viz.scenario.scenario import Scenario

    app._load(Scenario.paper())
    assert app.page_scenes.shared_hz == app.config.scene_hz
    calls: list[float] = []
    real = app.scene.update
    app.scene.update = lambda state, positions: (calls.append(_time.monotonic()), real(state, positions))

    def intervals(n: int) -> np.ndarray:
        """The intervals [s] between the next ``n`` scene updates after the first (which may
        catch up with a change)."""
        calls.clear()
        t0 = _time.monotonic()
        while len(calls) < n + 1:
            assert _time.monotonic() - t0 < 60.0, f"{len(calls)} scene updates in 60 s"
            _time.sleep(0.05)
        return np.diff(calls[1 : n + 1])

    try:
        app.page_scenes.shared_hz = 2.0
        app.session.run()
        slow = intervals(4)
        app.page_scenes.shared_hz = 10.0
        fast = intervals(7)
    finally:
        app.session.pause()
        app.scene.update = real
        app.page_scenes.shared_hz = app.config.scene_hz
    assert slow.mean() >= 0.375, slow  # about twice a second (0.5 s between the passes that send)
    assert np.median(fast) < 0.6 * slow.mean(), (slow, fast)  # the new rate, read at the next tick


def test_a_gizmo_drag_sends_its_image_before_touching_the_3d_scene(app, monkeypatch):
    """A browser without a GPU draws an image that comes with a 3D update only after the 3D frame
    it triggers (60-150 ms): the image with the new target goes out first, the ghost after."""
    import time as _time

    from paraservo_viz.scenario.scenario import Scenario

    app._load(Scenario.paper())
    _time.sleep(0.3)
    events: list = []
    render, set_desired, update, flush = app.render, app.scene.set_desired, app.scene.update, app.server.flush
    monkeypatch.setattr(app.server, "flush", lambda: (events.append(("flush", None)), flush())[1])
    monkeypatch.setattr(
        app, "render", lambda state, *a: (events.append(("image", state.cdMo.copy())), render(state, *a))[1]
    )
    monkeypatch.setattr(
        app.scene, "set_desired", lambda cdMo: (events.append(("ghost", np.array(cdMo))), set_desired(cdMo))
    )
    monkeypatch.setattr(
        app.scene,
        "update",
        lambda state, positions: (events.append(("scene", state.cdMo.copy())), update(state, positions)),
    )
    new = app.session.state().cdMo.copy()
    new[:3, 3] += [0.02, 0.0, 0.0]
    app._desired_dragged(new, None)
    deadline = _time.monotonic() + 5.0
    while _time.monotonic() < deadline and not any(k == "ghost" for k, _ in events):
        _time.sleep(0.01)
    monkeypatch.undo()  # before asserting: the viewer keeps running
    np.testing.assert_allclose(app.session.state().cdMo, new, atol=1e-12)
    first_new = next(i for i, (k, c) in enumerate(events) if c is not None and np.allclose(c, new, atol=1e-12))
    assert events[first_new][0] == "image", events[: first_new + 1]
    ghost = next(i for i, (k, _) in enumerate(events) if k == "ghost")
    assert ghost > first_new and np.allclose(events[ghost][1], new, atol=1e-12)
    # sent on its own: flushed before the ghost, with no other 3D update in between
    between = [k for k, _ in events[first_new + 1 : ghost]]
    assert "flush" in between and "scene" not in between, between


def test_the_scene_asks_for_no_shadow_maps(app):
    """Shadow maps were half of every 3D frame in a software-WebGL browser and show nothing here."""
    msgs = [
        m
        for m in app.server._websock_server._broadcast_buffer.message_from_id.values()
        if type(m).__name__ == "EnableLightsMessage"
    ]
    assert msgs and msgs[-1].enabled and msgs[-1].cast_shadow is False


def test_the_ghost_keeps_following_a_continuous_drag(app, monkeypatch):
    """A drag sends a new target at every mouse move: the ghost must follow during it (one viewer
    pass behind), not wait for the drag to stop."""
    import time as _time

    from paraservo_viz.scenario.scenario import Scenario

    app._load(Scenario.paper())
    _time.sleep(0.3)
    ghosts: list = []
    set_desired = app.scene.set_desired
    monkeypatch.setattr(app.scene, "set_desired", lambda cdMo: (ghosts.append(np.array(cdMo)), set_desired(cdMo)))
    start = app.session.state().cdMo.copy()
    for i in range(60):  # 0.6 s of drag at 100 updates/s
        new = start.copy()
        new[:3, 3] += [0.001 * (i + 1), 0.0, 0.0]
        app._desired_dragged(new, None)
        _time.sleep(0.01)
    during = len(ghosts)
    deadline = _time.monotonic() + 5.0
    while _time.monotonic() < deadline and not (ghosts and np.allclose(ghosts[-1], new, atol=1e-12)):
        _time.sleep(0.01)
    monkeypatch.undo()
    assert during >= 3, during
    np.testing.assert_allclose(ghosts[-1], new, atol=1e-12)


def test_a_typed_desired_pose_moves_the_gizmo_at_once_and_the_ghost_through_the_viewer(app, monkeypatch):
    """Set otherwise than by a drag, the gizmo is put at the new pose by the GUI callback and the
    ghost follows once, from the viewer, after the image that shows the new target."""
    import time as _time

    from paraservo_viz.app.scene import world_pose
    from paraservo_viz.scenario.scenario import Scenario

    app._load(Scenario.paper())
    _time.sleep(0.3)
    ghosts: list = []
    set_desired = app.scene.set_desired
    monkeypatch.setattr(app.scene, "set_desired", lambda cdMo: (ghosts.append(np.array(cdMo)), set_desired(cdMo)))
    app._set_desired(np.array([0.1, 0.1, 1.05, 0.3, 0.3, 0.3]))
    cdMo = app.session.state().cdMo
    wxyz, pos = world_pose(cdMo)
    np.testing.assert_allclose(app.scene.gizmo.position, pos, atol=1e-6)
    np.testing.assert_allclose(app.scene.gizmo.wxyz, wxyz, atol=1e-6)
    deadline = _time.monotonic() + 5.0
    while _time.monotonic() < deadline and not ghosts:
        _time.sleep(0.01)
    _time.sleep(0.2)
    monkeypatch.undo()
    assert len(ghosts) == 1 and np.allclose(ghosts[0], cdMo, atol=1e-12), ghosts
    np.testing.assert_allclose(app.scene.desired.position, pos, atol=1e-6)


def test_chart_data_starts_at_zero_and_keeps_its_columns_aligned(app):
    """The charts' columns come from one consistent read of the recording (issue 11: read one by
    one while the servo appended, they started at t = 0.36 s and the errors sat a few steps off)."""
    from paraservo_viz.app.plots import PLOT_POINTS, chart_data

    s = app.session
    s.reset()
    for _ in range(50):
        s.step()
    data = chart_data(s)
    t, e1x = data["errors"][0], data["errors"][1]
    assert t[0] == 0.0 and len(t) == 50 <= PLOT_POINTS
    rec = s.trajectory()
    assert np.array_equal(t, rec.t) and np.array_equal(e1x, rec.error[:, 0])
    assert all(np.array_equal(data[k][0], t) for k in ("v", "w", "norm"))


def test_joint_charts_are_the_recorded_q_and_qdot_with_their_limits_and_absent_for_the_free_camera():
    """Issue 15: the Robot folder's joint charts plot the recording's q and qdot columns against
    flat limit series (URDF lower/upper [rad], +-max velocity [rad/s]) drawn only when the data
    come near them (issue 20: 19 legend entries for the UR5e, now 7); the free camera has none."""
    from paraservo_viz.app.joint_plots import _series, _with_limits, joint_chart_data, near_limits
    from paraservo_viz.scenario.scenario_file import load_scenario

    a = ServoApp(AppConfig(port=0), scenario=load_scenario(ROOT / "assets" / "robot_scenario.json"))
    try:
        s, jp = a.session, a.robot.joint_plots
        assert jp.folder.visible and joint_chart_data(s, s.scenario.robot) is None  # nothing recorded yet
        for _ in range(60):
            s.step()
        arm = s.scenario.robot.arm
        data = joint_chart_data(s, s.scenario.robot)
        rec = s.trajectory()
        n = arm.n_joints
        # t, then each joint; its limits only when the data come near them (the UR5e here: never)
        assert data["near"] == {"q": ((False, False),) * n, "qdot": ((False, False),) * n}
        assert len(data["q"]) == len(data["qdot"]) == 1 + n
        t = data["q"][0]
        assert len(t) == 60 and np.array_equal(t, rec.t) and np.array_equal(data["qdot"][0], rec.t)
        for i in range(n):
            assert np.array_equal(data["q"][1 + i], rec.q[:, i]) and np.ptp(data["q"][1 + i]) > 0  # the joint moves
            assert np.array_equal(data["qdot"][1 + i], rec.qdot[:, i])
        # a joint near its upper limit: that limit drawn (a flat series), in the legend after the joint
        near = near_limits(np.array([[0.0, 0.95], [0.1, 0.97]]), np.array([-1.0, -1.0]), np.array([1.0, 1.0]))
        assert near == ((False, False), (False, True))
        cols = _with_limits(np.array([[0.0, 0.95], [0.1, 0.97]]), np.array([-1.0, -1.0]), np.array([1.0, 1.0]), near)
        assert len(cols) == 3 and np.all(cols[2] == 1.0)
        labels = [
            x["label"] for x in _series(s.scenario.robot, "q", False, ((False, False),) * (n - 1) + ((True, False),))
        ]
        assert labels[-2:] == [f"q{n} [rad]", f"q{n} min"] and len(labels) == 2 + n
        # the free camera: no data, the folder hidden; back to the arm: shown again
        a._load(s.scenario.replace(robot=None, initial_pose=s.scenario.initial_pose))
        s.step()
        s.step()
        assert joint_chart_data(s, s.scenario.robot) is None and not jp.folder.visible
        jp.update(s)  # the viewer's call is harmless without an arm
        a._load(load_scenario(ROOT / "assets" / "robot_scenario.json"))
        assert jp.folder.visible and jp.robot is s.scenario.robot
    finally:
        a.stop()


def test_the_basin_panel_refuses_an_arm_scenario(app):
    """The basin map runs the batch, which moves a free camera: with an arm scenario loaded the
    panel's button gives the one-line refusal and starts no job; the servo is untouched."""
    from paraservo_viz.scenario.scenario import Scenario

    robot = (ROOT / "assets" / "robot_scenario.json").read_bytes()
    app._guard(app._uploaded)(_upload_event("robot_scenario.json", robot))
    assert app.session.scenario.robot is not None
    k = app.session.state().k
    app.last_error = None
    app._guard(app.basin._start)(types.SimpleNamespace(client=None, target=app.basin.run))
    assert app.last_error.startswith("robot: batched runs (basin, sweep) move a free camera"), app.last_error
    assert app.basin._future is None and app.session.state().k == k
    app._guard(app._uploaded)(_upload_event("paper.json", Scenario.paper().to_json().encode()))
    assert app.session.scenario.robot is None


def test_a_load_hides_the_basin_map_of_the_previous_scenario(app):
    """A basin map is of the scenario it was run on: a load hides it, and a job that ends after
    the load is reported, not shown as this scenario's map."""
    from concurrent.futures import Future

    from paraservo_viz import Scenario
    from paraservo_viz.app.basin_panel import INTRO

    panel = app.basin
    chart = np.zeros((20, 30, 3), np.uint8)

    def finished() -> Future:
        f: Future = Future()
        f.set_result((chart, {"omni / current": 0.9}))
        return f

    panel._done(finished(), generation=panel._generation)  # a map of the present scenario
    assert panel.image.visible and panel.status.content == "success rate: omni / current 90%"
    started = panel._generation  # a job started now ...
    app._load(Scenario.paper().replace(noise_px=0.0))  # ... then another scenario is loaded
    assert not panel.image.visible and panel.status.content == INTRO
    panel._done(finished(), generation=started)  # ... and the job ends
    assert not panel.image.visible
    assert panel.status.content.startswith("a basin map of the previous scenario ended (not shown)")
    app._load(Scenario.paper())


def test_stopping_the_app_ends_a_running_basin_job_at_once():
    """The app's exit does not wait for a basin map still being drawn: its worker process and the
    pool's manager thread are ended, and the job's end (the stopped worker) is not reported."""
    a = ServoApp(AppConfig(port=0)).start()
    try:
        panel = a.basin
        panel.samples.value = 1000
        a.last_error = None
        a._guard(panel._start)(types.SimpleNamespace(client=None, target=panel.run))
        assert a.last_error is None and panel.busy
        status = panel.status.content
        pool = panel._pool
        manager = pool._executor_manager_thread
        processes = list(pool._processes.values())
    finally:
        a.stop()
    assert processes and not any(p.is_alive() for p in processes)
    assert not manager.is_alive()
    assert panel._future.done() and panel.status.content == status and not panel.image.visible


def test_an_uploaded_urdf_is_kept_in_a_folder_of_its_own_until_the_app_stops():
    """The Robot folder's upload: the arm is loaded from a private temporary folder, made at the
    first upload (an app that never gets one makes none) and removed when the app stops."""
    from paraservo_viz.app.robot_panel import UPLOADED
    from paraservo_viz.scenario import resolve_scenario

    a = ServoApp(AppConfig(port=0), resolve_scenario(str(ROOT / "assets" / "robot_scenario.json"))).start()
    try:
        assert a.robot._upload_dir is None
        a.last_error = None
        urdf = (ROOT / "assets" / "robots" / "ur5e.urdf").read_bytes()
        a._guard(a.robot._uploaded)(_upload_event("my_arm.urdf", urdf))
        assert a.last_error is None
        folder = a.robot._upload_dir
        path = Path(a.session.scenario.robot.urdf)  # in a folder of its own in there (checked before use)
        assert folder is not None and path.parent.parent == folder and path.name == "my_arm.urdf"
        assert path.read_bytes() == urdf
        assert a.robot.arm_name.value == UPLOADED
    finally:
        a.stop()
    assert not folder.exists()


def test_detaching_the_arm_gives_the_free_camera_its_start_again(app):
    """The ur5e comes with its example's placement, which moves the camera's start; back on a free
    camera the scene starts where it did before the arm (it stayed at the arm's start)."""
    from paraservo_viz import Scenario
    from paraservo_viz.app.robot_panel import ARM, FREE

    app._load(Scenario.paper())
    start = app.session.scenario.initial_pose.copy()
    try:
        app.robot.arm_name.value = "ur5e"
        app.robot.mode.value = ARM
        assert app.session.scenario.robot is not None
        assert not np.allclose(app.session.scenario.initial_pose, start)  # the example's start
        app.robot.mode.value = FREE
        assert app.session.scenario.robot is None
        np.testing.assert_array_equal(app.session.scenario.initial_pose, start)
    finally:
        app._load(Scenario.paper())


def test_the_q0_folder_is_shown_with_an_arm_only():
    """A free camera has no joints: no empty "q0 [rad]" folder (it showed one)."""
    from paraservo_viz import Scenario
    from paraservo_viz.scenario import resolve_scenario

    a = ServoApp(AppConfig(port=0), resolve_scenario(str(ROOT / "assets" / "robot_scenario.json"))).start()
    try:
        folder = a.robot._slider_folder
        assert folder._impl.props.visible and len(a.robot._sliders) == a.session.scenario.robot.arm.n_joints
        a._load(Scenario.paper())
        assert not folder._impl.props.visible and not a.robot._sliders
    finally:
        a.stop()


_BASIN_THEN_STOP = """
import os, pathlib, sys, time, types
from paraservo_viz.app import AppConfig, ServoApp
a = ServoApp(AppConfig(port=0)).start()
panel = a.basin
panel.samples.value = 20
panel.cameras.value = "omni"
a._guard(panel._start)(types.SimpleNamespace(client=None, target=panel.run))
t0 = time.monotonic()
while not panel._future.done() and time.monotonic() - t0 < 120:
    time.sleep(0.1)
assert a.last_error is None and panel._future.exception() is None
print("folders", len(list(pathlib.Path(os.environ["TMPDIR"]).glob("pymp-*"))), flush=True)
processes = list(panel._pool._processes.values())
a.stop()
print("alive", sum(p.is_alive() for p in processes), flush=True)
os._exit(0)  # as the app's exit (main.exit_now): none of this process's exit hooks
"""


def test_stopping_the_app_after_a_basin_map_leaves_no_temporary_folder(tmp_path):
    """The job process's sweep starts a forkserver, whose socket lives in a ``pymp-*`` folder that
    multiprocessing removes at the process's exit: an idle job process is let end on its own at the
    app's stop (a terminated one left the folder in /tmp after every app run that drew a map). In
    a process of its own, as ``python app.py``: a job process spawned by a process that already
    has a ``pymp-*`` folder (a test process) uses that one."""
    import os
    import subprocess
    import sys

    r = subprocess.run(
        [sys.executable, "-c", _BASIN_THEN_STOP],
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "TMPDIR": str(tmp_path)},
    )
    assert r.returncode == 0, r.stderr[-2000:]
    assert "folders 1" in r.stdout and "alive 0" in r.stdout, r.stdout  # the job made one; it ended
    assert list(tmp_path.glob("pymp-*")) == []


def test_viser_warnings_about_a_page_that_left_are_silenced_for_the_process():
    """A push or chart rebuild racing a page's detach made viser warn on the console (a message
    queued on a closed connection, handles already removed): the app installs the filters once,
    for the process (``warnings.catch_warnings`` around each push is not thread-safe)."""
    import warnings

    from paraservo_viz.app import AppConfig, ServoApp

    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        app = ServoApp(AppConfig(port=0))
        try:
            warnings.warn("Queued a GuiUpdateMessage on a closed connection (e.g. ...)", UserWarning, stacklevel=1)
            warnings.warn("Attempted to remove an already removed node", UserWarning, stacklevel=1)
            warnings.warn("another warning", UserWarning, stacklevel=1)
        finally:
            app.stop()
    assert [
        str(w.message)
        for w in seen
        if "another" in str(w.message) or "connection" in str(w.message) or "removed" in str(w.message)
    ] == ["another warning"]


def test_charts_of_a_new_recording_show_no_curves_of_the_old_one():
    """After a Reset (or a load: 0 recorded), the |e| and joint charts kept the old run's curves
    until two new steps were recorded; now they show the new start at once."""
    from paraservo_viz.app.joint_plots import start_data
    from paraservo_viz.scenario.scenario_file import load_scenario

    a = ServoApp(AppConfig(port=0), scenario=load_scenario(ROOT / "assets" / "robot_scenario.json"))
    page = types.SimpleNamespace(client_id=4343, gui=a.server.gui)
    try:
        s, jp = a.session, a.robot.joint_plots
        a.plots.attach(page)
        jp.attach(page)
        for _ in range(40):
            s.step()
        a.plots.update(s)
        jp.update(s)
        assert len(a.plots.charts(4343)["norm"].data[0]) == 40 and len(jp.charts(4343)["q"].data[0]) == 40
        s.reset()
        a.plots.update(s)
        jp.update(s)
        assert len(a.plots.charts(4343)["norm"].data[0]) == 2  # the placeholders
        start = start_data(s.scenario.robot)
        assert all(np.array_equal(c, w) for c, w in zip(jp.charts(4343)["q"].data, start["q"]))
    finally:
        a.plots.detach(page)
        jp.detach(page)
        a.stop()
