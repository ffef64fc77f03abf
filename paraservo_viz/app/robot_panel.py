"""The app's "Robot" folder and the arm in the 3D view (eye-in-hand, issue 15).

* 3D: the scenario's arm drawn by viser's :class:`~viser.extras.ViserUrdf` under the frame
  ``/robot`` placed at the base pose wMb (its meshes shared by every page), its joint frames set
  to the session's q at each page's own 3D tick (:meth:`RobotPanel.links`, :mod:`.page_scene`; the
  mirror and camera body, drawn by :mod:`.scene` at cMo, sit at ``wMb bMe(q) eMc`` by construction:
  the simulator's cMo is the forward kinematics of q).
* GUI: free camera / arm, the arm (a built-in URDF, an uploaded one or the scenario's own), the
  joint limits on/off, one q0 slider per joint (changing q0 restarts the run from it), a joint
  table: q against its limits [rad or m], qdot [rad/s or m/s], sigma_min of J_c, the damping and
  the velocity scale, and the joint charts (:mod:`.joint_plots`: q and qdot over time against
  their limits, per browser). Every change that clears the recording (an arm, an upload, a q0)
  asks first when it holds data (:mod:`.confirm`).

Meshes (``package://`` included) are resolved by :func:`paraservo_viz.robot.mesh_path`
(:func:`visual_urdf`); when one does not resolve, the arm is drawn as before (ViserUrdf's own file
lookup) and the log says so once per file.

An unreachable target pauses the session (``paused: target unreachable: elbow_joint at its upper
limit ...``): the app's pause notification and status line report it.
"""

from __future__ import annotations

import functools
import logging
import shutil
import tempfile
import threading
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import viser
import viser.transforms as vtf
from viser.extras import ViserUrdf

from ..core.se3 import inverse, matrix_to_pose, pose_to_matrix
from ..errors import ParaservoError
from ..live.session import ServoSession, SessionState
from ..robot import Arm, builtin_robots, is_robot_name, load_with_meshes
from ..scenario import Scenario
from ..scenario.robot_config import RobotConfig
from .accepts import Number
from .config import ROBOT_SCENARIO
from .controls import Controls
from .joint_plots import JointPlots

log = logging.getLogger("paraservo_viz.app")

FREE, ARM = "free camera", "arm"
#: A well-conditioned start of each built-in arm (its "ready" configuration) [rad].
HOME_Q = {
    "ur5e": (3.2363, -2.3979, 0.7426, 0.5073, -2.072, -1.7615),
    "panda": (0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785),
}
#: The arm a free camera's scene gets first (the carrier switched to "arm"): the UR5e, placed as its
#: example (the paper's scene converges; the panda's ready pose ends "target unreachable" at step 690).
DEFAULT_ARM = "ur5e"
#: The camera 10 cm beyond the flange, along its axis.
DEFAULT_EMC = (0.0, 0.0, 0.1, 0.0, 0.0, 0.0)
UPLOADED = "uploaded URDF"
#: ``confirm(event, title, what, action, cancel)``: ServoApp._confirm (:func:`.confirm.ask_first`)
Confirm = Callable[[Any, str, str, Callable[[], None], Callable[[], None] | None], None]
_warned_meshes: set[str] = set()  # URDF files whose unresolved meshes were logged


def visual_urdf(path: Path, server_files: bool = True) -> Any | None:
    """The yourdfpy URDF of ``path`` with its visual meshes loaded by
    :func:`~paraservo_viz.robot.load_with_meshes` (``package://`` via ``$ROS_PACKAGE_PATH``,
    example-robot-data, the URDF's parent folders), for ViserUrdf; None (logged once per file) when a
    mesh does not resolve or the file cannot be read. The last two files loaded are kept."""
    try:
        st = path.stat()
        return _visual_urdf(str(path.resolve()), st.st_mtime_ns, st.st_size, server_files)
    except Exception as exc:  # a URDF yourdfpy or trimesh cannot read: the caller draws it as before
        first = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
        _warn_once(str(path), f"{path.name}: meshes not loaded ({first}): drawn as before")
        return None


@functools.lru_cache(maxsize=2)
def _visual_urdf(path: str, mtime_ns: int, size: int, server_files: bool = True) -> Any | None:
    model, missing = load_with_meshes(path, server_files)
    if missing:
        more = f" and {len(missing) - 1} more" if len(missing) > 1 else ""
        _warn_once(path, f"{Path(path).name}: mesh {missing[0]!r}{more} not found: drawn as before")
    return model


def _warn_once(key: str, message: str) -> None:
    if key not in _warned_meshes:
        _warned_meshes.add(key)
        log.warning("%s", message)


