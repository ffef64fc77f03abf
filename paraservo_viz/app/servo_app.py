"""The viser app: :class:`ServoApp`, the GUI, its callbacks and the viewer loop.

``ServoApp`` wires a :class:`~paraservo_viz.live.session.ServoSession` (the servo, shared by every
browser) to a viser server: the 3D scene (:mod:`.scene`), the live omnidirectional image, the
controls and the live plots (:mod:`.plots`). A viewer thread draws at ``AppConfig.image_fps``;
the servo loop runs in its own thread, so a slow browser never slows the servo.
Every GUI callback is guarded: bad input gives a visible one-line message, never a traceback,
and the running session is left as it was.
"""

from __future__ import annotations

import functools
import logging
import threading
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import PurePath
from typing import Any

import numpy as np
import viser

from ..control import INTERACTION_MODES, AdaptiveGain
from ..core.se3 import matrix_to_pose
from ..errors import ParaservoError
from ..imaging import make_sensor
from ..imaging.style import RenderStyle
from ..live.session import SPEED_RANGE, ServoSession, SessionState
from ..robot.urdf import MAX_URDF_BYTES
from ..scenario import Scenario, resolve_scenario, scenario_from_json
from ..scenario.scenario import FEATURE_SOURCES, MAX_FILE_BYTES, PAPER_DESIRED_POSE, check_pose
from ..sensors import CAMERAS, PerspectiveCamera, PerspectiveLineSensor
from .accepts import Choice, Flag, Number, Upload, Vector
from .announce import Announcer, markdown_literal
from .basin_panel import BasinPanel
from .camera_view import CameraView
from .config import GAIN_RANGE, NOISE_RANGE, PANEL_FONT_SCALE, AppConfig, presets
from .confirm import ask_first
from .controls import Controls, add_number_box, number_text
from .downloads import (
    CSV_ZIP,
    TRAJECTORY_FORMATS,
    download_figures,
    download_image,
    download_scenario,
    download_trajectory,
)
from .images import omni_image, perspective_image, status_markdown
from .page_display import DEFAULT_KEY, ImageKey, PageDisplays, Places, ignore_left_page_warnings
from .page_scene import PageScenes
from .plots import Plots, attach_when_caught_up
from .robot_panel import RobotPanel
from .scene import (
    MAX_TRAJECTORY_POINTS,
    SENSOR_DRAWN,
    SENSOR_SCALE_RANGE,
    Scene3D,
    enlarged_scale,
    frame_client,
)
from .sensor_panel import MODELS, SensorPanel
from .target import TargetHistory
from .urls import app_url

log = logging.getLogger("paraservo_viz.app")
#: [s] no 3D updates for this long after a page connects (see ServoApp._client_connected)
CONNECT_QUIET_S = 2.0
ENLARGED_HINT = "enlarged: as large as drawn without covering its target or a line (with an arm: true size)"


