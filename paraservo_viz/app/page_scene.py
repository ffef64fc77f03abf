"""The 3D view per browser (issue 20): each page's moving nodes, updated at that page's own rate.

The static scene (lines, boards, world frame, grid, the sensor's mirror and body meshes, the arm's
meshes, the desired ghost and its gizmo) is shared: ``server.scene``, sent once to every page.
What the servo moves is each page's own (viser 1.1.1's per-client scene, ``client.scene``): the
camera frame (the shared mirror and body hang from it), the trajectory, the interpretation planes,
the mirror curves and the arm's joint frames (the shared link meshes hang from them). A page's node
has the shared node's name, so it shadows it for that page alone; until a page has its own nodes
(made at its first 3D update, :data:`~.servo_app.CONNECT_QUIET_S` after it connects) it shows the
shared ones, which are set to the present when its websocket opens (so its replay carries them).

Each page updates at its own "3D view updates [Hz]" (:mod:`.page_display`): a page at 1 Hz gets
about one 3D update a second, whatever another page's 10 Hz. What moves is computed once per
state for all the pages due in a pass (:meth:`~.scene.Scene3D.moving`, :meth:`~.robot_panel.RobotPanel.links`);
a page costs only its own messages. The gizmo stays shared: it is the one target's handle, a drag
in any page moves it for all (viser sends its pose to the other pages), and the ghost follows it
in every page as soon as the image that shows the new target went out.
"""

from __future__ import annotations

import collections
from collections.abc import Callable

import numpy as np
import viser

from ..live.session import SessionState
from .page_display import PageDisplay, PageDisplays, pushed
from .robot_panel import Links, RobotPanel
from .scene import Moving, MovingNodes, Scene3D

#: how many of a page's last 3D update times are kept (the browser tests read them)
KEPT_TIMES = 64


class PageScene:
    """One page's own moving nodes (made at its first update) and its 3D updates: ``updates``
    counts them, ``times`` holds the last :data:`KEPT_TIMES` (``time.perf_counter`` [s])."""

    def __init__(self, client: viser.ClientHandle, scene: Scene3D) -> None:
        self.client, self.scene = client, scene
        self.nodes: MovingNodes | None = None
        #: the arm's joint frames of this page (by name; they shadow the shared arm's)
        self.link_frames: dict[str, viser.FrameHandle] = {}
        self._links_drawn: int | None = None
        self.revision = -1
        self.last = -float("inf")
        self.updates = 0
        self.times: collections.deque[float] = collections.deque(maxlen=KEPT_TIMES)

    def due(self, revision: int, now: float, hz: float, force: bool) -> bool:
        """Whether this page's 3D view is updated now: at its rate ``hz`` when the state changed,
        or at once (``force``: a display change, a new scene)."""
        return force or self.nodes is None or (revision != self.revision and now - self.last >= 1.0 / hz)

    def update(self, moving: Moving, links: Links | None, revision: int, now: float) -> None:
        """This page's nodes at ``moving`` and ``links`` (made again for a new scene or arm)."""
        with self.client.atomic():
            if self.nodes is None or self.nodes.generation != moving.generation:
                if self.nodes is not None:
                    self.nodes.remove()
                self.nodes = MovingNodes(self.client.scene, self.scene, *moving.camera)
                self.nodes.generation = moving.generation
            self.nodes.apply(moving)
            self._update_links(links)
        self.revision, self.last = revision, now
        self.updates += 1
        self.times.append(now)

    def _update_links(self, links: Links | None) -> None:
        drawn = None if links is None else links.drawn
        if drawn != self._links_drawn:
            for name, frame in self.link_frames.items():  # a parent's removal removes its children
                if name.rsplit("/", 1)[0] not in self.link_frames:
                    frame.remove()
            self.link_frames, self._links_drawn = {}, drawn
            if links is not None:  # parents first: no anchor is made for a frame of the arm
                for name in sorted(links.names, key=lambda n: n.count("/")):
                    self.link_frames[name] = self.client.scene.add_frame(name, show_axes=False)
        if links is not None:
            for name, (wxyz, pos) in zip(links.names, links.poses):
                frame = self.link_frames[name]
                frame.wxyz, frame.position = wxyz, pos


class PageScenes:
    """The viewer's side: :meth:`tick` updates the pages whose rate is due.

    ``positions()``: the camera centres to draw [m] (the session's, decimated); ``shared_hz``: with
    no page attached, the shared nodes are updated at this rate (the app's
    ``render_without_clients`` mode: tests and benches without a browser), None: never."""

    def __init__(
        self,
        pages: PageDisplays,
        scene: Scene3D,
        robot: RobotPanel,
        positions: Callable[[], np.ndarray],
        shared_hz: float | None = None,
    ) -> None:
        self.pages, self.scene, self.robot, self.positions = pages, scene, robot, positions
        self.shared_hz = shared_hz
        self._shared_last = -float("inf")
        self._shared_revision = -1

    def tick(self, state: SessionState, now: float, force: bool = False) -> int:
        """Update every page that is due (:meth:`PageScene.due`); returns how many were."""
        pages = self.pages.pages()
        if not pages:
            return self._shared_tick(state, now, force)
        due: list[PageDisplay] = []
        for p in pages:
            if p.scene is None:
                p.scene = PageScene(p.client, self.scene)
            if p.scene.due(state.revision, now, float(p.scene_rate.value), force):
                due.append(p)
        if not due:
            return 0
        moving = self.scene.moving(state, self.positions())  # once for all the pages due
        links = self.robot.links(state)
        for p in due:
            assert p.scene is not None
            pushed(p.scene.update, moving, links, state.revision, now)
        return len(due)

    def _shared_tick(self, state: SessionState, now: float, force: bool) -> int:
        if self.shared_hz is None:
            return 0
        due = force or (state.revision != self._shared_revision and now - self._shared_last >= 1.0 / self.shared_hz)
        if not due:
            return 0
        self.show_present(state)
        self._shared_last, self._shared_revision = now, state.revision
        return 1

    def show_present(self, state: SessionState) -> None:
        """The shared nodes at ``state``: what a page shows before its own (a new page's replay)."""
        self.scene.update(state, self.positions())
        self.robot.update(state)