def placed_robot(scenario: Scenario, urdf: str, q0: np.ndarray | None = None, limits: bool = True) -> RobotConfig:
    """An arm whose base is placed so that q0 (default: its home, :data:`HOME_Q`; an arm of none the
    best-conditioned of seeded samples, :meth:`~paraservo_viz.robot.Arm.well_conditioned_q`) puts
    the camera at the scenario's current initial pose: ``wMb = wMc (bMc(q0))^-1``."""
    probe = Arm.load(urdf, eMc=DEFAULT_EMC)
    if q0 is None:
        name = Path(urdf).stem if urdf not in builtin_robots() else urdf
        home = HOME_Q.get(name)
        q0 = np.array(home) if home is not None and len(home) == probe.n_joints else probe.well_conditioned_q()
    wMc = inverse(pose_to_matrix(scenario.initial_pose))
    wMb = wMc @ probe.camera_pose(q0)  # camera_pose = cMb with the base at the world origin
    return RobotConfig(urdf=urdf, q0=np.asarray(q0, float), eMc=np.array(DEFAULT_EMC),
                       base_pose=matrix_to_pose(wMb), limits=limits)  # fmt: skip


@dataclass(frozen=True)
class Links:
    """The arm's joint frames at one q: the drawn arm (``drawn``: changes when it is drawn again),
    each frame's scene name and its (wxyz, position [m]) in its parent frame."""

    drawn: int
    names: tuple[str, ...]
    poses: tuple[tuple[tuple[float, ...], tuple[float, ...]], ...]


