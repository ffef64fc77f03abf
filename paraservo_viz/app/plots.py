"""Live uPlot charts: the paper's Fig. 4 (velocities) and Fig. 5 (feature errors), and |e| (log).

Each browser gets its own charts (``attach``), fed by the viewer (``update``), made only once the
page has applied the state viser replays to it on connecting (:func:`attach_when_caught_up`), and
with a fixed padding (:func:`add_chart`). Why: viser 1.1.1's uPlot component keeps a user's zoom
as a fraction of the data's x span, saved when the data or the chart changes from the chart's x
scale; a chart made and remade within one browser task has no x scale yet (uPlot sets it in a
microtask) and the component saves uPlot's default [0, 1] instead: the chart then shows that
fraction of the run for ever (a page opened or reloaded at t = 98 s showed t = 0..1.37 s at 134 s).
A chart is remade (1) when the page's colour scheme changes, which it does once, in the task that
applies the replay's dark theme: charts that arrive with the replay (shared charts; per-browser
charts sent at the page's first camera message, which it sends before it reads the replay) are
remade at once; and (2) at every change of its panel's width unless the padding is given (the
component builds a new default padding array each time; given, a width change only resizes).
See tests/browser/test_late_page.py.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Sequence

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
#: uPlot's padding (top, right, bottom, left) [px], given so that a change of the panel's width
#: resizes the charts instead of remaking them (see the module doc); 10 px on top: the top tick's
#: label is not clipped (viser's default 0 cut it in half)
PADDING = (10, 24, 0, 0)
#: s a page may take to answer :func:`attach_when_caught_up` (it gets its charts anyway then)
CATCH_UP_TIMEOUT = 30.0
AXES = ("x", "y", "z")


#: x is simulated time in seconds, not a date (uPlot's default x scale is a time axis)
X_SCALE = {"x": uplot.Scale(time=False, auto=True)}
#: the scaled charts' y scale: at least [-0.01, 0.01] of the display unit (uPlot's soft limits,
#: mode 1: active while the data lie inside them), so that data of ~0 (rounding noise shown as 0)
#: get ticks -0.01 / 0 / 0.01, not a range of 1e-16 printed "-0 / 0 / 0"
SCALED_SCALES = {
    **X_SCALE,
    "y": uplot.Scale(auto=True, range={"min": {"soft": -0.01, "mode": 1}, "max": {"soft": 0.01, "mode": 1}}),
}


log = logging.getLogger("paraservo_viz.app")

#: the linear charts, whose values are shown scaled by 10^e (:func:`display_exponent`)
SCALED = ("errors", "v", "w")
#: the smallest display exponent: below 1e-12 of the unit a value is rounding noise (a pure
#: translation's rotational velocity, ~1e-18 rad/s), shown as 0 (see :func:`shown_values`)
MIN_EXPONENT = -12
#: a displayed value below 10^-4 of its unit is shown as 0 (uPlot prints 3 decimals; the display
#: unit keeps max|x| >= 0.005)
SHOWN_DECIMALS = 4


def display_exponent(max_abs: float, current: int = 0) -> int:
    """The power of ten e (a multiple of 3, <= 0) by which a chart's values are divided for
    display, so that its tick labels never read "0 / 0 / -0": uPlot formats ticks with at most 3
    decimals (2e-5 shows as "0"), which is enough while max|x| / 10^e >= 0.005. The ``current`` e
    is kept while max|x| / 10^e stays in [0.005, 5000] (each change remakes the charts); else e
    is the largest multiple of 3 not above log10 max|x| (the values then read 1..1000)."""
    if not np.isfinite(max_abs) or max_abs <= 0.0:
        return current
    if 0.005 <= max_abs / 10.0**current <= 5000.0:
        return current
    return max(MIN_EXPONENT, min(0, 3 * int(np.floor(np.log10(max_abs) / 3))))


def shown_values(x: np.ndarray, e: int) -> np.ndarray:
    """A chart's values in its display unit 10^e, those below 10^-SHOWN_DECIMALS of it set to 0
    (noise at that scale, on which uPlot would range its axis: "0 / 0 / -0"); the others exact."""
    y = x / 10.0**e
    return np.where(np.abs(y) < 10.0**-SHOWN_DECIMALS, 0.0, y)


def scaled_unit(unit: str, e: int) -> str:
    """A unit with the display factor of :func:`display_exponent`: ``m/s`` or ``1e-3 m/s``; a
    dimensionless one ``1`` or ``1e-6`` (not ``1e-6 1``)."""
    if e == 0:
        return unit
    return f"1e{e}" if unit == "1" else f"1e{e} {unit}"


def axes(y_label: str) -> tuple[uplot.Axis, uplot.Axis]:
    """A chart's axes with their labels: x the time [s], y ``y_label`` (with its unit)."""
    return (uplot.Axis(label="t [s]"), uplot.Axis(label=y_label))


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

    def _recreate(self, latest: dict[str, tuple[np.ndarray, ...]] | None = None) -> None:
        """Remove every browser's charts and make them anew (a new layout), showing ``latest`` (None:
        empty until the next update)."""
        with self._lock:
            # a browser that left but is not detached yet: viser's warnings that its handles are
            # gone and that messages to it will not arrive are silenced (ignore_left_page_warnings)
            self._latest = latest
            for client in list(self._clients.values()):
                for h in self._charts.pop(client.client_id, {}).values():
                    try:
                        h.remove()
                    except Exception:  # a client that just left
                        pass
                self._create(client)

    def _push(self, data: dict[str, tuple[np.ndarray, ...]]) -> None:
        """New data for every browser's charts (the caller holds the lock). A browser that just left
        (viser removes its handles before its disconnect callbacks run) loses its charts here, and
        the others get theirs all the same."""
        self._latest = data
        for client_id, charts in list(self._charts.items()):
            try:
                for name, h in charts.items():
                    h.data = data[name]
            except RuntimeError:  # "Cannot assign to 'data' on a removed GuiUplotHandle"
                self._charts.pop(client_id, None)
                self._clients.pop(client_id, None)

    def _create(self, client: viser.ClientHandle) -> None:
        raise NotImplementedError


