"""Live uPlot charts: the paper's Fig. 4 (velocities) and Fig. 5 (feature errors), and |e| (log)."""

from __future__ import annotations

import threading

import numpy as np
import viser
import viser.uplot as uplot

from ..imaging.style import line_colors
from ..live.session import ServoSession

#: Points per chart (the recording is decimated for display; the export has every step).
PLOT_POINTS = 600
AXES = ("x", "y", "z")
AXIS_COLORS = ("#e8564a", "#48c26e", "#4a8cff")


#: x is simulated time in seconds, not a date (uPlot's default x scale is a time axis)
X_SCALE = {"x": uplot.Scale(time=False, auto=True)}


def _hex(rgb: np.ndarray) -> str:
    r, g, b = (int(v) for v in rgb)
    return f"#{r:02x}{g:02x}{b:02x}"


class Plots:
    """The chart handles; :meth:`update` pulls the recent recording from the session."""

    def __init__(self, gui: viser.GuiApi, n_lines: int) -> None:
        self.gui = gui
        self._handles: list = []
        self._lock = threading.RLock()  # build() (GUI callbacks) vs update() (viewer thread)
        self.build(n_lines)

    def build(self, n_lines: int) -> None:
        with self._lock:
            self._build(n_lines)

    def _build(self, n_lines: int) -> None:
        for h in self._handles:
            h.remove()
        x = np.zeros(2)
        colors = [_hex(c) for c in line_colors(n_lines)]
        err_series = [uplot.Series(label="t [s]")]
        for i in range(n_lines):
            err_series.append(uplot.Series(label=f"e{i + 1}x", stroke=colors[i], width=1.5))
            err_series.append(uplot.Series(label=f"e{i + 1}y", stroke=colors[i], width=1.5, dash=(5, 4)))
        self.errors = self.gui.add_uplot(
            (x,) * (1 + 2 * n_lines),
            tuple(err_series),
            title="feature errors s - s* [1/m] (Fig. 5)",
            scales=X_SCALE,
            aspect=1.6,
        )
        v_series = [uplot.Series(label="t [s]")] + [
            uplot.Series(label=f"v{a} [m/s]", stroke=c, width=1.5) for a, c in zip(AXES, AXIS_COLORS)
        ]
        self.v = self.gui.add_uplot(
            (x,) * 4, tuple(v_series), title="translational velocity [m/s] (Fig. 4a)", scales=X_SCALE, aspect=1.8
        )
        w_series = [uplot.Series(label="t [s]")] + [
            uplot.Series(label=f"w{a} [rad/s]", stroke=c, width=1.5) for a, c in zip(AXES, AXIS_COLORS)
        ]
        self.w = self.gui.add_uplot(
            (x,) * 4, tuple(w_series), title="rotational velocity [rad/s] (Fig. 4b)", scales=X_SCALE, aspect=1.8
        )
        self.norm = self.gui.add_uplot(
            (x, np.ones(2)),
            (uplot.Series(label="t [s]"), uplot.Series(label="|e|", stroke="#dddddd", width=1.5)),
            title="|s - s*| (log scale)",
            scales={**X_SCALE, "y": uplot.Scale(distr=3, log=10)},
            aspect=1.8,
        )
        self._handles = [self.errors, self.v, self.w, self.norm]
        self._n_lines = n_lines

    def update(self, session: ServoSession, recorded: int) -> None:
        if recorded < 2:
            return
        window = min(recorded, 20 * PLOT_POINTS)
        t = session.recent("t", window)
        idx = np.unique(np.linspace(0, len(t) - 1, min(len(t), PLOT_POINTS)).astype(int))
        t = t[idx]
        err = session.recent("error", window)[idx]
        twist = session.recent("twist", window)[idx]
        norm = np.maximum(session.recent("error_norm", window)[idx], 1e-16)
        with self._lock:
            if err.shape[1] != 2 * self._n_lines:  # a scenario with other lines is being loaded
                return
            self.errors.data = (t, *err.T)
            self.v.data = (t, *twist[:, :3].T)
            self.w.data = (t, *twist[:, 3:].T)
            self.norm.data = (t, norm)