class RobotPanel:
    """The Robot folder's controls, the arm's 3D nodes and its joint table."""

    def __init__(
        self,
        server: viser.ViserServer,
        session: ServoSession,
        load: Callable[[Scenario], None],
        confirm: Confirm,
        guard: Callable[[Callable[..., Any]], Callable[..., Any]],
        controls: Controls,
    ) -> None:
        """``load(scenario)``: the app's load; ``confirm(event, title, what, action, cancel)``: the
        app's "nothing lost unasked" question (:mod:`.confirm`) before a load that clears the
        recording; ``controls``: the app's checks (the q0 sliders are bound there: a refused q0 is
        shown like any refused value)."""
        self.server, self.session, self._load, self._confirm = server, session, load, confirm
        self._controls = controls
        self._lock = threading.RLock()
        self._urdf: ViserUrdf | None = None
        self._frame: viser.FrameHandle | None = None
        self._drawn: RobotConfig | None = None
        self._draws = 0  # how many times the arm was drawn (a page's own links follow: Links.drawn)
        self._upload_dir: Path | None = None  # made at the first upload, removed by shutdown()
        #: (lines, initial pose) of the free camera when an arm was attached: its start when detached
        self._free_start: tuple[Any, np.ndarray] | None = None
        gui = server.gui
        sc = session.scenario
        self.mode = gui.add_dropdown("carrier", (FREE, ARM), initial_value=ARM if sc.robot else FREE)
        names = (*builtin_robots(), UPLOADED)
        self.arm_name = gui.add_dropdown("arm", names, initial_value=DEFAULT_ARM if DEFAULT_ARM in names else names[0])
        self.upload = gui.add_upload_button("upload URDF", mime_type=".urdf")
        self.limits = gui.add_checkbox("joint limits", True)
        self.table = gui.add_markdown("")
        self._sliders: list[viser.GuiInputHandle] = []
        self._slider_joints: tuple[Any, ...] | None = None  # the joints the sliders are of
        #: per page: the q0 its open question ("Start from this q0?") applies (its drag's last value)
        self._q0_asked: dict[int | None, np.ndarray] = {}
        self._slider_folder = gui.add_folder("q0 [rad]", expand_by_default=False)
        self.joint_plots = JointPlots(gui, sc.robot)  # the viewer feeds it, each browser gets its charts
        self.mode.on_update(guard(self._mode_changed))
        self.arm_name.on_update(guard(self._arm_changed))
        self.limits.on_update(guard(self._limits_changed))
        self.upload.on_upload(guard(self._uploaded))
        self._uploaded_path: Path | None = None
        self._scenario_arms: dict[str, str] = {}  # "arm" entry -> URDF, of a scenario's own arm (arm_choice)
        self.build(sc)

    # ---- scenario -> view ---------------------------------------------------------------------------
    def build(self, scenario: Scenario) -> None:
        """(Re)draw the arm and the controls of a (new) scenario."""
        with self._lock:
            robot = scenario.robot
            if robot is not self._drawn:
                self._draw(robot)
            self._build_sliders(robot)
            self._show(robot)
            self.joint_plots.build(robot)

    def sync(self) -> None:
        """The folder's controls show the session's arm again (after a refusal anywhere in the
        app, a Cancel): the carrier, the arm, the limits and q0; nothing is drawn or made again."""
        with self._lock:
            self._show(self.session.scenario.robot)

    def _show(self, robot: RobotConfig | None) -> None:
        self.mode.value = ARM if robot else FREE
        if robot is None:
            return  # the arm dropdown keeps the choice for the next arm
        self.limits.value = robot.limits
        self.arm_name.value = self.arm_choice(robot)
        if len(self._sliders) == robot.arm.n_joints:
            self._show_q0(robot.q0)

    def _draw(self, robot: RobotConfig | None) -> None:
        self._draws += 1
        self._urdf = None  # its nodes are children of /robot: removed with it
        if self._frame is not None:
            self._frame.remove()
            self._frame = None
        self._drawn = robot
        if robot is None:
            return
        wMb = pose_to_matrix(robot.base_pose)
        self._frame = self.server.scene.add_frame(
            "/robot",
            wxyz=tuple(vtf.SO3.from_matrix(wMb[:3, :3]).wxyz),
            position=tuple(wMb[:3, 3]),
            show_axes=False,
        )
        path = robot.arm.robot.path
        up = self._upload_dir
        own = up is None or not path.is_relative_to(up)  # an upload's meshes: no server file (issue 19)
        meshed = visual_urdf(path, server_files=own)
        target = path if meshed is None else meshed
        self._urdf = ViserUrdf(self.server, target, root_node_name="/robot", load_meshes=own or meshed is not None)
        self._urdf.update_cfg(robot.q0)

    def _build_sliders(self, robot: RobotConfig | None) -> None:
        """One q0 slider per joint, made again only for other joints (names, limits): else their
        values are set (a slider removed under a page's drag ended the drag after its first step,
        and took the keyboard focus with it)."""
        joints = None if robot is None else slider_joints(robot)
        if joints != self._slider_joints:
            for s in self._sliders:
                self._controls.unbind(s)
                s.remove()
            self._sliders = []
            self._slider_joints = joints
            with self._slider_folder:
                for (name, lo, hi, unit), q in zip(joints or (), robot.q0 if robot is not None else ()):
                    s = self.server.gui.add_slider(name, min=lo, max=hi, step=1e-3, initial_value=float(q))
                    self._controls.bind(s, Number(lo, hi, unit), self._q0_moved)
                    self._sliders.append(s)
        self._slider_folder.visible = robot is not None  # a free camera has no q0: no empty folder

    def _show_q0(self, q0: np.ndarray) -> None:
        """The sliders show ``q0`` (the server's own change: not a page's move)."""
        for s, v in zip(self._sliders, q0):
            s.value = float(v)

    def update(self, state: SessionState) -> None:
        """The shared arm at the session's q (what a page shows before its own links,
        :mod:`.page_scene`), and the joint table."""
        with self._lock:
            self.update_table(state)
            if self._urdf is not None and state.q is not None and state.scenario.robot is self._drawn:
                self._urdf.update_cfg(state.q)

    def update_table(self, state: SessionState) -> None:
        """Each 3D tick: the joint table (and the arm drawn again if the scenario's changed)."""
        with self._lock:
            robot = state.scenario.robot
            if robot is not self._drawn:
                self._draw(robot)
            if robot is None or state.q is None:
                self.table.content = "free-flying camera (vpSimulatorCamera)"
                return
            self.table.content = joint_table(robot, state)

    def links(self, state: SessionState) -> Links | None:
        """The arm's moving frames at the session's q (None: no arm drawn): their names in the
        shared arm and their poses in their parents, as viser's ``ViserUrdf.update_cfg`` sets them
        (computed once for every page, sent to each page's own frames by :mod:`.page_scene`)."""
        with self._lock:
            urdf = self._urdf
            if urdf is None or state.q is None or state.scenario.robot is not self._drawn:
                return None
            model = urdf._urdf  # viser 1.1.1's ViserUrdf: its yourdfpy model, joints and joint frames
            model.update_cfg(state.q)
            poses = []
            for joint in urdf._joint_map_values:
                T = model.get_transform(joint.child, joint.parent, collision_geometry=not urdf._load_meshes)
                poses.append((tuple(vtf.SO3.from_matrix(T[:3, :3]).wxyz), tuple(T[:3, 3] * urdf._scale)))
            return Links(self._draws, tuple(f.name for f in urdf._joint_frames), tuple(poses))

    # ---- callbacks ------------------------------------------------------------------------------------
    def _mode_changed(self, event: Any) -> None:
        """Attach an arm (the free camera's start is remembered: the ur5e example's placement moves
        it) or detach it (the free camera starts again where it did before the arm, in the same scene)."""
        sc = self.session.scenario
        want_arm = self.mode.value == ARM
        if want_arm == (sc.robot is not None):
            return
        if want_arm:
            self._free_start = (sc.lines, sc.initial_pose)
            self._ask(event, sc.replace(robot=self._new_robot(sc)))
            return
        free = sc.replace(robot=None)
        lines, start = self._free_start if self._free_start is not None else (None, None)
        if lines is sc.lines and start is not None:  # the scene the arm was attached in: its start again
            free = free.replace(initial_pose=start)
        self._ask(event, free)

    def _ask(self, event: Any, scenario: Scenario) -> None:
        """Load ``scenario`` (another arm, or none) after the page's confirmation when the recording
        holds data (``event`` from a page; the server's own change: at once); Cancel shows the arm
        in force again."""
        title = "Switch the arm?" if scenario.robot is not None else "Go back to a free camera?"
        self._confirm(event, title, "Switch", lambda: self._load(scenario), self.sync)

    def _new_robot(self, sc: Scenario) -> RobotConfig:
        if self.arm_name.value in self._scenario_arms:  # a scenario's own URDF, chosen again
            return placed_robot(sc, self._scenario_arms[self.arm_name.value], limits=bool(self.limits.value))
        if self.arm_name.value == UPLOADED:
            if self._uploaded_path is None:
                raise ParaservoError("upload a URDF first (Robot folder: upload URDF)")
            return placed_robot(sc, str(self._uploaded_path), limits=bool(self.limits.value))
        if self.arm_name.value == "ur5e" and ROBOT_SCENARIO.is_file():  # the example's placement: it converges
            from ..scenario.scenario_file import load_scenario

            robot = load_scenario(ROBOT_SCENARIO).robot
            return robot.replace(limits=bool(self.limits.value))  # type: ignore[union-attr]
        return placed_robot(sc, self.arm_name.value, limits=bool(self.limits.value))

    def arm_choice(self, robot: RobotConfig) -> str:
        """The "arm" entry of ``robot``: a built-in's name, "uploaded URDF", or for a scenario's own
        URDF (a file, ``example-robot-data:NAME``) an entry of its own, added to the dropdown (and
        kept: it can be chosen again after another arm)."""
        if robot.urdf in builtin_robots():
            return robot.urdf
        up = self._uploaded_path
        if up is not None and robot.urdf == str(up):
            return UPLOADED
        entry = robot.urdf if is_robot_name(robot.urdf) else f"{Path(robot.urdf).name} (scenario file)"
        with self._lock:
            if self._scenario_arms.get(entry, robot.urdf_path) != robot.urdf_path:  # another file of that name
                known = [e for e, path in self._scenario_arms.items() if path == robot.urdf_path]
                entry = known[0] if known else f"{entry} {len(self._scenario_arms) + 1}"
            if entry not in self._scenario_arms:
                self._scenario_arms[entry] = robot.urdf_path
                self.arm_name.options = (*builtin_robots(), *self._scenario_arms, UPLOADED)
        return entry

    def _arm_changed(self, event: Any) -> None:
        sc = self.session.scenario
        if sc.robot is None or self.arm_name.value == self.arm_choice(sc.robot):
            return
        if self.arm_name.value == UPLOADED and self._uploaded_path is None:
            return  # chosen before an upload: wait for it
        self._ask(event, sc.replace(robot=self._new_robot(sc)))

    def _limits_changed(self, event: Any) -> None:
        sc = self.session.scenario
        if sc.robot is not None and sc.robot.limits != bool(self.limits.value):
            self.session.update(robot=sc.robot.replace(limits=bool(self.limits.value)))

    def _q0_moved(self, event: Any) -> None:
        """A page moved a q0 slider (its value checked by the app's controls): the run starts again
        from the sliders' q0, asked first when the recording holds data. While that page's question
        is open its further moves (the rest of a drag) change the q0 its answer applies."""
        sc = self.session.scenario
        if sc.robot is None or len(self._sliders) != sc.robot.arm.n_joints:
            return
        q0 = np.array([float(s.value) for s in self._sliders])
        if np.array_equal(q0, sc.robot.q0):
            return
        page = getattr(event, "client_id", None)
        with self._lock:
            asking = page in self._q0_asked
            self._q0_asked[page] = q0
        if asking:
            return

        def start() -> None:
            with self._lock:
                q = self._q0_asked.pop(page, q0)
            self._start_from(q)

        def cancel() -> None:
            with self._lock:
                self._q0_asked.pop(page, None)
            self.sync()

        try:
            self._confirm(event, "Start from this q0?", "Restart", start, cancel)
        except BaseException:
            with self._lock:
                self._q0_asked.pop(page, None)
            raise

    def _start_from(self, q0: np.ndarray) -> None:
        """The run starts again from the arm at ``q0``; a refusal (ParaservoError, one line naming
        q0) leaves the start as it was and the sliders show it again."""
        sc = self.session.scenario
        robot = sc.robot
        if robot is None or len(q0) != robot.arm.n_joints or np.array_equal(q0, robot.q0):
            return
        try:
            self._load(sc.replace(robot=robot.replace(q0=q0)))
        except ParaservoError as exc:  # e.g. a line without an image from there: the old start kept
            self.sync()
            raise ParaservoError(f"q0: {exc}") from None

    def uploaded_urdfs(self) -> dict[str, str]:
        """The URDF uploaded in this folder (in force or offered), by its file name: an uploaded
        scenario may name it so (what "Download scenario" writes for it)."""
        up = self._uploaded_path
        return {} if up is None else {up.name: str(up)}

    def shutdown(self) -> None:
        """Remove the folder the uploaded URDFs were kept in (the app stops)."""
        with self._lock:
            up, self._upload_dir = self._upload_dir, None
        if up is not None:
            shutil.rmtree(up, ignore_errors=True)

    def _uploaded(self, event: Any) -> None:
        f = event.target.value
        name = Path(f.name).name or "robot.urdf"
        if not name.endswith(".urdf"):
            raise ParaservoError(f"{name}: not a .urdf file")
        with self._lock:
            if self._upload_dir is None:
                self._upload_dir = Path(tempfile.mkdtemp(prefix="paraservo-urdf-"))
            folder = Path(tempfile.mkdtemp(dir=self._upload_dir))  # its own: an accepted one is never written over
        path = folder / name
        try:
            path.write_bytes(f.content)
            placed_robot(self.session.scenario, str(path))  # checked before any question
        except BaseException:
            shutil.rmtree(folder, ignore_errors=True)
            raise

        def load() -> None:
            robot = placed_robot(self.session.scenario, str(path), limits=bool(self.limits.value))
            with self._lock:
                old, self._uploaded_path = self._uploaded_path, path
            try:
                self._load(self.session.scenario.replace(robot=robot))
            except BaseException:
                with self._lock:
                    self._uploaded_path = old
                shutil.rmtree(folder, ignore_errors=True)
                raise
            if old is not None:  # the upload before: no longer in force nor offered
                shutil.rmtree(old.parent, ignore_errors=True)

        def cancel() -> None:
            shutil.rmtree(folder, ignore_errors=True)
            self.sync()

        self._confirm(event, "Load the uploaded arm?", "Load", load, cancel)