def add_chart(
    gui: viser.GuiApi,
    data: tuple[np.ndarray, ...],
    series: tuple[uplot.Series, ...],
    title: str,
    aspect: float,
    scales: dict[str, uplot.Scale] = X_SCALE,
    y_label: str = "",
) -> viser.GuiUplotHandle:
    """One live chart: x in seconds (:data:`X_SCALE`), the axes labelled (:func:`axes`), the fixed
    :data:`PADDING`."""
    return gui.add_uplot(data, series, title=title, scales=scales, aspect=aspect, padding=PADDING, axes=axes(y_label))


def attach_when_caught_up(
    client: viser.ClientHandle,
    server: viser.ViserServer,
    charts: Sequence[BrowserCharts],
    timeout: float = CATCH_UP_TIMEOUT,
) -> None:
    """Give a newly connected page its charts once it has applied everything sent to it before
    (the replay of the GUI and its theme; see the module doc): one round trip through the page's
    message queue, which it handles in order, as viser's localStorage read. Blocks up to
    ``timeout`` s (a connect callback runs in viser's thread pool); a page that does not answer
    gets its charts then, one that left gets none."""
    try:
        client.local_storage.get_item("paraservo-viz-caught-up", timeout=timeout)
    except TimeoutError:
        log.warning("page %d did not answer in %.0f s: its charts go now", client.client_id, timeout)
    except RuntimeError:  # it left, or its browser refuses localStorage (it answered: go on)
        pass
    for c in charts:
        if client.client_id in server.get_clients():
            c.attach(client)
    if client.client_id not in server.get_clients():  # it left meanwhile (its detach may have run first)
        for c in charts:
            c.detach(client)


