"""Issue 20: the live charts a page reads (app/plots.py, joint_plots.py) and the basin figure.

What the server sends in the uPlot options: both axes labelled with their units, a top padding
(the top tick's label was cut in half), tick values that uPlot can print (its labels have at
most 3 decimals: values of a converged run, ~1e-6, printed "0 / 0 / -0": they are now shown in
a scaled unit, 1e-6 m/s), |e| as its log10 on a linear axis (uPlot's log axis printed 1e-4 as
"0"). The browser side: tests/browser/test_charts_page.py.
"""

from __future__ import annotations

import types

import numpy as np
import pytest
import viser

from paraservo_viz.app.plots import PADDING, Plots, chart_data, display_exponent, scaled_unit
from paraservo_viz.imaging.basin_figures import rate_curves
from paraservo_viz.imaging.figures import figure_rgb
from paraservo_viz.live.session import ServoSession
from paraservo_viz.scenario import Scenario
from paraservo_viz.studies.basin import BasinConfig, run_basin


@pytest.fixture(scope="module")
def server():
    s = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    yield s
    s.stop()


def _charts(server, session: ServoSession, client_id: int) -> tuple[Plots, dict]:
    plots = Plots(server.gui, len(session.scenario.lines))
    page = types.SimpleNamespace(client_id=client_id, gui=server.gui)  # a browser's charts (server GUI)
    plots.attach(page)
    plots.update(session)
    return plots, plots.charts(client_id)


def test_the_charts_have_labelled_axes_with_units_and_room_for_the_top_tick(server):
    s = ServoSession(Scenario.paper())
    for _ in range(30):
        s.step()
    _, charts = _charts(server, s, 301)
    assert PADDING[0] >= 8
    units = {"errors": "[1/m]", "v": "[m/s]", "w": "[rad/s]", "norm": "[1/m]"}
    for name, h in charts.items():
        x, y = h.axes
        assert x["label"] == "t [s]" and units[name] in y["label"], (name, h.axes)
        assert h.padding == PADDING
    assert charts["norm"].axes[1]["label"].startswith("log10")
    norm = s.trajectory().error_norm
    np.testing.assert_allclose(charts["norm"].data[1], np.log10(norm))  # |e| as log10 on a linear axis
    assert "y" not in (charts["norm"].scales or {})  # not uPlot's log distribution


def test_display_exponent_keeps_tick_labels_printable():
    assert display_exponent(0.25) == 0 and display_exponent(12.0) == 0  # ticks 0.1, 0.2 / 5, 10: fine
    assert display_exponent(0.004) == -3 and display_exponent(2e-5) == -6 and display_exponent(3e-10) == -12
    assert display_exponent(0.25, current=-3) == -3  # kept (250 in 1e-3 units)
    assert display_exponent(30.0, current=-3) == 0  # 30000 in 1e-3 units: back
    assert display_exponent(0.0, current=-6) == -6 and display_exponent(np.nan) == 0
    assert display_exponent(1e-18) == -12  # the floor: below, rounding noise
    assert scaled_unit("m/s", 0) == "m/s" and scaled_unit("m/s", -6) == "1e-6 m/s"
    assert scaled_unit("1", 0) == "1" and scaled_unit("1", -6) == "1e-6"  # not "1e-6 1"


def test_a_converged_run_is_shown_in_scaled_units_not_as_zeros(server):
    """A start 1e-6 m from the target (no noise): velocities ~1e-7 m/s are shown in 1e-9 m/s (or
    1e-6), every value between 0.005 and 5000 of the unit, the unit in the title, axis and legend."""
    sc = Scenario.paper().replace(noise_px=0.0)
    r = sc.desired_pose.copy()
    r[:3] += 1e-6
    s = ServoSession(sc.replace(initial_pose=r))
    for _ in range(40):
        s.step()
    plots, charts = _charts(server, s, 302)
    raw = chart_data(s)
    for name in ("errors", "v"):
        e = plots.exponents[name]
        assert e < 0, (name, e)
        shown = max(float(np.abs(c).max()) for c in charts[name].data[1:])
        assert 0.005 <= shown <= 5000.0, (name, shown)
        np.testing.assert_allclose(charts[name].data[1], raw[name][1] / 10.0**e, atol=1e-4)
        assert f"[1e{e} " in charts[name].title and f"[1e{e} " in charts[name].axes[1]["label"]
    # a pure translation: the rotational velocity is rounding noise (~1e-18 rad/s), shown as 0
    assert max(float(np.abs(c).max()) for c in raw["w"][1:]) < 1e-15
    assert plots.exponents["w"] == -12 and all(np.all(np.abs(c) <= 1e-3) for c in charts["w"].data[1:])
    assert charts["w"].scales["y"]["range"]["max"]["soft"] == 0.01  # a range of at least +-0.01 of the unit
    assert charts["v"].series[1]["label"] == f"vx [1e{plots.exponents['v']} m/s]"


def test_the_basin_legend_is_inside_its_figure():
    """The rate-curves legend (right of the plots) was cut at the figure's right edge."""
    res = run_basin(Scenario.paper(), BasinConfig(samples=8, cameras=("omni", "perspective"), steps=300))
    fig = rate_curves(res)
    img = figure_rgb(fig, dpi=105)
    (legend,) = fig.legends
    box = legend.get_window_extent()
    h, w = img.shape[:2]
    assert 0 <= box.x0 and box.x1 <= w and 0 <= box.y0 and box.y1 <= h, (box, (w, h))
    for text in legend.get_texts():
        b = text.get_window_extent()
        assert b.x1 <= w, (text.get_text(), b, w)


def test_a_new_recording_empties_the_charts_at_once(server):
    """A load or a Reset (0 steps recorded) left the old run's curves on the charts until two new
    steps were recorded (the status said 0 recorded)."""
    session = ServoSession(Scenario.paper())
    for _ in range(30):
        session.step()
    plots, charts = _charts(server, session, 302)
    assert len(charts["norm"].data[0]) == 30
    session.reset()
    plots.update(session)
    assert all(np.array_equal(c, np.zeros(2)) for h in charts.values() for c in h.data), charts["norm"].data
    for _ in range(3):
        session.step()
    plots.update(session)
    assert len(charts["norm"].data[0]) == 3  # the new run's
