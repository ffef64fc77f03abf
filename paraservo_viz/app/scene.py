"""The 3D view: world, lines, the moving sensor, the desired ghost with its gizmo, the trajectory."""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import viser
import viser.transforms as vtf

from ..core.arcs import sample_visible_arc, segment_phi_range
from ..core.lines import closest_point
from ..core.se3 import inverse, pose_to_matrix
from ..imaging.mesh import camera_body_mesh, mirror_mesh, mirror_points, scene_quad_meshes, sensor_scale
from ..imaging.style import line_colors
from ..live.session import SessionState
from ..scenario import Scenario
from ..scenario.scene_config import scene_of

#: Half length [m] drawn of an infinite line.
LINE_HALF_LENGTH = 2.5
#: Camera centres read from the recording for the trajectory: at most this many, evenly spread
#: over the run (so that the cost does not grow with the recording)...
MAX_TRAJECTORY_POINTS = 2000
#: ... of which the 3D view draws at most this many, evenly spread along the path (:func:`along_path`).
DRAWN_TRAJECTORY_POINTS = 500
#: Opacity of a scenario's scene quads in 3D (walls and floors must not hide the lines and camera).
SCENE_OPACITY = 0.4


def world_pose(cMo: np.ndarray) -> tuple[tuple[float, float, float, float], tuple[float, float, float]]:
    """(wxyz, position) of the camera frame in the world: ``wMc = cMo^-1``."""
    wMc = inverse(cMo)
    wxyz = vtf.SO3.from_matrix(wMc[:3, :3]).wxyz
    return tuple(float(v) for v in wxyz), tuple(float(v) for v in wMc[:3, 3])  # type: ignore[return-value]


def vertex_colors(rgb: np.ndarray) -> np.ndarray:
    """sRGB uint8 colours -> the values to pass as per-vertex line colours.

    viser hands per-vertex line colours to three.js as linear RGB (a uniform colour is taken
    as sRGB and converted), so raw sRGB values render washed out (pastel) instead of the
    colours of the image. Converting them to linear first makes them render like a uniform
    colour of the same value.
    """
    c = np.asarray(rgb, dtype=float) / 255.0
    lin = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    return np.round(255.0 * lin).astype(np.uint8)


def line_segments_world(scenario: Scenario) -> np.ndarray:
    """(N, 2, 3) drawn end points of each line in the world frame [m]: a finite segment's own end
    points; an infinite (Pluecker) line +-LINE_HALF_LENGTH about its point closest to the world origin."""
    lines = scenario.lines
    P0 = closest_point(lines.n, lines.u)
    drawn = np.stack([P0 - LINE_HALF_LENGTH * lines.u, P0 + LINE_HALF_LENGTH * lines.u], axis=1)
    if lines.segments is not None:
        drawn = np.where(lines.finite[:, None, None], lines.segments, drawn)
    return drawn


def scene_points(scenario: Scenario) -> np.ndarray:
    """(M, 3) points [m] that the view must show: the camera's start and desired centres and each
    line's point closest to the world origin (a finite segment's end points)."""
    lines = scenario.lines
    pts = [inverse(pose_to_matrix(r))[:3, 3] for r in (scenario.initial_pose, scenario.desired_pose)]
    pts.append(closest_point(lines.n, lines.u).reshape(-1, 3))
    if lines.segments is not None:
        pts.append(lines.segments[lines.finite].reshape(-1, 3))
    return np.vstack(pts)


def _extent(points: np.ndarray) -> float:
    return float(np.linalg.norm(points.max(axis=0) - points.min(axis=0)))


def gizmo_scale(points: np.ndarray) -> float:
    """The gizmo's handle length [m]: 15 % of the scene's extent (the diagonal of the box of
    :func:`scene_points`), at least 0.3 m, so that its rings and arrows are easy to grab (the
    paper's scene: 0.4 m; the gizmo was 0.25 m)."""
    return max(0.3, 0.15 * _extent(points))


#: the sensor choices in 3D: its true size, or enlarged (:func:`enlarged_scale`)
SENSOR_DRAWN = ("true size", "enlarged")
#: the enlarged sensor and its target's ghost keep this fraction of their centres' distance apart
#: (no overlap), and the sensor reaches at most half way to the nearest line
ENLARGED_GAP = 0.9
#: the range of the "sensor size in 3D" slider
SENSOR_SCALE_RANGE = (1.0, 20.0)


