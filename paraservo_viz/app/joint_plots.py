"""The Robot folder's live joint charts (issue 15): each joint's position q_i against its limits, and the
joint velocities qdot_i against the velocity limits.

* "joint positions": q_i(t) [rad, m for a prismatic joint] solid, the URDF's lower / upper limits
  ``q_i,min``, ``q_i,max`` as flat dashed series in the same colour, only for a limit the data
  come near (:func:`near_limits`: within :data:`NEAR` of the joint's range; a joint without a
  limit, e.g. a continuous one, has none). The legend then holds t and the joints (7 entries for
  the UR5e, not 19) until a joint nears a limit; the charts are remade when that set changes. The
  limits take no part in the auto-range (uPlot's series ``auto: false``): the axes fit the data.
  Before a run the charts show the start q0 (not uPlot's placeholder axes of empty data).
* "joint velocities": qdot_i(t) [rad/s or m/s], the velocity actually applied over each step
  ``(q_{k+1} - q_k) / dt``, solid, and ``+-qdot_i,max`` dashed.

The data are the session's recording (q and qdot columns, read consistently with t), the last
:data:`~.plots.PLOT_WINDOW` steps decimated to :data:`~.plots.PLOT_POINTS`, as :mod:`.plots` does.
As in :mod:`.plots`, every browser gets its own charts, created when it connects (viser 1.1.1's shared
uPlot reaches a late page with a frozen [0, 1] s zoom: see that module's docstring). With the free
camera (no arm) the folder is hidden and holds no chart.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import viser
import viser.uplot as uplot

from ..live.session import ServoSession
from ..scenario.robot_config import RobotConfig
from .plots import PLOT_WINDOW, BrowserCharts, add_chart, consistent_recent, decimated

#: One colour per joint (cycled beyond 8), the limits dashed in their joint's colour.
JOINT_COLORS = ("#e8564a", "#48c26e", "#4a8cff", "#f0b429", "#b86bff", "#3cc8c8", "#ff7eb6", "#c8c8c8")
LIMIT_DASH = (6, 4)
#: a limit is drawn when the data come this close to it, as a fraction of the joint's range
#: (hi - lo; of max(1, |limit|) for a joint limited on one side only)
NEAR = 0.1

#: per joint, (lower near, upper near): which limits a chart draws
Near = tuple[tuple[bool, bool], ...]


def near_limits(x: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> Near:
    """For each joint (column of ``x``, shape (N, n)), whether its data come within :data:`NEAR` of
    its lower and upper limit (a limit that is not finite: never)."""
    out = []
    for i in range(x.shape[1]):
        span = (
            hi[i] - lo[i] if np.isfinite(hi[i] - lo[i]) else max(1.0, abs(lo[i]) if np.isfinite(lo[i]) else abs(hi[i]))
        )
        margin = NEAR * span
        out.append(
            (
                bool(np.isfinite(lo[i]) and x[:, i].min() - lo[i] < margin),
                bool(np.isfinite(hi[i]) and hi[i] - x[:, i].max() < margin),
            )
        )
    return tuple(out)


def joint_chart_data(session: ServoSession, robot: RobotConfig | None) -> dict[str, tuple[np.ndarray, ...]] | None:
    """The two charts' columns: ``{"q": (t, q1, [q1_min], [q1_max], q2, ...), "qdot": (t, qdot1,
    [-qdot1_max], [qdot1_max], ...)}`` with t [s], q [rad or m], qdot [rad/s or m/s]; a limit has a
    column only when the data come near it (:func:`near_limits`, given in ``"near"``: ``{"q": Near,
    "qdot": Near}``). None without an arm, before two steps, or when the recording is of another
    arm (a scenario being loaded)."""
    if robot is None:
        return None
    arm = robot.arm
    t, q, qdot = consistent_recent(session, ("t", "q", "qdot"), PLOT_WINDOW)
    n = arm.n_joints
    if len(t) < 2 or q.shape != (len(t), n) or qdot.shape != (len(t), n):
        return None
    idx = decimated(len(t))
    return _columns(t[idx], q[idx], qdot[idx], robot)


def _columns(t: np.ndarray, q: np.ndarray, qdot: np.ndarray, robot: RobotConfig) -> dict[str, Any]:
    arm = robot.arm
    bounds = {"q": (arm.lower, arm.upper), "qdot": (-arm.max_velocity, arm.max_velocity)}
    near = {k: near_limits(x, *bounds[k]) for k, x in (("q", q), ("qdot", qdot))}
    return {
        "q": (t, *_with_limits(q, *bounds["q"], near["q"])),
        "qdot": (t, *_with_limits(qdot, *bounds["qdot"], near["qdot"])),
        "near": near,
    }


def _with_limits(x: np.ndarray, lo: np.ndarray, hi: np.ndarray, near: Near) -> list[np.ndarray]:
    """Each joint's column followed by its near limits as constant columns."""
    cols: list[np.ndarray] = []
    for i in range(x.shape[1]):
        cols.append(x[:, i])
        cols.extend(np.full(len(x), float(b)) for b, shown in zip((lo[i], hi[i]), near[i]) if shown)
    return cols