class ServoApp:
    """The running app: ``app = ServoApp(AppConfig()); app.start(); ...; app.stop()``."""

    def __init__(self, config: AppConfig = AppConfig(), scenario: Scenario | None = None) -> None:
        self.config = config
        ignore_left_page_warnings()
        sc = scenario if scenario is not None else resolve_scenario(config.scenario)
        self.session = ServoSession(sc, run_ends=config.run_ends)
        self.server = viser.ViserServer(host=config.host, port=config.port, verbose=False)
        self._preview = PageDisplays.make_preview(self.server.gui, sc.camera.image_size, config.jpeg_quality)
        self.style = RenderStyle(font_scale=PANEL_FONT_SCALE)  # each page's overlays: .page_display
        self._stop = threading.Event()
        self._wake = threading.Event()  # set by the GUI: draw the next image now, not at the next tick
        self._redraw = threading.Event()  # set by a display change: draw the images even if the state is the same
        self._viewer: threading.Thread | None = None
        self._lock = threading.Lock()  # guards the GUI mirror of the scenario (no feedback loops)
        self.frames_sent = 0
        self._scene_revision = -1
        self._plot_revision = -1
        self.last_error: str | None = None
        # Every control is checked on the server (.controls): whatever a page or a raw websocket sends.
        self.controls = Controls(self._sync_gui, self._wake.set, lambda line: setattr(self, "last_error", line))
        self.controls.install(self.server.gui)
        self._quiet_until = 0.0  # perf_counter time until which the 3D view is not updated
        self.targets = TargetHistory()  # for "undo target change"
        self.announcer = Announcer(lambda title, body, colour: self._notify(None, title, body, colour))
        self.server.gui.configure_theme(control_width="large", dark_mode=True, show_share_button=False)
        sc = self.session.scenario
        self._start_scale = enlarged_scale(sc) if config.sensor_scale is None else config.sensor_scale
        self.scene = Scene3D(
            self.server, sc, self._desired_dragged, self._start_scale, on_drag_phase=self.targets.drag_phase
        )
        self._build_gui(sc)
        self.server.on_client_connect(self._client_connected)
        self.server._websock_server.on_client_connect(self._page_opened)  # its websocket: before its replay
        self.server.on_client_disconnect(self.plots.detach)
        self.server.on_client_disconnect(self.pages.detach)
        self.server.on_client_disconnect(self.controls.forget)
        self.server.on_client_disconnect(self.robot.joint_plots.detach)

    # ---- lifecycle ----------------------------------------------------------------------------
    @property
    def port(self) -> int:
        return self.server.get_port()

    @property
    def url(self) -> str:
        return app_url(self.config.host, self.port)

    def start(self) -> ServoApp:
        self.session.start_loop()
        if self.config.autostart:
            self.session.run()
        self._viewer = threading.Thread(target=self._view_loop, name="viewer", daemon=True)
        self._viewer.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        self._wake.set()
        self.basin.shutdown()
        self.session.stop_loop()
        if self._viewer is not None:
            self._viewer.join(2.0)
        self.server.stop()
        self.robot.shutdown()

    # ---- guarded callbacks --------------------------------------------------------------------
    def _notify(self, client: viser.ClientHandle | None, title: str, body: str, color: str = "red") -> None:
        targets = [client] if client is not None else list(self.server.get_clients().values())
        for c in targets:
            try:
                c.add_notification(title, body, auto_close_seconds=8.0, color=color)
            except Exception:  # a client that just left
                log.debug("notification to a gone client", exc_info=True)

    def _guard(self, fn: Callable[..., Any], refused: str = "Refused") -> Callable[..., Any]:
        """Wrap a GUI callback: ParaservoError -> visible one-line message titled ``refused``;
        anything else is logged. The viewer is woken up to show the effect at once."""

        @functools.wraps(fn)
        def wrapper(event: Any) -> None:
            client = getattr(event, "client", None)
            try:
                fn(event)
                self._wake.set()
            except ParaservoError as exc:
                self.last_error = str(exc)
                self._notify(client, refused, str(exc))
                self._sync_gui()
            except Exception as exc:
                log.exception("callback %s failed", fn.__name__)
                self.last_error = f"internal error: {type(exc).__name__}: {exc}"
                self._notify(client, "Internal error", f"{type(exc).__name__}: {exc} (details in the log)")
                self._sync_gui()

        return wrapper

    # ---- GUI ----------------------------------------------------------------------------------
    def _build_gui(self, sc: Scenario) -> None:
        gui = self.server.gui
        g = self._guard
        # the camera image's renderer and the tracked overlay (issue 21); each page chooses its view
        self.camera_view = CameraView(self.session, lambda tracked: self.pages.follow_tracked(tracked))  # pages: below
        self.status = gui.add_markdown("starting...")  # each page's image above it, its no-GPU hint below
        with gui.add_folder("Servo"):
            self.run_button = gui.add_button("Run", color="green", icon=viser.Icon.PLAYER_PLAY)
            self.pause_button = gui.add_button("Pause", icon=viser.Icon.PLAYER_PAUSE)
            self.step_button = gui.add_button("Step", icon=viser.Icon.PLAYER_TRACK_NEXT)
            self.reset_button = gui.add_button("Reset", color="red", icon=viser.Icon.REFRESH)
            self.restart_button = gui.add_button("Restart from current pose")
            self.speed = gui.add_slider(
                "speed (x real time)", min=SPEED_RANGE[0], max=SPEED_RANGE[1], step=0.1, initial_value=1.0
            )
        with gui.add_folder("Control law"):
            self.gain = gui.add_slider(
                "gain lambda [1/s]", min=GAIN_RANGE[0], max=GAIN_RANGE[1], step=0.05, initial_value=0.5
            )
            self.adaptive = gui.add_checkbox("adaptive gain (vpAdaptiveGain)", False)
            self.mode = gui.add_dropdown("interaction matrix", INTERACTION_MODES, initial_value="current")
            self.vmax = add_number_box(gui, "max |v|", "m/s", 0.0, 0.0, 10.0, "0 = off")
            self.wmax = add_number_box(gui, "max |w|", "rad/s", 0.0, 0.0, 10.0, "0 = off")
        with gui.add_folder("Sensor") as sensor_folder:
            self.noise = gui.add_slider(
                "noise [px]", min=NOISE_RANGE[0], max=NOISE_RANGE[1], step=0.1, initial_value=1.0
            )
            self.source = gui.add_dropdown("features from", FEATURE_SOURCES, initial_value=FEATURE_SOURCES[0])
            self.servo_camera = gui.add_dropdown("servo camera", CAMERAS, initial_value="omni")
            self.fov = gui.add_slider("perspective fov [deg]", min=40.0, max=170.0, step=1.0, initial_value=100.0)
            note = lambda c, t, b: self._notify(c, t, b, "yellow")  # noqa: E731
            self.sensor_panel = SensorPanel(gui, self.session, self._camera_model_changed, g, self._confirm, note)
            self.camera_view.add_tracker_panel(self.server, g, self._notify, self._frame_view)
        with gui.add_folder("Desired pose (cMo*)"):
            self.desired_t = gui.add_vector3("t* [m]", (0.0, 0.0, 1.0), step=0.01)
            self.desired_r = gui.add_vector3("theta u* [rad]", (0.0, 0.0, 0.0), step=0.01)
            self.desired_current = gui.add_button("desired = current")
            self.desired_paper = gui.add_button("desired = paper r_d")
            self.undo_target = gui.add_button("undo target change")
            self.reset_view = gui.add_button("reset view", hint="this page's 3D view back to one that frames the scene")
        with gui.add_folder("Scenario and export", expand_by_default=False):
            self.preset = gui.add_dropdown("preset", tuple(presets()), initial_value=tuple(presets())[0])
            self.load_preset = gui.add_button("Load preset")
            self.loaded = gui.add_markdown(f"loaded: {markdown_literal(sc.name)}")
            self.upload = gui.add_upload_button("Upload scenario (JSON)", mime_type="application/json")
            self.download_scenario = gui.add_button("Download scenario")
            self.export_format = gui.add_dropdown("trajectory format", TRAJECTORY_FORMATS, initial_value=CSV_ZIP)
            self.download = gui.add_button("Download trajectory")
            self.download_png = gui.add_button("Download image (PNG)")
            self.download_figures = gui.add_button("Download figures (PDF)")
        with gui.add_folder("Display", expand_by_default=False) as display_folder:
            gui.add_markdown("<small>The 3D view's content (all browsers):</small>")
            self.show_planes = gui.add_checkbox("interpretation planes", False)
            self.show_curves = gui.add_checkbox("line images on the mirror (S_p)", False)
            self.sensor_drawn = gui.add_button_group("sensor in 3D", SENSOR_DRAWN, hint=ENLARGED_HINT)
            self.sensor_scale = gui.add_slider(
                "sensor size in 3D (x, display only)", *SENSOR_SCALE_RANGE, step=1.0, initial_value=self._start_scale
            )
            gui.add_markdown("<small>The 3D view's rate, the image and the panels (this browser only):</small>")
        places = Places(self.status.order - 0.5, sensor_folder, self.fov.order, display_folder, self.status.order + 0.5)
        size = lambda: self.session.scenario.camera.image_size  # noqa: E731
        perspective = lambda: self.servo_camera.value == "perspective"  # noqa: E731
        self.pages = PageDisplays(
            size, self.config.jpeg_quality, places, self.controls, g, self._wake.set, perspective, self.config.scene_hz
        )
        self.pages.preview = self._preview  # what a new page shows until it has its own image
        self.plots = Plots(gui, len(sc.lines))
        with gui.add_folder("Robot", expand_by_default=False):
            self.robot = RobotPanel(self.server, self.session, self._load, self._confirm, g, self.controls)
        # each page's 3D view at its own rate (with no page, as the app's test mode: at scene_hz)
        positions = lambda: self.session.camera_positions(MAX_TRAJECTORY_POINTS)  # noqa: E731
        shared_hz = self.config.scene_hz if self.config.render_without_clients else None
        self.page_scenes = PageScenes(self.pages, self.scene, self.robot, positions, shared_hz)
        with gui.add_folder("Convergence basin", expand_by_default=False):
            self.basin = BasinPanel(gui, self.session, self._notify, self._guard, fov_deg=lambda: float(self.fov.value))

        self.run_button.on_click(g(lambda e: self.session.run()))
        self.pause_button.on_click(g(lambda e: self.session.pause()))
        self.step_button.on_click(g(lambda e: self.session.step()))
        self.reset_button.on_click(g(self._reset_clicked))
        restart = self.session.restart_from_current
        self.restart_button.on_click(g(lambda e: self._confirm(e, "Restart from this pose?", "Restart", restart)))
        c = self.controls  # what each control accepts and, for the session's, what applies it
        c.bind(self.speed, Number(*SPEED_RANGE, "x"), lambda e: self.session.set_speed(float(self.speed.value)))
        c.bind(self.gain, Number(lambda: self.gain.min, lambda: self.gain.max, "1/s"), self._law_changed)
        c.bind(self.adaptive, Flag(), self._law_changed)
        c.bind(self.mode, Choice(INTERACTION_MODES), self._law_changed)
        c.bind(self.vmax, apply=self._law_changed)  # a number box: it says what it accepts
        c.bind(self.wmax, apply=self._law_changed)
        c.bind(self.noise, Number(lambda: self.noise.min, lambda: self.noise.max, "px"), self._noise_changed)
        c.bind(self.source, Choice(FEATURE_SOURCES), lambda e: self.session.update(feature_source=self.source.value))
        c.bind(self.servo_camera, Choice(CAMERAS), self._camera_changed)
        c.bind(self.fov, Number(40.0, 170.0, "deg"), self._camera_changed)
        c.bind(self.desired_t, Vector(3, -1000.0, 1000.0, "m"), self._desired_typed)
        c.bind(self.desired_r, Vector(3, unit="rad", max_norm=np.pi), self._desired_typed)
        sp = self.sensor_panel  # its callbacks apply; the values are checked here first
        c.bind(sp.model, Choice(MODELS), title="Refused: camera unchanged")
        c.bind(sp.xi, Number(lambda: sp.xi.min, lambda: sp.xi.max), title="Refused: camera unchanged")
        c.bind(sp.d, title="Refused: camera unchanged")
        c.bind(sp.p, title="Refused: camera unchanged")
        c.bind(sp.features, Choice(lambda: sp.features.options), title="Refused: features unchanged")
        c.bind(self.preset, Choice(tuple(presets())))
        c.bind(self.upload, Upload(MAX_FILE_BYTES))
        c.bind(self.robot.upload, Upload(MAX_URDF_BYTES))
        c.bind(self.export_format, Choice(TRAJECTORY_FORMATS))
        for handle in (self.show_planes, self.show_curves):
            c.bind(handle, Flag())
        c.bind(self.sensor_scale, Number(*SENSOR_SCALE_RANGE, "x"))
        drawn = {SENSOR_DRAWN[0]: lambda: 1.0, SENSOR_DRAWN[1]: lambda: enlarged_scale(self.session.scenario)}
        self.sensor_drawn.on_click(g(lambda e: setattr(self.sensor_scale, "value", drawn[self.sensor_drawn.value]())))
        c.bind(self.basin.samples, Number(20, 1000))
        c.bind(self.basin.max_t)
        c.bind(self.basin.max_r)
        c.bind(self.basin.cameras, Choice(("both", *CAMERAS)))
        # the Robot folder (carrier, arm, limits, q0 sliders) and the buttons: what their widgets offer
        self.desired_current.on_click(g(lambda e: self._set_desired(matrix_to_pose(self.session.state().cMo))))
        self.desired_paper.on_click(g(lambda e: self._set_desired(np.array(PAPER_DESIRED_POSE))))
        self.load_preset.on_click(g(self._load_preset_clicked))
        self.undo_target.on_click(g(self._undo_target))
        self.reset_view.on_click(g(self._reset_view))
        self.upload.on_upload(self._guard(self._uploaded, refused="Refused: scenario not loaded"))
        self.download_scenario.on_click(g(lambda e: download_scenario(e, self.session)))
        self.download.on_click(g(lambda e: download_trajectory(e, self.session, self.export_format.value)))
        self.download_png.on_click(g(self._download_image))
        self.download_figures.on_click(g(lambda e: download_figures(e, self.session)))
        for handle in (self.show_planes, self.show_curves, self.sensor_scale):
            handle.on_update(g(self._display_changed))
        self._sync_gui()

    def _sync_gui(self) -> None:
        """Make the controls show the session's scenario (after a refusal, a load or a drag)."""
        with self._lock:
            sc = self.session.scenario
            law = sc.control
            adaptive = isinstance(law.gain, AdaptiveGain)
            if not adaptive:
                g = float(law.gain)
                self.gain.min, self.gain.max = min(GAIN_RANGE[0], g), max(GAIN_RANGE[1], g)
                self.gain.value = g
            self.adaptive.value = adaptive
            self.mode.value = law.interaction
            self.vmax.value = number_text(law.max_linear_speed or 0.0)
            self.wmax.value = number_text(law.max_angular_speed or 0.0)
            self.noise.max = max(NOISE_RANGE[1], sc.noise_px)
            self.noise.value = sc.noise_px
            self.source.value = sc.feature_source
            r = sc.desired_pose
            self.desired_t.value = tuple(round(float(v), 6) for v in r[:3])
            self.desired_r.value = tuple(round(float(v), 6) for v in r[3:])
            sensor = self.session.sensor
            if isinstance(sensor, PerspectiveLineSensor):
                self.servo_camera.value = "perspective"
                self.fov.value = float(sensor.camera.fov_deg)
            else:
                self.servo_camera.value = "omni"
            self.sensor_panel.sync()
            self.camera_view.sync()
            self.robot.sync()

    def _camera_model_changed(self) -> None:
        """The Sensor folder changed the camera model: the 3D view's mirror follows."""
        self.scene.build(self.session.scenario)
        self._scene_revision = -1

    def _law_changed(self, event: Any) -> None:
        current = self.session.scenario.control.gain
        gain: float | AdaptiveGain
        if self.adaptive.value:
            gain = current if isinstance(current, AdaptiveGain) else AdaptiveGain()
        elif event.target is self.gain or isinstance(current, AdaptiveGain):
            gain = float(self.gain.value)
        else:  # another control changed: the gain in force stays (the slider may lag behind it)
            gain = float(current)
        vmax, wmax = float(self.vmax.value), float(self.wmax.value)  # checked by self.controls
        law = replace(
            self.session.scenario.control,
            gain=gain,
            interaction=self.mode.value,
            max_linear_speed=vmax or None,
            max_angular_speed=wmax or None,
        )
        self.session.update(control=law)

    def _noise_changed(self, event: Any) -> None:
        self.session.update(noise_px=float(self.noise.value))  # checked by self.controls

    def perspective_camera(self) -> PerspectiveCamera:
        return PerspectiveCamera(fov_deg=float(self.fov.value), image_size=self.session.scenario.camera.image_size)

    def _camera_changed(self, event: Any) -> None:
        sensor = make_sensor(self.session.scenario, self.servo_camera.value, float(self.fov.value))

        def switch() -> None:
            self.session.set_sensor(sensor)
            self.sensor_panel.sync()  # its features line names the servo camera's
            self._display_changed(event)

        if sensor.features_per_line == self.session.sensor.features_per_line:  # the recording is kept
            switch()
        else:  # a new recording (other columns): ask first
            self._confirm(event, "Switch the servo camera?", "Switch", switch, cancel=self._sync_gui)

    def _desired_typed(self, event: Any) -> None:
        r = np.array([*self.desired_t.value, *self.desired_r.value], dtype=float)
        self._set_desired(r)

    def _set_desired(self, r: np.ndarray, remember: bool = True) -> None:
        r = check_pose(np.asarray(r, dtype=float), "desired pose")
        before = self.session.scenario.desired_pose
        self.session.update(desired_pose=r)
        if remember:
            self.targets.before_change(before)
        self.scene.set_gizmo(self.session.state().cdMo)
        self._sync_gui()

    def _desired_dragged(self, cdMo: np.ndarray, client: viser.ClientHandle | None) -> None:
        try:
            before = self.session.scenario.desired_pose
            self.session.update(desired_pose=matrix_to_pose(cdMo))
            key = client.client_id if client is not None else None
            self.targets.before_change(before, continuous=True, key=key)  # a drag is one change
            # The viewer pushes the image that shows the new target first and moves the ghost
            # at its next pass (see _view_loop).
            self._wake.set()
            self._sync_gui()
        except ParaservoError as exc:
            self.last_error = str(exc)
            self._notify(client, "Refused", str(exc))
            self.scene.set_gizmo(self.session.state().cdMo)
        except Exception as exc:
            log.exception("gizmo update failed")
            self._notify(client, "Internal error", f"{type(exc).__name__}: {exc}")

    def _reset_clicked(self, event: Any) -> None:
        self._confirm(event, "Reset the run?", "Reset", self.session.reset)

    def _confirm(
        self, event: Any, title: str, what: str, action: Callable[[], None], cancel: Callable[[], None] | None = None
    ) -> None:
        """``action()`` after the page's confirmation when the recording holds data (see :mod:`.confirm`)."""
        client = getattr(event, "client", None)
        ask_first(client, self.session.state().recorded, title, what, action, self._guard, cancel)

    def _undo_target(self, event: Any) -> None:
        r = self.targets.undo()
        if r is None:
            raise ParaservoError("undo: no earlier target (this run's target changes are all undone)")
        self._set_desired(r, remember=False)

    def _download_image(self, event: Any) -> None:
        """The image the asking page shows (its view and display settings) of the present state."""
        st = self.session.state()
        download_image(event, self.render(st, self.pages.key_of(event.client)), st.scenario.name, st.k)

    def _reset_view(self, event: Any) -> None:
        """The clicking page's view back to one that frames the scene."""
        if event.client is not None:
            self._frame_view(event.client)

    def _frame_view(self, client: viser.ClientHandle) -> None:
        frame_client(client, self.session.scenario)

    def _load(self, scenario: Scenario, source: str | None = None) -> None:
        """Load ``scenario`` (from the preset or file ``source``; the preset box and the line under it
        say which)."""
        old = self.session.scenario
        self.session.load_scenario(scenario)
        self.targets.clear()
        self.basin.forget()
        if (
            len(scenario.lines) != len(old.lines)
            or scenario.camera.image_size != old.camera.image_size
            or scenario.camera is not old.camera
        ):
            self.scene.build(scenario)
            self.plots.build(len(scenario.lines))
        else:
            self.scene.set_gizmo(self.session.state().cdMo)
        self.robot.build(scenario)
        if float(self.sensor_scale.value) == enlarged_scale(old):  # "enlarged" follows the scene (an arm: 1)
            self.sensor_scale.value = enlarged_scale(scenario)  # (runs _display_changed)
        self._sync_gui()
        if source in presets():
            self.preset.value = source
        arm = f", {markdown_literal(PurePath(scenario.robot.urdf).name)} arm" if scenario.robot is not None else ""
        name = markdown_literal(source or scenario.name)
        self.loaded.content = f"loaded: **{name}** ({len(scenario.lines)} lines{arm})"

    def _load_preset_clicked(self, event: Any) -> None:
        name = self.preset.value
        scenario = presets()[name]()
        self._confirm(event, f"Load the preset {name!r}?", "Load", lambda: self._load(scenario, name))

    def _uploaded(self, event: Any) -> None:
        f = event.target.value
        urdfs = self.robot.uploaded_urdfs()  # an uploaded scenario names no server file, but an uploaded URDF
        scenario = scenario_from_json(f.content, source=f.name, upload=True, urdfs=urdfs)  # before any question

        def load() -> None:
            self._load(scenario, f"{f.name} (uploaded)")
            self._notify(event.client, "Scenario loaded", f"{f.name}: {len(scenario.lines)} lines", color="green")

        self._confirm(event, "Load the uploaded scenario?", "Load", load)

    def _display_changed(self, event: Any) -> None:
        """A shared display setting (the 3D view's) or the servo camera changed."""
        self.scene.show_planes = bool(self.show_planes.value)
        self.scene.show_mirror_curves = bool(self.show_curves.value)
        self.scene.set_sensor_scale(float(self.sensor_scale.value))
        self.pages.follow_servo_camera()  # each page's perspective image, drawn again also while paused
        self._scene_revision = -1
        self._redraw.set()
        self._wake.set()

    async def _page_opened(self, connection: Any) -> None:
        """A page's websocket opened: no 3D updates while it applies the replay and draws its first
        frames (its tab shares the browser's software GPU with the others; see _client_connected).
        The shared 3D nodes are set to the present first: its replay shows it until its own come."""
        self._quiet_until = time.perf_counter() + CONNECT_QUIET_S
        try:
            self.page_scenes.show_present(self.session.state())
        except Exception:
            log.exception("3D view of a new page")

    def _client_connected(self, client: viser.ClientHandle) -> None:
        """A page opened or reloaded (viser calls this after its first camera message). The 3D view
        is not updated for :data:`CONNECT_QUIET_S`: in a browser without a GPU every tab's 3D frames
        share one (software) GPU process, and a new tab's first image waited for the others' frames."""
        self.controls.install(client.gui)  # its own controls (display, modal buttons) are checked first
        self.pages.attach(client)  # its own image, image style and layout (the viewer draws it at once)
        self._quiet_until = time.perf_counter() + CONNECT_QUIET_S
        self._frame_view(client)
        # its own charts and joint charts (with an arm), once it has read its replay (see .plots)
        attach_when_caught_up(client, self.server, (self.plots, self.robot.joint_plots))

    # ---- viewer -------------------------------------------------------------------------------
    def render(self, state: SessionState, key: ImageKey = DEFAULT_KEY) -> np.ndarray:
        """The image of a session state as a page with the choices ``key`` shows it: the schematic
        omnidirectional image with its overlays, or the camera image."""
        self.camera_view.sync()  # tracked features turn every page to the camera view
        if key.view != "schematic":
            return self.camera_view.render(state)
        style = replace(self.style, show_grid=key.grid, show_noise=key.noise, show_estimated=key.noise)
        return omni_image(self.session, state, style)

    def render_perspective(self, state: SessionState) -> np.ndarray:
        """What a perspective camera at the same pose sees (lost lines marked)."""
        return perspective_image(self.session, state, self.perspective_camera())

    def _view_loop(self) -> None:
        """Images at ``image_fps`` (each new session state, at once when the GUI wakes it up);
        each page's 3D view at its own "3D view updates" rate (.page_scene), the status line with
        any page's, and the plots at ``plot_hz``, by the clock (not by loop passes: a loaded viewer
        must not slow them)."""
        period = 1.0 / self.config.image_fps
        last_revision = -1
        last_cdMo: np.ndarray | None = None
        ghost_due = False  # the ghost follows a new target one pass after the image that shows it
        redrawn = False  # the image was drawn again for the pending full redraw (_scene_revision == -1)
        next_t = last_plot = time.perf_counter()
        while not self._stop.is_set():
            try:
                now = time.perf_counter()
                if not (self.config.render_without_clients or self.server.get_clients()):
                    self._scene_revision = -1  # nobody to draw for: everything again for the next page
                    self._stop.wait(0.1)
                    continue
                state = self.session.state()
                moved = False
                # a display change (asked explicitly: it may come while a new page's quiet pass
                # already redrew), a new page: once
                redraw = (self._scene_revision == -1 and not redrawn) or self._redraw.is_set()
                self._redraw.clear()
                redrawn = self._scene_revision == -1
                new = state.revision != last_revision or redraw
                if new or self.pages.any_dirty():  # every page, or those whose choices changed
                    last_revision = state.revision
                    self.announcer.announce(state)
                    drawn = self.pages.draw(new, state, self.render, self.render_perspective)
                    if not drawn and self.config.render_without_clients:
                        self.render(state)
                    self.frames_sent += 1
                    moved = last_cdMo is not None and not np.array_equal(state.cdMo, last_cdMo)
                    last_cdMo = state.cdMo
                # An image with a new target goes out at once (flush), and the ghost follows at
                # the next pass; the first such image goes alone, with no 3D update in its pass:
                # a browser without a GPU spends 60-150 ms per 3D frame and draws an image that
                # arrives with a 3D update only after that frame (bench/app_stream.py). During a
                # continuous drag the ghost and the 3D ticks keep following, one pass behind.
                was_due, ghost_due = ghost_due, moved
                if moved:
                    self.server.flush()
                if was_due:
                    self.scene.set_desired(state.cdMo)
                alone = moved and not was_due
                # The 3D scene, status and plots catch up with the last change at their next tick
                # (else a Pause or a Step that lands between two ticks would leave them stale).
                # A page that just connected gets its first images before any 3D update.
                if not alone and now >= self._quiet_until:
                    if self.page_scenes.tick(state, now, force=self._scene_revision == -1):
                        self.robot.update_table(state)
                        self.status.content = status_markdown(state, self.session.pose_error())
                    self._scene_revision = state.revision
                if self._plot_revision != state.revision and now - last_plot >= 1.0 / self.config.plot_hz:
                    last_plot = now
                    self.plots.update(self.session)
                    self.robot.joint_plots.update(self.session)
                    self._plot_revision = state.revision
            except Exception:
                log.exception("viewer error")  # keep drawing; the servo is unaffected
            next_t += period
            delay = next_t - time.perf_counter()
            if delay > 0 and self._wake.wait(delay):
                next_t = time.perf_counter()  # woken by the GUI: draw now, then keep the pace
            elif delay <= 0:
                next_t = time.perf_counter()
            self._wake.clear()