def sensor_radius(scenario: Scenario) -> float:
    """The drawn sensor's bounding-sphere radius [m] at true size: half the diagonal of the box of
    its mirror (or lens) and camera body (the paper's: 0.13 m)."""
    cam = scenario.camera
    v = np.vstack([mirror_mesh(cam).vertices, camera_body_mesh(cam).vertices])
    return float(np.linalg.norm(v.max(axis=0) - v.min(axis=0)) / 2)


def enlarged_scale(scenario: Scenario) -> float:
    """The "enlarged" sensor scale k: the largest whole factor (1-20) at which the sensor drawn at
    the start and its ghost at the target do not overlap (2 k R <= ENLARGED_GAP d, d the distance
    of their centres, R :func:`sensor_radius`) and the sensor reaches at most half way to the
    nearest (infinite) line; 1 with an arm (its wrist is the sensor's size: an enlarged sensor
    hides it). The paper's scene: d = 0.57 m, R = 0.13 m -> 2."""
    if scenario.robot is not None:
        return 1.0
    centres = scene_points(scenario)[:2]  # start, target
    lines = scenario.lines
    p0 = closest_point(lines.n, lines.u)
    to_lines = min(float(np.linalg.norm(np.cross(c - p0, lines.u), axis=1).min()) for c in centres)
    r = sensor_radius(scenario)
    k = min(ENLARGED_GAP * float(np.linalg.norm(centres[0] - centres[1])) / (2 * r), 0.5 * to_lines / r)
    return float(np.clip(np.floor(k), *SENSOR_SCALE_RANGE))


def scene_view(points: np.ndarray) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """(camera position, look-at) [m] of a browser's view that frames :func:`scene_points`: their
    centre seen from a fixed direction above the lines (the viewer's up is -Z), at 1.6 times their
    extent (at least 3 m; the paper's scene: 4.3 m, as the app's start view)."""
    centre = (points.max(axis=0) + points.min(axis=0)) / 2
    direction = np.array([0.53, -0.63, -0.57])
    pos = centre + max(3.0, 1.6 * _extent(points)) * direction / np.linalg.norm(direction)
    return tuple(float(v) for v in pos), tuple(float(v) for v in centre)  # type: ignore[return-value]


def frame_client(client: viser.ClientHandle, scenario: Scenario) -> None:
    """A page's view set to one that frames the scenario (:func:`scene_view`), the app's up (-z)."""
    position, look_at = scene_view(scene_points(scenario))
    client.camera.position, client.camera.look_at = position, look_at
    client.camera.up_direction = (0.0, 0.0, -1.0)


def along_path(points: np.ndarray, n: int) -> np.ndarray:
    """At most ``n`` (>= 2) of ``points`` (k, 3) [m], in order, spread evenly along the path's length:
    for each of ``n - 1`` evenly spaced distances from 0 to the path's length, the first point at or
    past it, then the last point (so the first and the last are kept, and two kept points are at
    most one spacing plus one step of the path apart). All of them when there are ``n`` or fewer.

    The camera of a converging servo covers most of its path in the first seconds and then barely
    moves: points spread evenly over time put most of them where nothing moves."""
    if len(points) <= n:
        return points
    with np.errstate(over="ignore", invalid="ignore"):
        length = np.concatenate(([0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))))
    if not np.isfinite(length[-1]):  # a camera flown off beyond float range: evenly over time
        return points[np.linspace(0, len(points) - 1, n).astype(int)]
    kept = np.searchsorted(length, np.linspace(0.0, length[-1], n - 1))
    return points[np.unique(np.append(kept, len(points) - 1))]


