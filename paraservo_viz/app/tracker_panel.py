"""The tracker's initialisation in the app (feature source "tracked", issue 21 item 3).

At the start of a run the moving-edge tracker takes the model's prediction (the default; "all
lines from the model prediction" takes it again at the current pose). "Click two points on its
image" re-initialises one line from the user instead: the servo pauses, the camera image with the
tracked overlay appears in the 3D view as a board (a viser scene image, :data:`BOARD`) and the
page's view turns to face it; two clicks on the line's image there give two image points [px]
(the click's ray met with the board's plane), from which that line's tracker starts again
(:meth:`~paraservo_viz.imaging.tracker_sensor.TrackerRun.reinit_line`: the points' lifted rays fit
the normal, the arc grows along its edge in that image); the view then goes back (the button pressed
again cancels the pick). Other pages go
on as before (a pick is the page's own; the board is hidden when no page picks).

Board geometry: the image's width is :data:`BOARD_WIDTH_M` in the scene, its local x to the right
of the image and local y up; pixel (u, v) of a W x H image is at local
``x = (u / W - 1/2) w``, ``y = (1/2 - v / H) h`` (viser 1.1.1 draws a scene image's row 0 at local
-y: the board is sent flipped, so that it reads upright).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import viser
import viser.transforms as vtf

from ..errors import ParaservoError
from ..live.session import ServoSession

#: The board's scene name, width [m] and distance [m] from the world origin (away from any scene).
BOARD = "/tracker_pick"
BOARD_WIDTH_M = 1.0
BOARD_OFFSET_M = 40.0
#: Board frame in the world: local x (image right) = world +y, local y (image up) = world -z (the
#: app's up), normal local z = world -x (toward the page's view, which looks along +x at it).
BOARD_R = np.array([[0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
BOARD_CENTRE = np.array([BOARD_OFFSET_M, 0.0, 0.0])


def board_local(uv: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """Local board coordinates (x, y, 0) [m] of image pixels uv (..., 2) of a ``size`` (W, H) image."""
    W, H = size
    h = BOARD_WIDTH_M * H / W
    uv = np.asarray(uv, dtype=float)
    return np.stack([(uv[..., 0] / W - 0.5) * BOARD_WIDTH_M, (0.5 - uv[..., 1] / H) * h, 0.0 * uv[..., 0]], -1)


def board_pixel(origin: Any, direction: Any, size: tuple[int, int]) -> np.ndarray | None:
    """The image pixel (u, v) a click ray (world origin and direction) meets on the board, or None
    when the ray is parallel to it, points away, or meets it outside the image."""
    o = BOARD_R.T @ (np.asarray(origin, dtype=float) - BOARD_CENTRE)
    d = BOARD_R.T @ np.asarray(direction, dtype=float)
    if abs(d[2]) < 1e-12 or -o[2] / d[2] <= 0:
        return None
    p = o - (o[2] / d[2]) * d
    W, H = size
    h = BOARD_WIDTH_M * H / W
    uv = np.array([(p[0] / BOARD_WIDTH_M + 0.5) * W, (0.5 - p[1] / h) * H])
    return uv if (0 <= uv[0] <= W - 1 and 0 <= uv[1] <= H - 1) else None


@dataclass
class Pick:
    """A page's pick in progress: the line (index), the image it clicks on and the points so far."""

    line: int
    image: np.ndarray
    grey: np.ndarray
    points: list[np.ndarray] = field(default_factory=list)


