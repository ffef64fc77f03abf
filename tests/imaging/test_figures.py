"""Publication figures (matplotlib): content checked artist by artist, not only that a file appears."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import PolyCollection
from matplotlib.image import AxesImage
from matplotlib.patches import Rectangle

from paraservo_viz import ParaservoError, Scenario, Simulator, pose_to_matrix, simulate
from paraservo_viz.core.features import conic_to_pixel, line_conic
from paraservo_viz.core.se3 import pose_error
from paraservo_viz.imaging.basin_figures import heatmaps, rate_curves, wilson_interval
from paraservo_viz.imaging.figures import (
    PANELS,
    RunData,
    RunInfo,
    decimate,
    figure_bytes,
    figure_format,
    parse_panels,
    run_figure,
)
from paraservo_viz.imaging.omni_figure import omni_figure
from paraservo_viz.imaging.style import line_colors
from paraservo_viz.studies.basin import BasinConfig, run_basin

MAGIC = {"png": b"\x89PNG", "pdf": b"%PDF", "svg": b"<?xml"}


@pytest.fixture(scope="module")
def run():
    sc = Scenario.paper().replace(max_steps=300)
    return sc, simulate(sc)


def _texts(fig) -> list[str]:
    return [t.get_text() for t in fig.findobj(lambda a: hasattr(a, "get_text") and not hasattr(a, "get_xdata"))]


def test_run_figure_has_the_papers_panels_with_units_and_data(run):
    sc, tr = run
    fig = run_figure(RunData.from_trajectory(tr), RunInfo.from_scenario(sc, tr.stop_reason))
    axes = fig.axes
    assert len(axes) == sum(n for _, n in PANELS.values()) == 6
    ylabels = [ax.get_ylabel() for ax in axes]
    assert ylabels == [
        r"$s - s^*$ [1/m]",
        "translational [m/s]",
        "rotational [rad/s]",
        r"$\|s - s^*\|$ [1/m]",
        "translation error [m]",
        "rotation error [rad]",
    ]
    assert axes[-1].get_xlabel() == "t [s]"
    errors, trans, rot, norm, te_ax, re_ax = axes
    colours = line_colors(3) / 255.0
    for i in range(3):  # Fig. 5: e_x solid and e_y dashed of each line, in the line's colour
        ex, ey = errors.lines[2 * i], errors.lines[2 * i + 1]
        assert np.array_equal(ex.get_xdata(), tr.t) and np.array_equal(ex.get_ydata(), tr.error[:, 2 * i])
        assert np.array_equal(ey.get_ydata(), tr.error[:, 2 * i + 1]) and ey.get_linestyle() == "--"
        assert np.allclose(ex.get_color(), colours[i]) and np.allclose(ey.get_color(), colours[i])
        assert ex.get_label() == f"line {i + 1}: $e_x$"
    for k in range(3):  # Fig. 4
        assert np.array_equal(trans.lines[k].get_ydata(), tr.twist[:, k])
        assert np.array_equal(rot.lines[k].get_ydata(), tr.twist[:, 3 + k])
    assert norm.get_yscale() == "log" and np.array_equal(norm.lines[0].get_ydata(), tr.error_norm)
    te, re = pose_error(pose_to_matrix(tr.pose), pose_to_matrix(sc.desired_pose))
    assert np.allclose(te_ax.lines[0].get_ydata(), te) and np.allclose(re_ax.lines[0].get_ydata(), re)
    assert te_ax.get_yscale() == "log" and re_ax.get_yscale() == "log"
    title = fig._suptitle.get_text()
    for words in ("paper", "L: current", "lambda = 0.5 1/s", "noise 1 px (seed 0)", "features: analytic"):
        assert words in title
    assert any(f"{len(tr)} steps; {tr.stop_reason}" in t for t in _texts(fig))
    for ax in (errors, trans, rot, norm):  # legends beside the data, not on it
        assert ax.get_legend().get_bbox_to_anchor().x0 > ax.get_window_extent().x1 - 1


def test_a_long_run_is_drawn_through_its_min_max_envelope():
    """decimate: more than 2 x columns samples -> per column of consecutive samples its min and max
    (a NaN kept as a gap), first and last, in time order; shorter curves untouched."""
    rng = np.random.default_rng(1)
    t = np.arange(9001) * 0.01
    y = np.sin(3 * t) + 0.1 * rng.normal(size=t.size)
    y[4000:4003] = np.nan
    td, yd = decimate(t, y, 100)
    assert 100 <= len(td) <= 202 and np.all(np.diff(td) > 0)
    assert td[0] == t[0] and td[-1] == t[-1] and np.isnan(yd).any()
    column = np.arange(t.size) * 100 // t.size
    kept_column = column[np.searchsorted(t, td)]
    for c in (0, 37, 99):  # each column's extremes are drawn
        ours = y[column == c]
        drawn = yd[kept_column == c]
        assert np.nanmax(drawn) == np.nanmax(ours) and np.nanmin(drawn) == np.nanmin(ours)
    assert np.array_equal(yd, y[np.searchsorted(t, td)], equal_nan=True)  # points of the curve, not new values
    t_short, y_short = t[:200], y[:200]
    assert all(a is b for a, b in zip(decimate(t_short, y_short, 100), (t_short, y_short)))
    K = 9000  # through run_figure: every curve of a 9000-step run has at most 2 x DRAW_COLUMNS + 2 points
    run = RunData(
        t=np.arange(K) * 0.01,
        twist=rng.normal(size=(K, 6)),
        error=rng.normal(size=(K, 6)),
        error_norm=np.abs(rng.normal(size=K)) + 1e-3,
        pose=np.tile([0.0, 0.0, 1.0, 0.0, 0.0, 0.1], (K, 1)) + 1e-3 * rng.normal(size=(K, 6)),
        desired_pose=np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0]),
    )
    fig = run_figure(run)
    curves = [ln for ax in fig.axes for ln in ax.lines]
    assert len(curves) == 6 + 6 + 1 + 2
    assert all(len(ln.get_xdata()) <= 4002 for ln in curves)
    assert max(np.nanmax(ln.get_ydata()) for ln in fig.axes[1].lines) == run.twist[:, :3].max()


def test_run_figure_panels_are_chosen_and_checked(run):
    sc, tr = run
    fig = run_figure(RunData.from_trajectory(tr), what=("norm", "velocities"))
    assert [ax.get_title(loc="left") for ax in fig.axes] == ["error norm", "camera velocity (Fig. 4)", ""]
    assert parse_panels("errors, pose,errors") == ("errors", "pose")
    for bad in ("errors,speed", "", ",,"):
        with pytest.raises(ParaservoError, match="--what"):
            parse_panels(bad)


def test_figures_are_written_in_each_format_deterministically(run, tmp_path):
    sc, tr = run
    fig = run_figure(RunData.from_trajectory(tr), RunInfo.from_scenario(sc))
    for fmt, magic in MAGIC.items():
        data = figure_bytes(fig, fmt)
        assert data.startswith(magic) and len(data) > 5000
        assert figure_bytes(fig, fmt) == data  # same bytes again: no dates, fixed layout and hash salt
    assert figure_format("a/b.PDF") == "pdf"
    for bad in ("x.jpg", "x", "x.png.txt"):
        with pytest.raises(ParaservoError, match="png, .pdf or .svg"):
            figure_format(bad)


def test_run_data_from_exported_columns_matches_the_trajectory(run, tmp_path):
    sc, tr = run
    from paraservo_viz.export import read_table, write_trajectory

    path = tmp_path / "run.csv"
    write_trajectory(tr, path, sc)
    a, b = RunData.from_trajectory(tr), RunData.from_columns(read_table(path), sc.desired_pose)
    for name in ("t", "twist", "error", "error_norm", "pose"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    with pytest.raises(ParaservoError, match="no column 'error_norm'"):
        RunData.from_columns({k: v for k, v in read_table(path).items() if k != "error_norm"}, sc.desired_pose)


def test_wilson_interval_known_values():
    lo, hi = wilson_interval(np.array([5.0, 0.0, 10.0, 0.0]), np.array([10.0, 10.0, 10.0, 0.0]))
    assert lo[0] == pytest.approx(0.2366, abs=1e-4) and hi[0] == pytest.approx(0.7634, abs=1e-4)
    assert lo[1] == 0.0 and hi[1] == pytest.approx(0.2775, abs=1e-4)  # 0 of 10: not a zero-width interval
    assert hi[2] == pytest.approx(1.0) and lo[2] == pytest.approx(0.7225, abs=1e-4)
    assert np.isnan(lo[3]) and np.isnan(hi[3])


@pytest.fixture(scope="module")
def basin():
    sc = Scenario.paper().replace(noise_px=0.0)
    return run_basin(sc, BasinConfig(samples=40, modes=("current",), steps=1500, bins=6))


def test_basin_heatmaps_show_rates_counts_units_and_empty_cells(basin):
    fig = heatmaps(basin)
    images = [a for a in fig.findobj(AxesImage)]
    assert len(images) == len(basin.runs) == 2
    assert all(im.get_cmap().name == "cividis" and im.get_clim() == (0.0, 100.0) for im in images)
    bars = [ax for ax in fig.axes if ax.get_label() == "<colorbar>"]
    assert len(bars) == 1 and bars[0].get_ylabel() == "success rate [%]"
    panels = [ax for ax in fig.axes if ax.get_label() != "<colorbar>" and ax.get_visible()]
    for ax, key, im in zip(panels, basin.runs, images):
        assert ax.get_xlabel() == "initial rotation [rad]" and ax.get_ylabel() == "initial translation [m]"
        assert np.allclose(im.get_array().filled(np.nan), 100.0 * basin.grid(key), equal_nan=True)
        cells = [t.get_text() for t in ax.texts]
        counts = [int(c.split("n=")[1]) for c in cells]
        assert sum(counts) == basin.config.samples and all("%" in c for c in cells)
        empty = int(np.isnan(basin.grid(key)).sum())
        assert empty > 0  # 40 samples in 36 cells: some are empty, and shown so
        hatched = [p for p in ax.patches if isinstance(p, Rectangle) and p.get_hatch()]
        assert len(hatched) == empty and len(cells) == 36 - empty
    assert any("hatched: no sample in that cell" in t for t in _texts(fig))


def test_basin_rate_curves_have_wilson_bands_and_an_outside_legend(basin):
    fig = rate_curves(basin)
    ax_t, ax_r = fig.axes[:2]
    assert ax_t.get_xlabel() == "initial translation [m]" and ax_r.get_xlabel() == "initial rotation [rad]"
    assert ax_t.get_ylabel() == "success rate [%]"
    for ax, axis in ((ax_t, "translation"), (ax_r, "rotation")):
        assert len(ax.lines) == len(basin.runs)
        assert len([c for c in ax.collections if isinstance(c, PolyCollection)]) == len(basin.runs)
        for line, key in zip(ax.lines, basin.runs):
            centres, rate, counts = basin.rate_by(key, axis)
            assert np.allclose(line.get_ydata(), 100 * rate[counts > 0])
        assert len(ax.get_xticks()) >= 4  # regular ticks, not only 0 and the maximum
    assert ax_r.get_legend() is None and len(fig.legends) == 1  # one figure legend, beside the data
    legend = fig.legends[0]
    assert [t.get_text() for t in legend.get_texts()] == [f"{c} / {m}" for c, m in basin.runs]
    canvas = FigureCanvasAgg(fig)
    canvas.draw()  # the constrained layout places the legend
    renderer = canvas.get_renderer()
    box = legend.get_window_extent(renderer)
    assert box.x0 > ax_r.get_window_extent(renderer).x1 - 1  # right of the plots, not over the curves
    assert box.x1 <= fig.bbox.x1 + 0.5 and box.y0 >= -0.5  # and wholly inside the figure (not cut off)


def test_a_sweeps_long_labels_overlap_nothing_in_the_basin_figures(basin):
    """A sweep's (camera, mode) labels carry their grid point ("current g=0.5 noise=1px"): every
    heatmap title stays over its own panel (the rate on a second line), and the rate curves'
    legend goes below the axes, clear of the title and inside the figure (it ran into both)."""
    import dataclasses

    keys = [("omni", f"current g={g:g} noise={n}px") for g in (0.5, 1, 2) for n in (0, 1)]
    runs = {k: basin.runs[next(iter(basin.runs))] for k in keys}
    sweep_like = dataclasses.replace(basin, runs=runs)
    fig = heatmaps(sweep_like)
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    r = canvas.get_renderer()
    panels = [ax for ax in fig.axes if ax.get_label() != "<colorbar>" and ax.get_visible()]
    assert len(panels) == 6
    for ax in panels:
        title = ax.title.get_window_extent(r)
        assert "\n" in ax.get_title(loc="left")
        for other in panels:
            if other is not ax:
                assert not title.overlaps(other.title.get_window_extent(r)), ax.get_title(loc="left")
    fig = rate_curves(sweep_like)
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    r = canvas.get_renderer()
    legend = fig.legends[0].get_window_extent(r)
    assert not legend.overlaps(fig._suptitle.get_window_extent(r))
    assert legend.y1 <= min(ax.get_window_extent(r).y0 for ax in fig.axes[:2])  # below the axes
    assert legend.x0 >= -0.5 and legend.x1 <= fig.bbox.x1 + 0.5 and legend.y0 >= -0.5


def test_omni_figure_draws_the_model_with_legend_and_caption():
    sc = Scenario.paper()
    sim = Simulator(sc)
    st = sim.evaluate()
    fig = omni_figure(sc, sim.cMo, measurement=st.measurement, step=0)
    ax = fig.axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    for words in (
        "line 1",
        "conic at the pose shown",
        "desired conic",
        r"$K\,(a_p^2 s, 1)$",
        "fitted conic",
        "noisy image points",
    ):
        assert any(words in lab for lab in labels), words
    texts = _texts(fig)
    assert any("t = 0.000, 0.000, 1.000 m" in t and "noise 1 px" in t and "step 0" in t for t in texts)
    assert {"0°", "90°", "180°", "270°", "+30°", "+60°", "0° (horizon)"} <= set(texts)
    # the thick curves are the lines' visible arcs: their vertices lie on the lines' pixel conics
    n_c, _ = sc.lines.in_camera(sim.cMo)
    colours = line_colors(3) / 255.0
    for i in range(3):
        C = conic_to_pixel(line_conic(n_c[i], sc.camera.a_p), sc.camera.K)
        arcs = [ln for ln in ax.lines if ln.get_linewidth() == 1.8 and np.allclose(ln.get_color(), colours[i])]
        assert arcs
        for ln in arcs:
            p = np.column_stack([ln.get_xdata(), ln.get_ydata(), np.ones(len(ln.get_xdata()))])
            residual = np.einsum("ki,ij,kj->k", p, C, p) / np.linalg.norm(C)
            assert np.max(np.abs(residual)) < 1e-6 * np.max(np.sum(p * p, axis=1))
