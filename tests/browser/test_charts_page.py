"""Issue 20: what the live charts show in a real page (the server's options: tests/app/test_charts.py).

A converged run (a start 1e-6 m from the target, no noise) is plotted; the page's uPlot charts
(viser's e2e testpoints give each uPlot instance) must show: both axes labelled with a unit, y
tick labels that differ from each other and never read "-0" (uPlot prints at most 3 decimals:
the values are shown in a scaled unit), and the top tick's label inside the chart (not cut at
its top edge). The screenshot is test-artifacts/browser/charts_converged.png.
"""

from __future__ import annotations

from paraservo_viz.scenario import Scenario

#: for each chart: its title, axis labels, y tick labels, and the page y of its top y tick's
#: centre relative to the chart's canvas top [CSS px]
_CHARTS = """() => Object.values((window.__viserTestpoints || {}).uplots || {}).map(({chart}) => {
  const y = chart.axes[1], splits = y._splits || [], vals = y._values || [];
  let top = null;
  for (let i = 0; i < splits.length; i++) if (vals[i] !== '' && vals[i] != null) {
    const p = chart.valToPos(splits[i], 'y') + chart.bbox.top / devicePixelRatio;
    top = top === null ? p : Math.min(top, p); }
  return {title: chart.root.querySelector('.u-title')?.textContent, labels: chart.axes.map(a => a.label),
          ticks: vals.filter(v => v !== '' && v != null), top: top, n: chart.data[0].length}; })"""


def test_the_charts_of_a_converged_run_read_well(app, ui):
    sc = Scenario.paper().replace(noise_px=0.0)
    r = sc.desired_pose.copy()
    r[:3] += 1e-6
    app._load(sc.replace(initial_pose=r))
    for _ in range(40):
        app.session.step()
    charts = ui.wait(
        lambda: (
            (c := ui.page.evaluate(_CHARTS))
            and len(c) == 4
            and all(x["n"] == 40 and len(x["ticks"]) >= 2 for x in c)
            and c
        ),
        20,
        "the page's four charts drawn with the 40 steps",
    )
    for c in charts:
        x_label, y_label = c["labels"]
        assert x_label == "t [s]" and "[" in y_label and y_label.endswith("]"), c
        ticks = c["ticks"]
        assert len(set(ticks)) == len(ticks), c  # no "0 / 0"
        assert "-0" not in ticks, c
        assert c["top"] >= 6.0, c  # the top label (12 px high) is not cut at the canvas edge
    v = next(c for c in charts if c["title"].startswith("translational velocity"))
    assert "[1e-" in v["title"] and "[1e-" in v["labels"][1]  # shown in a scaled unit
    ui.page.locator(".uplot").first.scroll_into_view_if_needed()
    ui.shot("charts_converged")
