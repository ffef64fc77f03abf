"""Live uPlot charts: the paper's Fig. 4 (velocities) and Fig. 5 (feature errors), and |e| (log).

Each browser gets its own charts, created when it connects (``attach``) and fed by the viewer
(``update``). Charts shared by every browser (``server.gui.add_uplot``) reach a page that opens
or reloads while the servo runs in its first replay, together with the rest of the panel, and
viser 1.1.1's uPlot component then mounts them before the panel has its width: the chart keeps
uPlot's initial x range [0, 1] s, which the component's zoom memory then takes for a user zoom
and keeps, as the same fraction of the data, at every update (a page opened at t = 69 s showed
t = 0..4 s; bench/app_stream.py, tests/browser/test_late_page.py). A chart created for a page
that is already connected mounts into a laid-out panel and shows its data.
"""

from __future__ import annotations

import threading
import warnings

import numpy as np
import viser
import viser.uplot as uplot

from ..imaging.style import AXIS_COLORS, line_colors
from ..live.session import ServoSession
from ..sensors import PARACATADIOPTRIC_FEATURES, FeatureUnits

#: Points per chart (the recording is decimated for display; the export has every step).
PLOT_POINTS = 600
#: Recorded steps the charts span at most (the last ones).
PLOT_WINDOW = 20 * PLOT_POINTS
AXES = ("x", "y", "z")


#: x is simulated time in seconds, not a date (uPlot's default x scale is a time axis)
X_SCALE = {"x": uplot.Scale(time=False, auto=True)}


def _hex(rgb: np.ndarray) -> str:
    r, g, b = (int(v) for v in rgb)
    return f"#{r:02x}{g:02x}{b:02x}"


def consistent_recent(session: ServoSession, names: tuple[str, ...], last: int) -> tuple[np.ndarray, ...]:
    """The last ``last`` recorded values of the columns ``names`` ("t" first), read again (up to 5
    times) until t is the same before and after: the servo may append rows between two reads."""
    for _ in range(5):
        cols = tuple(session.recent(n, last) for n in names)
        if np.array_equal(cols[0], session.recent(names[0], last)):
            break
    return cols


def decimated(n: int) -> np.ndarray:
    """Indices of at most :data:`PLOT_POINTS` rows spread evenly over ``n`` (first and last kept)."""
    return np.unique(np.linspace(0, n - 1, min(n, PLOT_POINTS)).astype(int))


class BrowserCharts:
    """Charts of one kind in a server folder, one set per connected browser (see the module doc:
    shared charts reach a late page broken). Subclasses make a browser's set in :meth:`_create`
    (inside :attr:`folder`, from :attr:`_latest` or placeholders)."""

    def __init__(self, folder: viser.GuiFolderHandle) -> None:
        self.folder = folder
        self._lock = threading.RLock()  # attach/detach (connect callbacks), build (GUI), update (viewer)
        self._charts: dict[int, dict[str, viser.GuiUplotHandle]] = {}
        self._clients: dict[int, viser.ClientHandle] = {}
        self._latest: dict[str, tuple[np.ndarray, ...]] | None = None

    def charts(self, client_id: int) -> dict[str, viser.GuiUplotHandle]:
        """One browser's chart handles by name; empty if it has none."""
        with self._lock:
            return dict(self._charts.get(client_id, {}))

    def attach(self, client: viser.ClientHandle) -> None:
        """Give a newly connected browser its charts, showing the latest data."""
        with self._lock:
            self._clients[client.client_id] = client
            self._create(client)

    def detach(self, client: viser.ClientHandle) -> None:
        with self._lock:
            self._clients.pop(client.client_id, None)
            self._charts.pop(client.client_id, None)  # its GUI went with its connection

    def _recreate(self) -> None:
        """Remove every browser's charts and make them anew (a new layout; empty until the next update)."""
        with self._lock, warnings.catch_warnings():
            # a browser that left but is not detached yet: viser warns that its handles are gone and
            # that messages to it will not arrive; its detach follows
            warnings.filterwarnings("ignore", "Attempted to remove an already removed", UserWarning)
            warnings.filterwarnings("ignore", "Queued a .* on a closed connection", UserWarning)
            self._latest = None
            for client in list(self._clients.values()):
                for h in self._charts.pop(client.client_id, {}).values():
                    try:
                        h.remove()
                    except Exception:  # a client that just left
                        pass
                self._create(client)

    def _push(self, data: dict[str, tuple[np.ndarray, ...]]) -> None:
        """New data for every browser's charts (the caller holds the lock)."""
        self._latest = data
        for charts in self._charts.values():
            for name, h in charts.items():
                h.data = data[name]

    def _create(self, client: viser.ClientHandle) -> None:
        raise NotImplementedError