def chart_data(session: ServoSession) -> dict[str, tuple[np.ndarray, ...]] | None:
    """The four charts' columns from the last :data:`PLOT_WINDOW` recorded steps, decimated to
    :data:`PLOT_POINTS`: ``{"errors": (t, e1x, e1y, ...), "v": (t, vx, vy, vz), "w": (t, wx, wy, wz),
    "norm": (t, log10 |e|)}`` with t [s], e and |e| in the sensor's units (``session.feature_units``: k
    columns per line), v [m/s], w [rad/s]; None before two steps. |e| is plotted as its log10 on
    a linear axis: uPlot's own log axis labels 1e-4 "0" (at most 3 decimals).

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
        "norm": (t, np.log10(norm)),
    }


def _series(f: FeatureUnits) -> tuple[tuple[str, ...], tuple[str, ...], str]:
    """What the charts show of features: their components and units."""
    return f.components, f.units, f.norm_unit


class Plots(BrowserCharts):
    """The "Plots" folder and every connected browser's charts in it."""

    def __init__(self, gui: viser.GuiApi, n_lines: int, features: FeatureUnits = PARACATADIOPTRIC_FEATURES) -> None:
        super().__init__(gui.add_folder("Plots"))
        self.gui = gui
        self._n_lines = n_lines
        self._features = features
        #: each linear chart's display exponent (:func:`display_exponent`)
        self.exponents: dict[str, int] = dict.fromkeys(SCALED, 0)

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
            self.exponents = dict.fromkeys(SCALED, 0)
            self._recreate()

    def update(self, session: ServoSession) -> None:
        """Push the recording's last steps to every browser's charts (new charts first when the
        session's features changed their series or units; another a_p only their description)."""
        features = session.feature_units
        if _series(features) != _series(self._features):
            self.build(self._n_lines, features)
        else:
            with self._lock:
                self._features = features
        data = chart_data(session)
        if data is None:
            with self._lock:
                if self._latest is not None:  # a new recording (a load, a Reset): the old curves go
                    self._push(self._placeholders())
                    self._latest = None
            return
        with self._lock:
            if len(data["errors"]) != 1 + features.per_line * self._n_lines:  # other lines are being loaded
                return
            exponents = {
                k: display_exponent(max(float(np.abs(c).max()) for c in data[k][1:]), self.exponents[k]) for k in SCALED
            }
            shown = {
                k: (v[0], *(shown_values(c, exponents[k]) for c in v[1:])) if k in SCALED else v
                for k, v in data.items()
            }
            if exponents != self.exponents:  # other units on the axes: new charts
                self.exponents = exponents
                self._recreate(shown)
            self._push(shown)

    def _placeholders(self) -> dict[str, tuple[np.ndarray, ...]]:
        """Empty charts' data (two zeros per series): before two steps are recorded."""
        zeros = np.zeros(2)
        per_line = self._features.per_line
        return {
            "errors": (zeros,) * (1 + per_line * self._n_lines),
            "v": (zeros,) * 4,
            "w": (zeros,) * 4,
            "norm": (zeros, zeros),
        }

    def _create(self, client: viser.ClientHandle) -> None:
        n, f = self._n_lines, self._features
        data = self._latest or self._placeholders()
        colors = [_hex(c) for c in line_colors(n)]
        e = self.exponents
        err_unit, v_unit, w_unit = (
            scaled_unit(u, e[k]) for u, k in ((f.unit_label, "errors"), ("m/s", "v"), ("rad/s", "w"))
        )
        err_series = [uplot.Series(label="t [s]")]
        for i in range(n):
            for j, c in enumerate(f.components):  # solid, dashed, dotted
                label = f"e{i + 1}{c}" if len(c) == 1 else f"e{i + 1} {c}"
                style = {"dash": ((5, 4), (1, 3))[j - 1]} if j else {}
                err_series.append(uplot.Series(label=label, stroke=colors[i], width=1.5, **style))
        gui = client.gui
        t = (uplot.Series(label="t [s]"),)

        def xyz(symbol: str, unit: str) -> tuple[uplot.Series, ...]:
            return t + tuple(
                uplot.Series(label=f"{symbol}{a} [{unit}]", stroke=c, width=1.5) for a, c in zip(AXES, AXIS_COLORS)
            )

        with self.folder:  # a client's element in a server folder (the lock keeps one `with` at a time)
            charts = {
                "errors": add_chart(
                    gui, data["errors"], tuple(err_series), f"feature errors s - s* [{err_unit}] (Fig. 5)", 1.6,
                    scales=SCALED_SCALES,
                    y_label=f"s - s* [{err_unit}]",
                ),
                "v": add_chart(
                    gui, data["v"], xyz("v", v_unit), f"translational velocity [{v_unit}] (Fig. 4a)", 1.8,
                    scales=SCALED_SCALES,
                    y_label=f"v [{v_unit}]",
                ),
                "w": add_chart(
                    gui, data["w"], xyz("w", w_unit), f"rotational velocity [{w_unit}] (Fig. 4b)", 1.8,
                    scales=SCALED_SCALES,
                    y_label=f"\u03c9 [{w_unit}]",  # "omega [1e-3 rad/s]" was cut at the panel's width
                ),
                "norm": add_chart(
                    gui,
                    data["norm"],
                    t + (uplot.Series(label="log10 |e|", stroke="#dddddd", width=1.5),),
                    f"|s - s*| [{f.norm_unit}] (log scale)",
                    1.8,
                    y_label=f"log10 |e| [{f.norm_unit}]",  # "log10 of |s - s*| [1/m]" was cut on the page
                ),
            }  # fmt: skip
        self._charts[client.client_id] = charts
