"""Issue 11: a page that opens (or reloads) while the servo runs shows the present in every view.

Before the fixes the charts reached a late page with its first replay (shared charts, then
per-browser charts sent at its first camera message) and were remade in the task that applied
the replay's dark theme, before uPlot had set their x scale: viser's uPlot component then kept
uPlot's default [0, 1] s as a user zoom, so the charts of a page opened at t = 69 s showed
t = 0..4 s and crept on at a fraction of real time (see app/plots.py). Here the servo runs
at x10 to t >= 20 s of servo time with a first page open, then a second page opens while it runs;
once paused, the second page's charts must end at its status line's t, its 3D trajectory at the
sensor's position, its image be the server's and its speed control show x10. Then the first page
is reloaded and checked the same way.
"""

from __future__ import annotations

import re

import numpy as np
from pages import own_image, wait_started

from paraservo_viz.app.plots import PLOT_WINDOW
from paraservo_viz.app.scene import DRAWN_TRAJECTORY_POINTS, MAX_TRAJECTORY_POINTS, along_path
from paraservo_viz.core.se3 import inverse

SPEED = 10.0
RUN_TO_T = 20.0  # s of servo time (2 s of wall time at x10)
#: s of wall time allowed for each stretch of the run: 2 s on 2 idle cores, over 30 s when other
#: work shares them (the servo thread then falls behind real time)
RUN_WAIT_S = 120.0

#: the 3D trajectory as the page draws it: the vertices of its Line2 segments (the first one's
#: start, then every segment's end), in the world frame
_TRAJECTORY = """() => { let pts = null;
  window.__viserMutable.nodeRefFromName['/trajectory'].traverse(o => {
    const g = o.geometry && o.geometry.attributes, s = g && g.instanceStart, e = g && g.instanceEnd;
    if (e) { pts = [[s.getX(0), s.getY(0), s.getZ(0)]]; for (let i = 0; i < e.count; i++) pts.push([e.getX(i), e.getY(i), e.getZ(i)]); } });
  return pts; }"""


#: viser's own e2e testpoint: each chart's last x, its x range and its first x
_CHART_STATE = """() => Object.values((window.__viserTestpoints || {}).uplots || {}).map(
  ({chart}) => [chart.data[0][chart.data[0].length - 1], chart.scales.x.min, chart.scales.x.max, chart.over.clientWidth,
                chart.data[0][0]])"""


def chart_ends(ui) -> list[float]:
    """The x (t [s]) of the last point of every chart of the page: hover the right edge of its
    plot area, read the legend's x."""
    ends = []
    charts = ui.page.locator(".uplot")
    for i in range(charts.count()):
        chart = charts.nth(i)
        over = chart.locator(".u-over")
        box = over.bounding_box()
        over.hover(position={"x": box["width"] / 2, "y": box["height"] / 2})  # enter (uPlot syncs its rect)
        over.hover(position={"x": box["width"] - 1, "y": box["height"] / 2})
        value = chart.locator(".u-series .u-value").first
        ui.wait(lambda v=value: re.fullmatch(r"-?[\d.]+", v.inner_text().strip().replace(",", "")), 5, "a legend value")
        ends.append(float(value.inner_text().strip().replace(",", "")))
    return ends


def status_t(ui) -> float:
    m = re.search(r"t = ([\d.]+) s", ui.status_text())
    assert m, ui.status_text()
    return float(m[1])


def check_present(ui, app) -> None:
    """Every view of the page shows the paused session's present."""
    st = app.session.state()
    ui.wait(lambda: ui.status_step() == st.k, 15, "the page's status at the server's step")
    t = status_t(ui)
    assert abs(t - st.t) < 1e-6 + 0.005
    last_t = float(app.session.recent("t", 1)[0])  # the last recorded step (pose at t, twist from t)
    assert last_t > RUN_TO_T and t - last_t <= 0.02 + 1e-9
    # each chart holds the data up to t and shows it all (x range = the data's: the last PLOT_WINDOW
    # steps, 240 s; a slow page lets the servo run past that)
    first_t = float(app.session.recent("t", PLOT_WINDOW)[0])
    # laid out too: a chart just (re)made has a plot area 0 px wide until uPlot sizes it (seen once
    # in CI, on the reloaded page: the width read in that frame)
    state = ui.wait(
        lambda: (
            (c := ui.page.evaluate(_CHART_STATE))
            and len(c) == 4
            and all(abs(e - last_t) < 1e-9 and w > 0 for e, _, _, w, _ in c)
            and c
        ),
        15,
        "four charts ending at the last step, laid out",
    )
    for end, lo, hi, _width, first in state:
        assert abs(first - first_t) < 1e-9 and lo <= first + 1e-9 and abs(hi - end) < 1e-9, (state, first_t)
    # and the user sees it: the legend at the right edge of each plot area, within 2 px of time
    ends = chart_ends(ui)
    tol = 2.0 * (last_t - first_t) / min(w for _, _, _, w, _ in state)
    assert len(ends) == 4 and all(abs(e - last_t) <= tol for e in ends), (ends, last_t, tol)
    # the 3D trajectory ends at the sensor's position and passes through every camera centre the
    # server chose to draw, from the start (viser's spline had drawn 2000 points as 20 chords)
    centre = inverse(st.cMo)[:3, 3]
    drawn = ui.wait(
        lambda: (pts := ui.page.evaluate(_TRAJECTORY)) and np.allclose(pts[-1], centre, atol=1e-3) and [np.array(pts)],
        15,
        "the page's trajectory to end at the sensor",
    )[0]
    recorded = app.session.camera_positions(MAX_TRAJECTORY_POINTS)
    assert len(recorded) > DRAWN_TRAJECTORY_POINTS  # t > 20 s at dt = 0.02 s: some are left out
    sent = along_path(recorded, DRAWN_TRAJECTORY_POINTS)
    assert drawn.shape == sent.shape and np.allclose(drawn, sent, atol=1e-6), (drawn.shape, sent.shape)
    assert np.allclose(drawn[0], recorded[0], atol=1e-6)
    # the image is the server's present image (the very bytes it sent last), the speed control x10
    own_image(ui, "omnidirectional image", timeout=15, within=0.01)
    speed_box = ui.row_inputs("speed (x real time)").first
    assert float(speed_box.input_value()) == SPEED


def test_a_late_page_and_a_reload_show_the_present(app, open_ui):
    first = open_ui("late_first")
    app.speed.value = SPEED
    app.session.set_speed(SPEED)
    app.session.run()
    first.wait(lambda: app.session.state().t >= RUN_TO_T, RUN_WAIT_S, f"the servo at t >= {RUN_TO_T} s")
    second = open_ui("late_second")  # opens while the servo runs
    second.wait(lambda: app.session.state().t >= RUN_TO_T + 5.0, RUN_WAIT_S, "the servo to run on")
    app.session.pause()
    check_present(second, app)
    second.shot("late_page_second")

    app.session.run()
    before = set(app.server.get_clients())
    first.page.reload()  # while the servo runs
    first.client_id = wait_started(first.page, app, before)  # a new viser client
    first.wait(lambda: app.session.state().t >= RUN_TO_T + 15.0, RUN_WAIT_S, "the servo to run on")
    app.session.pause()
    check_present(first, app)
    first.shot("late_page_reloaded")