def start_data(robot: RobotConfig) -> dict[str, tuple[np.ndarray, ...]]:
    """The charts before a run: q0 (and zero velocities) over t = 0..dt, so that their axes are
    those of the arm's start (not uPlot's 0..100 placeholder of empty data)."""
    q = np.repeat(np.asarray(robot.q0, float)[None], 2, axis=0)
    return _columns(np.array([0.0, 0.02]), q, np.zeros_like(q), robot)


def _layout(robot: RobotConfig | None) -> tuple | None:
    """What the charts' series depend on: the joints, their kinds and limits, whether enforced."""
    if robot is None:
        return None
    arm = robot.arm
    bounds = tuple(tuple(b.tolist()) for b in (arm.lower, arm.upper, arm.max_velocity))
    return arm.joint_names, arm.robot.joint_types, bounds, robot.limits


def _series(robot: RobotConfig, symbol: str, per_s: bool, near: Near) -> tuple[uplot.Series, ...]:
    """The legend entries matching :func:`joint_chart_data`'s columns."""
    arm = robot.arm
    kinds = arm.robot.joint_types
    lo, hi = (-arm.max_velocity, arm.max_velocity) if per_s else (arm.lower, arm.upper)
    out = [uplot.Series(label="t [s]")]
    for i in range(arm.n_joints):
        unit = ("m" if kinds[i] == "prismatic" else "rad") + ("/s" if per_s else "")
        color = JOINT_COLORS[i % len(JOINT_COLORS)]
        out.append(uplot.Series(label=f"{symbol}{i + 1} [{unit}]", stroke=color, width=1.5))
        for which, shown in zip(("min", "max"), near[i]):
            if shown:  # auto=False: the chart is scaled to the data
                out.append(
                    uplot.Series(label=f"{symbol}{i + 1} {which}", stroke=color, width=1.0, dash=LIMIT_DASH, auto=False)
                )
    return tuple(out)


class JointPlots(BrowserCharts):
    """A "joint plots" folder (created in the caller's folder) and every connected browser's joint charts."""

    def __init__(self, gui: viser.GuiApi, robot: RobotConfig | None) -> None:
        super().__init__(gui.add_folder("joint plots"))
        with self.folder:  # never empty: viser opens an empty folder when its first element comes, and
            # that opening never ends inside a closed folder (the Robot folder): the charts stayed 0 px high
            self.caption = gui.add_markdown("q_i and qdot_i solid, their limits dashed in the joint's colour")
        self._robot = robot
        self._near: dict[str, Near] | None = None  # the limits the charts draw (see near_limits)
        self._run_shown = False  # the charts show a recording's steps (not the arm's start)
        self.folder.visible = robot is not None

    @property
    def robot(self) -> RobotConfig | None:
        return self._robot

    def build(self, robot: RobotConfig | None) -> None:
        """The charts of a (new) arm in every browser, or none and the folder hidden for the free camera.
        An arm with the same joints and limits (e.g. a new q0) keeps its charts."""
        with self._lock:
            if robot is self._robot:
                return
            same = _layout(robot) == _layout(self._robot)
            self._robot = robot
            self._latest = None
            if same:  # the charts stay; the next update shows the new arm's start (another q0)
                self._run_shown = True
                return
            self._run_shown = False
            self.folder.visible = robot is not None
            self._recreate()

    def update(self, session: ServoSession) -> None:
        """Push the recording's last steps to every browser's joint charts (the viewer, at the plot rate);
        first follow the session's arm (a limits switch changes it without a scenario load)."""
        robot = session.scenario.robot
        self.build(robot)
        data = joint_chart_data(session, robot)
        with self._lock:
            if robot is not self._robot or robot is None:  # another arm was loaded meanwhile, or none
                return
            if data is None:  # under two steps recorded (a load, a Reset, a q0): the start, not the old run
                if not self._run_shown:
                    return
                data, self._run_shown = start_data(robot), False
            else:
                self._run_shown = True
            if data["near"] != self._near:  # a limit to draw, or one no longer near: other series
                self._recreate(data)
            self._push(data)

    def _create(self, client: viser.ClientHandle) -> None:
        robot = self._robot
        if robot is None:
            return
        data = self._latest or start_data(robot)
        self._near = data["near"]
        q_series, qdot_series = (
            _series(robot, "q", False, self._near["q"]),
            _series(robot, "qdot", True, self._near["qdot"]),
        )
        limits = "limits dashed when near" if robot.limits else "limits dashed when near (not enforced)"
        gui = client.gui
        with self.folder:  # a client's element in a server folder (the lock keeps one `with` at a time)
            self._charts[client.client_id] = {
                "q": add_chart(
                    gui, data["q"], q_series, f"joint positions q [rad / m], {limits}", 1.4, y_label="q [rad / m]"
                ),
                "qdot": add_chart(
                    gui, data["qdot"], qdot_series, f"joint velocities qdot [rad/s / m/s], {limits}", 1.4,
                    y_label="qdot [rad/s / m/s]",
                ),
            }  # fmt: skip