class Scene3D:
    """Handles of the 3D scene; :meth:`update` moves what the servo moved."""

    def __init__(
        self,
        server: viser.ViserServer,
        scenario: Scenario,
        on_desired_drag: Callable[[np.ndarray, viser.ClientHandle | None], None],
        sensor_scale: float = 1.0,
        on_drag_phase: Callable[[str, int | None], None] | None = None,
    ) -> None:
        self.server = server
        #: Display-only magnification of the sensor (mirror, body, ghost, frame axes) about its
        #: focus: the paper's mirror (a_p = 5 cm) is a few pixels wide beside metre-long lines.
        self.sensor_scale = float(sensor_scale)
        self._on_desired_drag = on_desired_drag
        self._on_drag_phase = on_drag_phase
        self.show_planes = False
        self.show_mirror_curves = False
        sc = server.scene
        # no environment map: viser's default one froze a page for ~7 s after it connected and could
        # raise "Minified React error #185" under a 30 Hz image stream (seen in headless Chromium)
        sc.configure_environment_map(None)
        # No shadow maps: nothing here needs them, and in a browser without a GPU they cost half
        # of every 3D frame (128 -> 62 ms per frame in headless Chromium, bench/app_stream.py).
        sc.configure_default_lights(enabled=True, cast_shadow=False)
        sc.add_light_ambient("/light/ambient", intensity=1.2)
        sc.add_light_directional("/light/key", intensity=2.0, position=(2.0, -2.0, 3.0))
        # The camera body sits on the mirror's +Z side and the paper's lines lie along +Z: shown
        # "camera above, lines on the floor" by making -Z the viewer's up.
        sc.set_up_direction("-z")
        sc.add_frame("/world", axes_length=0.25, axes_radius=0.006)
        sc.add_grid("/ground", width=6.0, height=6.0, cell_size=0.25, section_size=1.0, position=(0.0, 0.0, 0.7))
        self._handles: list = []
        #: bumped at each build: a page's own nodes are made again (:mod:`.page_scene`)
        self.generation = 0
        # build() runs in GUI callbacks (preset, upload) while the viewer thread calls update():
        # without this lock update() can hit handles build() has just removed.
        self._lock = threading.RLock()
        self.build(scenario)

    def build(self, scenario: Scenario) -> None:
        """(Re)create everything that depends on the scenario."""
        with self._lock:
            self._build(scenario)

    def _build(self, scenario: Scenario) -> None:
        for h in self._handles:
            if h.name.count("/") == 1:  # removing a node removes its children
                h.remove()
        sc = self.server.scene
        cam = scenario.camera
        colors = line_colors(len(scenario.lines))
        segs = line_segments_world(scenario)
        self.lines = sc.add_line_segments(
            "/lines",
            points=segs.astype(np.float32),
            colors=np.repeat(vertex_colors(colors)[:, None, :], 2, axis=1),
            thickness=4.0,
            thickness_units="screen",
        )
        wxyz, pos = world_pose(pose_to_matrix(scenario.initial_pose))
        size = sensor_scale(cam)  # a_p for the paper's mirror
        self._a_p = size
        self._segments = segs
        self._colors = colors
        self.generation += 1
        #: the shared moving nodes: what a page shows until it has its own (:mod:`.page_scene`)
        self.shared = MovingNodes(sc, self, wxyz, pos)
        self.camera, self.trajectory, self.planes, self.curves = (
            self.shared.camera,
            self.shared.trajectory,
            self.shared.planes,
            self.shared.curves,
        )
        mirror = mirror_mesh(cam)
        body = camera_body_mesh(cam)
        self.mirror = sc.add_mesh_trimesh("/camera/mirror", mirror)
        self.body = sc.add_mesh_trimesh("/camera/body", body)
        dwxyz, dpos = world_pose(pose_to_matrix(scenario.desired_pose))
        self.desired = sc.add_frame(
            "/desired", axes_length=3 * size, axes_radius=0.06 * size, wxyz=dwxyz, position=dpos
        )
        # the desired pose drawn as the camera itself (mirror + body), ghosted
        self.ghost = sc.add_mesh_simple(
            "/desired/ghost", mirror.vertices, mirror.faces, color=(120, 220, 140), opacity=0.35, side="double"
        )
        self.ghost_body = sc.add_mesh_simple(
            "/desired/ghost_body", body.vertices, body.faces, color=(120, 220, 140), opacity=0.3, side="double"
        )
        self.gizmo = sc.add_transform_controls(
            "/desired_gizmo", scale=gizmo_scale(scene_points(scenario)), wxyz=dwxyz, position=dpos, depth_test=False
        )
        self.gizmo.on_update(self._gizmo_phase)  # async: on the event loop, in the messages' order
        self.gizmo.on_update(self._gizmo_moved)
        self.scene_quads = self._add_scene(scenario)
        self._handles = [
            *([self.scene_quads] if self.scene_quads is not None else []),
            self.lines,
            self.camera,
            self.mirror,
            self.body,
            self.desired,
            self.ghost,
            self.ghost_body,
            self.gizmo,
            self.trajectory,
            self.planes,
            self.curves,
        ]
        #: what the 3D view shows of the camera model (the browser test reads it)
        self.mirror_vertices = int(len(mirror.vertices))
        self._apply_sensor_scale()

    def _add_scene(self, scenario: Scenario) -> viser.FrameHandle | None:
        """A scenario with a ``scene`` key (explicit quads or "auto"): its quads, translucent, one
        mesh per grey level (:func:`~paraservo_viz.imaging.mesh.scene_quad_meshes`) under one node."""
        if scenario.scene is None:
            return None
        sc = self.server.scene
        root = sc.add_frame("/scene_quads", show_axes=False)
        for i, (grey, vertices, faces) in enumerate(scene_quad_meshes(scene_of(scenario))):
            sc.add_mesh_simple(
                f"/scene_quads/grey_{i}",
                vertices.astype(np.float32),
                faces,
                color=(max(grey, 40),) * 3,  # the darkest still shows on the dark background
                opacity=SCENE_OPACITY,
                side="double",
                flat_shading=True,
                cast_shadow=False,
                receive_shadow=False,
            )
        return root

    def set_sensor_scale(self, scale: float) -> None:
        """Draw the sensor ``scale`` times its size (display only; the focus stays where it is)."""
        with self._lock:
            if float(scale) != self.sensor_scale:
                self.sensor_scale = float(scale)
                self._apply_sensor_scale()

    def _apply_sensor_scale(self) -> None:
        k = self.sensor_scale
        with self.server.atomic():
            for h in (self.mirror, self.body, self.ghost, self.ghost_body):
                h.scale = k
            self.camera.axes_length, self.camera.axes_radius = self.camera_axes()
            self.desired.axes_length, self.desired.axes_radius = 3 * self._a_p * k, 0.06 * self._a_p * k

    def camera_axes(self) -> tuple[float, float]:
        """(length, radius) [m] of the camera frame's axes at the sensor scale in force."""
        return 3 * self._a_p * self.sensor_scale, 0.1 * self._a_p * self.sensor_scale

    async def _gizmo_phase(self, event: viser.TransformControlsEvent) -> None:
        """A grab (``start``) or release (``end``) of the gizmo by a page, reported before any of the
        drag's moves is handled (they run in viser's thread pool, where a move could overtake a grab)."""
        if event.phase != "update" and self._on_drag_phase is not None:
            self._on_drag_phase(event.phase, event.client_id)

    def _gizmo_moved(self, event: viser.TransformControlsEvent) -> None:
        if event.phase != "update":  # a grab or release: at the pose of the move around it
            return
        wMcd = np.eye(4)
        wMcd[:3, :3] = vtf.SO3(np.asarray(event.target.wxyz, dtype=float)).as_matrix()
        wMcd[:3, 3] = np.asarray(event.target.position, dtype=float)
        self._on_desired_drag(inverse(wMcd), event.client)

    def set_desired(self, cdMo: np.ndarray) -> None:
        """Move the desired frame and its ghost (the viewer does, after the image that shows it)."""
        wxyz, pos = world_pose(cdMo)
        with self._lock, self.server.atomic():
            self.desired.wxyz, self.desired.position = wxyz, pos

    def set_gizmo(self, cdMo: np.ndarray) -> None:
        """Put the gizmo at a desired pose set otherwise than by dragging it (typed, preset,
        refused drag); the ghost follows through the viewer."""
        wxyz, pos = world_pose(cdMo)
        with self._lock:
            self.gizmo.wxyz, self.gizmo.position = wxyz, pos

    def moving(self, state: SessionState, positions: np.ndarray) -> Moving:
        """What moves at ``state`` (``positions``: the camera centres so far [m]), computed once for
        every page that shows it."""
        with self._lock:
            wxyz, pos = world_pose(state.cMo)
            pts = along_path(positions, DRAWN_TRAJECTORY_POINTS) if len(positions) >= 2 else np.array([pos, pos])
            planes = self._planes(np.asarray(pos)) if self.show_planes else None
            curves = self._curves(state) if self.show_mirror_curves else None
            # positions may be a subsample: its length says little; (k, recorded) says what it holds
            key = (state.k, state.recorded)
            return Moving(self.generation, (wxyz, pos), key, np.asarray(pts, float), planes, curves)

    def update(self, state: SessionState, positions: np.ndarray) -> None:
        """The shared nodes (what a page shows before its own, :mod:`.page_scene`) at ``state``:
        the sensor, the trajectory, the optional overlays and the desired frame."""
        m = self.moving(state, positions)
        with self._lock, self.server.atomic():
            if m.generation == self.generation:
                self.shared.apply(m)
            self.desired.wxyz, self.desired.position = world_pose(state.cdMo)

    def _planes(self, centre: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Interpretation planes (eq. 7): the triangle focus - line end points, per line
        (vertices [m], faces)."""
        N = len(self._segments)
        verts = np.concatenate([np.repeat(centre[None], N, 0)[:, None], self._segments], axis=1).reshape(-1, 3)
        faces = np.arange(3 * N).reshape(N, 3)
        return verts.astype(np.float32), faces.astype(np.uint32)

    def _curves(self, state: SessionState) -> tuple[np.ndarray, np.ndarray] | None:
        """The line images on the mirror surface (S_p, Fig. 1): mirror points a_p d/(1 + d_z) (any
        camera's mirror or lens: :func:`~paraservo_viz.imaging.mesh.mirror_points`); (segments [m],
        colours), None when no line is seen."""
        sc = state.scenario
        n_c, u_c = sc.lines.in_camera(state.cMo)
        ends = sc.lines.segments_in(state.cMo)
        pr = None if ends is None else segment_phi_range(n_c, u_c, ends[:, 0], ends[:, 1])
        rays, mask = sample_visible_arc(sc.camera, n_c, u_c, 96, pr)
        pts = mirror_points(sc.camera, rays)
        segs, cols = [], []
        for i in range(len(pts)):
            if mask[i].any():
                p = pts[i][mask[i]]
                segs.append(np.stack([p[:-1], p[1:]], axis=1))
                cols.append(np.repeat(vertex_colors(self._colors[i])[None, None], len(p) - 1, 0).repeat(2, 1))
        if not segs:
            return None
        return np.concatenate(segs).astype(np.float32), np.concatenate(cols).astype(np.uint8)


@dataclass(frozen=True)
class Moving:
    """What the servo moves in the 3D view at one state (:meth:`Scene3D.moving`): the camera's
    (wxyz, position) in the world, the trajectory (its key and points [m]), the interpretation
    planes and the mirror curves (None: not shown / none seen), for the scene ``generation``."""

    generation: int
    camera: tuple[tuple[float, ...], tuple[float, ...]]
    trajectory_key: tuple[int, int]
    trajectory: np.ndarray
    planes: tuple[np.ndarray, np.ndarray] | None
    curves: tuple[np.ndarray, np.ndarray] | None


class MovingNodes:
    """The nodes the servo moves, in one scene scope: ``server.scene`` (shared) or a page's own
    ``client.scene`` (:mod:`.page_scene`). A page's nodes have the shared ones' names, so they
    shadow them for that page alone (viser 1.1.1: a client-scoped node shadows the server's of the
    same name; the server's children of ``/camera``, the mirror and the body, hang from whichever
    variant the page shows)."""

    def __init__(self, api: viser.SceneApi, scene: Scene3D, wxyz: Any = (1, 0, 0, 0), pos: Any = (0, 0, 0)) -> None:
        length, radius = scene.camera_axes()
        self.scene = scene
        self.generation = scene.generation
        self.camera = api.add_frame("/camera", axes_length=length, axes_radius=radius, wxyz=wxyz, position=pos)
        # segments: one per pair of points, so the line passes through every point sent (viser's
        # client samples the spline at ``segments + 1`` evenly spaced parameters, 21 by default:
        # 2000 points were drawn as 20 chords, the first of them cutting off most of the path)
        self.trajectory = api.add_spline_catmull_rom(
            "/trajectory",
            points=np.array([pos, pos]),
            color=(250, 200, 60),
            thickness=3.0,
            thickness_units="screen",
            segments=1,
        )
        self.planes = api.add_mesh_simple(
            "/planes",
            np.zeros((3, 3), np.float32),
            np.array([[0, 1, 2]]),
            color=(150, 180, 255),
            opacity=0.18,
            side="double",
            visible=False,
        )
        self.curves = api.add_line_segments(
            "/camera/curves",
            points=np.zeros((1, 2, 3), np.float32),
            colors=(255, 255, 255),
            thickness=3.0,
            thickness_units="screen",
            visible=False,
        )
        self._trajectory_key: tuple[int, int] | None = None

    def apply(self, m: Moving) -> None:
        """Move the nodes to ``m`` (only what changed is sent)."""
        self.camera.wxyz, self.camera.position = m.camera
        self.camera.axes_length, self.camera.axes_radius = self.scene.camera_axes()
        if m.trajectory_key != self._trajectory_key:
            self._trajectory_key = m.trajectory_key
            self.trajectory.points = m.trajectory
            self.trajectory.segments = len(m.trajectory) - 1  # through every point (see __init__)
        self.planes.visible = m.planes is not None
        if m.planes is not None:
            self.planes.vertices, self.planes.faces = m.planes
        self.curves.visible = self.scene.show_mirror_curves
        if m.curves is not None:
            self.curves.points, self.curves.colors = m.curves

    def remove(self) -> None:
        for h in (self.camera, self.trajectory, self.planes):  # the curves: with the camera frame
            h.remove()