def chart_data(session: ServoSession) -> dict[str, tuple[np.ndarray, ...]] | None:
    """The four charts' columns from the last :data:`PLOT_WINDOW` recorded steps, decimated to
    :data:`PLOT_POINTS`: ``{"errors": (t, e1x, e1y, ...), "v": (t, vx, vy, vz), "w": (t, wx, wy, wz),
    "norm": (t, |e|)}`` with t [s], e and |e| in the sensor's units (``session.feature_units``: k
    columns per line), v [m/s], w [rad/s]; None before two steps.

    The columns are read one by one while the servo may append rows: they are read again until
    t is the same before and after (else the errors would be plotted a few steps off their t)."""
    t, err, twist, norm = consistent_recent(session, ("t", "error", "twist", "error_norm"), PLOT_WINDOW)
    if len(t) < 2 or not (len(t) == len(err) == len(twist) == len(norm)):
        return None
    idx = decimated(len(t))
    t, err, twist, norm = t[idx], err[idx], twist[idx], np.maximum(norm[idx], 1e-16)
    return {
        "errors": (t, *err.T),
        "v": (t, *twist[:, :3].T),
        "w": (t, *twist[:, 3:].T),
        "norm": (t, norm),
    }


class Plots(BrowserCharts):
    """The "Plots" folder and every connected browser's charts in it."""

    def __init__(self, gui: viser.GuiApi, n_lines: int, features: FeatureUnits = PARACATADIOPTRIC_FEATURES) -> None:
        super().__init__(gui.add_folder("Plots"))
        self.gui = gui
        self._n_lines = n_lines
        self._features = features

    @property
    def n_lines(self) -> int:
        return self._n_lines

    @property
    def features(self) -> FeatureUnits:
        """The features the charts show (their series and units)."""
        return self._features

    def build(self, n_lines: int, features: FeatureUnits | None = None) -> None:
        """New charts for a scenario with ``n_lines`` lines (and ``features``, default: the same),
        in every browser (empty until the next update)."""
        with self._lock:
            self._n_lines = n_lines
            self._features = self._features if features is None else features
            self._recreate()

    def update(self, session: ServoSession) -> None:
        """Push the recording's last steps to every browser's charts (new charts first when the
        session's features changed: other series or units)."""
        features = session.feature_units
        if features != self._features:
            self.build(self._n_lines, features)
        data = chart_data(session)
        if data is None:
            return
        with self._lock:
            if len(data["errors"]) != 1 + features.per_line * self._n_lines:  # other lines are being loaded
                return
            self._push(data)

    def _create(self, client: viser.ClientHandle) -> None:
        n, f = self._n_lines, self._features
        zeros = np.zeros(2)
        data = self._latest or {
            "errors": (zeros,) * (1 + f.per_line * n),
            "v": (zeros,) * 4,
            "w": (zeros,) * 4,
            "norm": (zeros, np.ones(2)),
        }
        colors = [_hex(c) for c in line_colors(n)]
        err_series = [uplot.Series(label="t [s]")]
        for i in range(n):
            for j, c in enumerate(f.components):  # solid, dashed, dotted
                label = f"e{i + 1}{c}" if len(c) == 1 else f"e{i + 1} {c}"
                style = {"dash": ((5, 4), (1, 3))[j - 1]} if j else {}
                err_series.append(uplot.Series(label=label, stroke=colors[i], width=1.5, **style))
        gui = client.gui
        with self.folder:  # a client's element in a server folder (the lock keeps one `with` at a time)
            charts = {
                "errors": gui.add_uplot(
                    data["errors"],
                    tuple(err_series),
                    title=f"feature errors s - s* [{f.unit_label}] (Fig. 5)",
                    scales=X_SCALE,
                    aspect=1.6,
                ),
                "v": gui.add_uplot(
                    data["v"],
                    (uplot.Series(label="t [s]"),)
                    + tuple(uplot.Series(label=f"v{a} [m/s]", stroke=c, width=1.5) for a, c in zip(AXES, AXIS_COLORS)),
                    title="translational velocity [m/s] (Fig. 4a)",
                    scales=X_SCALE,
                    aspect=1.8,
                ),
                "w": gui.add_uplot(
                    data["w"],
                    (uplot.Series(label="t [s]"),)
                    + tuple(
                        uplot.Series(label=f"w{a} [rad/s]", stroke=c, width=1.5) for a, c in zip(AXES, AXIS_COLORS)
                    ),
                    title="rotational velocity [rad/s] (Fig. 4b)",
                    scales=X_SCALE,
                    aspect=1.8,
                ),
                "norm": gui.add_uplot(
                    data["norm"],
                    (uplot.Series(label="t [s]"), uplot.Series(label="|e|", stroke="#dddddd", width=1.5)),
                    title=f"|s - s*| [{f.norm_unit}] (log scale)",
                    scales={**X_SCALE, "y": uplot.Scale(distr=3, log=10)},
                    aspect=1.8,
                ),
            }
        self._charts[client.client_id] = charts
