"""The Robot folder's live joint charts (issue 15): each joint's position q_i against its limits, and the
joint velocities qdot_i against the velocity limits.

* "joint positions": q_i(t) [rad, m for a prismatic joint] solid, the URDF's lower / upper limits
  ``q_i,min``, ``q_i,max`` as flat dashed series in the same colour (a joint without a limit, e.g. a
  continuous one, has none). The limits take no part in the charts' auto-range (uPlot's series
  ``auto: false``): the axes fit the data, and a limit is drawn only when the data come near it.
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

import numpy as np
import viser
import viser.uplot as uplot

from ..live.session import ServoSession
from ..scenario.robot_config import RobotConfig
from .plots import PLOT_WINDOW, BrowserCharts, add_chart, consistent_recent, decimated

#: One colour per joint (cycled beyond 8), the limits dashed in their joint's colour.
JOINT_COLORS = ("#e8564a", "#48c26e", "#4a8cff", "#f0b429", "#b86bff", "#3cc8c8", "#ff7eb6", "#c8c8c8")
LIMIT_DASH = (6, 4)


def joint_chart_data(session: ServoSession, robot: RobotConfig | None) -> dict[str, tuple[np.ndarray, ...]] | None:
    """The two charts' columns: ``{"q": (t, q1, q1_min, q1_max, q2, ...), "qdot": (t, qdot1, -qdot1_max,
    qdot1_max, ...)}`` with t [s], q [rad or m], qdot [rad/s or m/s]; a limit that is not finite has
    no column. None without an arm, before two steps, or when the recording is of another arm (a
    scenario being loaded)."""
    if robot is None:
        return None
    arm = robot.arm
    t, q, qdot = consistent_recent(session, ("t", "q", "qdot"), PLOT_WINDOW)
    n = arm.n_joints
    if len(t) < 2 or q.shape != (len(t), n) or qdot.shape != (len(t), n):
        return None
    idx = decimated(len(t))
    t, q, qdot = t[idx], q[idx], qdot[idx]
    return {
        "q": (t, *_with_limits(q, arm.lower, arm.upper)),
        "qdot": (t, *_with_limits(qdot, -arm.max_velocity, arm.max_velocity)),
    }


def _with_limits(x: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> list[np.ndarray]:
    """Each joint's column followed by its finite limits as constant columns."""
    cols: list[np.ndarray] = []
    for i in range(x.shape[1]):
        cols.append(x[:, i])
        cols.extend(np.full(len(x), float(b)) for b in (lo[i], hi[i]) if np.isfinite(b))
    return cols


def start_data(robot: RobotConfig) -> dict[str, tuple[np.ndarray, ...]]:
    """The charts before a run: q0 (and zero velocities) over t = 0..dt, so that their axes are
    those of the arm's start (not uPlot's 0..100 placeholder of empty data)."""
    arm = robot.arm
    t = np.array([0.0, 0.02])
    q = np.repeat(np.asarray(robot.q0, float)[None], 2, axis=0)
    return {
        "q": (t, *_with_limits(q, arm.lower, arm.upper)),
        "qdot": (t, *_with_limits(np.zeros_like(q), -arm.max_velocity, arm.max_velocity)),
    }


def _layout(robot: RobotConfig | None) -> tuple | None:
    """What the charts' series depend on: the joints, their kinds and limits, whether enforced."""
    if robot is None:
        return None
    arm = robot.arm
    bounds = tuple(tuple(b.tolist()) for b in (arm.lower, arm.upper, arm.max_velocity))
    return arm.joint_names, arm.robot.joint_types, bounds, robot.limits


def _series(robot: RobotConfig, symbol: str, per_s: bool) -> tuple[uplot.Series, ...]:
    """The legend entries matching :func:`joint_chart_data`'s columns."""
    arm = robot.arm
    kinds = arm.robot.joint_types
    lo, hi = (-arm.max_velocity, arm.max_velocity) if per_s else (arm.lower, arm.upper)
    out = [uplot.Series(label="t [s]")]
    for i in range(arm.n_joints):
        unit = ("m" if kinds[i] == "prismatic" else "rad") + ("/s" if per_s else "")
        color = JOINT_COLORS[i % len(JOINT_COLORS)]
        out.append(uplot.Series(label=f"{symbol}{i + 1} [{unit}]", stroke=color, width=1.5))
        for b, which in ((lo[i], "min"), (hi[i], "max")):
            if np.isfinite(b):  # auto=False: the chart is scaled to the data, a limit shows only when near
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
            if same:
                return
            self.folder.visible = robot is not None
            self._recreate()

    def update(self, session: ServoSession) -> None:
        """Push the recording's last steps to every browser's joint charts (the viewer, at the plot rate);
        first follow the session's arm (a limits switch changes it without a scenario load)."""
        robot = session.scenario.robot
        self.build(robot)
        data = joint_chart_data(session, robot)
        if data is None:
            return
        with self._lock:
            if robot is not self._robot:  # another arm was loaded meanwhile
                return
            self._push(data)

    def _create(self, client: viser.ClientHandle) -> None:
        robot = self._robot
        if robot is None:
            return
        q_series, qdot_series = _series(robot, "q", False), _series(robot, "qdot", True)
        data = self._latest or start_data(robot)
        limits = "limits dashed" if robot.limits else "limits dashed (not enforced)"
        gui = client.gui
        with self.folder:  # a client's element in a server folder (the lock keeps one `with` at a time)
            self._charts[client.client_id] = {
                "q": add_chart(gui, data["q"], q_series, f"joint positions q [rad / m], {limits}", 1.4),
                "qdot": add_chart(
                    gui, data["qdot"], qdot_series, f"joint velocities qdot [rad/s / m/s], {limits}", 1.4
                ),
            }