class TrackerPanel:
    """The tracker's controls inside the Sensor folder (shown while the features are tracked)."""

    def __init__(
        self,
        server: viser.ViserServer,
        session: ServoSession,
        guard: Callable[..., Callable[[Any], None]],
        notify: Callable[[Any, str, str, str], None],
        overlay: Callable[[], tuple[np.ndarray, np.ndarray] | None],
        frame_view: Callable[[Any], None],
    ) -> None:
        """``overlay()``: (RGB tracked overlay, grey image it was drawn on) of the session's last
        measured step, None when it has none; ``frame_view(client)``: that page's view back to the scene."""
        gui = server.gui
        self.session = session
        self._notify = notify
        self._overlay = overlay
        self._frame_view = frame_view
        self.info = gui.add_markdown("")
        self.line = gui.add_dropdown("tracker: line", ("line 1",), initial_value="line 1")
        self.pick = gui.add_button("Click two points on its image", hint="re-initialise that line's tracker")
        self.model = gui.add_button("All lines from the model prediction")
        blank = np.zeros((2, 2, 3), np.uint8)
        wxyz = vtf.SO3.from_matrix(BOARD_R).wxyz
        self.board = server.scene.add_image(
            BOARD, blank, BOARD_WIDTH_M, BOARD_WIDTH_M, format="jpeg", wxyz=wxyz, position=BOARD_CENTRE, visible=False
        )
        self.picks: dict[int, Pick] = {}
        self.pick.on_click(guard(self._start, refused="Refused: no pick"))
        self.model.on_click(guard(self._from_model, refused="Refused: tracker unchanged"))
        self.board.on_click(guard(self._clicked, refused="Refused: point not taken"))
        self.sync()

    def _run(self, sensor: Any) -> Any:
        run = getattr(sensor, "run", None)
        if run is None:
            raise ParaservoError("tracker: the features are not tracked (Sensor > features from: tracked)")
        return run

    def _start(self, event: Any) -> None:
        client = event.client
        if client is None:
            return
        if self.picks.pop(client.client_id, None) is not None:  # pressed again: the pick is cancelled
            self._end(client)
            self.info.content = "pick cancelled"
            return
        self._run(self.session.sensor)
        self.session.pause()
        shown = self._overlay()
        if shown is None:
            raise ParaservoError("tracker: no tracked image yet (Step once)")
        image, grey = shown
        i = int(self.line.value.removeprefix("line ")) - 1
        self.picks[client.client_id] = Pick(i, image, grey)
        self._show_board(image)
        self._face_board(client, image.shape[1], image.shape[0])
        self.info.content = f"**click two points on line {i + 1}'s image** (in the 3D view; the button again cancels)"

    def _show_board(self, image: np.ndarray) -> None:
        H, W = image.shape[:2]
        self.board.render_height = BOARD_WIDTH_M * H / W
        self.board.image = np.ascontiguousarray(image[::-1])  # viser's scene image has row 0 at local -y
        self.board.visible = True

    @staticmethod
    def _face_board(client: Any, W: int, H: int) -> None:
        """The page's view square on the board, the whole image in view (its vertical fov)."""
        h = BOARD_WIDTH_M * H / W
        fov = float(getattr(client.camera, "fov", 1.0)) or 1.0
        aspect = float(getattr(client.camera, "aspect", 1.0)) or 1.0
        half = max(0.5 * h, 0.5 * BOARD_WIDTH_M / aspect)
        d = 1.15 * half / np.tan(0.5 * fov)
        normal = BOARD_R[:, 2]
        centre = BOARD_CENTRE + 0.2 * BOARD_WIDTH_M * BOARD_R[:, 0]  # the board left of the control panel
        client.camera.position = tuple(centre + d * normal)
        client.camera.look_at = tuple(centre)
        client.camera.up_direction = tuple(BOARD_R[:, 1])

    def _clicked(self, event: Any) -> None:
        client = event.client
        pick = self.picks.get(getattr(client, "client_id", -1))
        if pick is None:
            return
        H, W = pick.grey.shape[:2]
        uv = board_pixel(event.ray_origin, event.ray_direction, (W, H))
        if uv is None:
            raise ParaservoError("tracker: that click is outside the image")
        pick.points.append(uv)
        if len(pick.points) < 2:
            self.info.content = f"line {pick.line + 1}: point 1 at ({uv[0]:.0f}, {uv[1]:.0f}) px; **click a 2nd**"
            return
        del self.picks[client.client_id]
        try:
            good = self.session.adjust_sensor(lambda s: self._run(s).reinit_line(pick.line, pick.points, pick.grey))
        finally:
            self._end(client)
        self.info.content = f"line {pick.line + 1}: re-initialised from 2 points, {good} good sites"
        self._notify(client, f"Line {pick.line + 1}: tracker re-initialised", f"{good} good sites", "green")

    def _end(self, client: Any) -> None:
        self.board.visible = bool(self.picks)
        self._frame_view(client)

    def _from_model(self, event: Any) -> None:
        def again(sensor: Any) -> None:
            self._run(sensor).tracker = None  # the next measure starts from the model at the pose

        self.session.adjust_sensor(again)
        self.info.content = "every line: from the model's prediction at the current pose"

    def forget(self, client: Any) -> None:
        """A page left: its pick is dropped."""
        self.picks.pop(client.client_id, None)
        self.board.visible = bool(self.picks)

    def sync(self) -> None:
        """Shown while the features are tracked; one entry per line of the scenario."""
        sc = self.session.scenario
        tracked = sc.feature_source == "tracked"
        options = tuple(f"line {i + 1}" for i in range(len(sc.lines)))
        if tuple(self.line.options) != options:
            self.line.options = options
            self.line.value = options[0]
        for handle in (self.info, self.line, self.pick, self.model):
            handle.visible = tracked