def slider_joints(robot: RobotConfig) -> tuple[tuple[str, float, float, str], ...]:
    """Each joint's q0 slider: its name, range (the URDF's limits; none: +-pi) and unit."""
    arm = robot.arm
    out = []
    for i, name in enumerate(arm.joint_names):
        lo = float(arm.lower[i]) if np.isfinite(arm.lower[i]) else -np.pi
        hi = float(arm.upper[i]) if np.isfinite(arm.upper[i]) else np.pi
        out.append((name, lo, hi, "m" if arm.chain.prismatic[i] else "rad"))
    return tuple(out)


def joint_table(robot: RobotConfig, state: SessionState) -> str:
    """Markdown: each joint's q against its limits and its qdot; sigma_min, damping and scale."""
    arm = robot.arm
    a = state.arm_step
    qdot = a.qdot if a is not None else np.zeros(arm.n_joints)
    rows = ["| joint | q | lower | upper | qdot |", "| --- | --- | --- | --- | --- |"]
    for i, name in enumerate(arm.joint_names):
        q, lo, hi = float(state.q[i]), float(arm.lower[i]), float(arm.upper[i])
        at = " **at limit**" if q <= lo or q >= hi else ""
        rows.append(f"| {name} | {q:+.4f}{at} | {lo:+.3f} | {hi:+.3f} | {float(qdot[i]):+.4f} |")
    if a is not None:
        v = a.velocities
        rows.append(f"\nsigma_min(J_c) = {v.sigma_min:.3g}, damping = {v.damping:.3g}, velocity scale = {v.scale:.3g}")
    return "\n".join(rows)
