"""Convergence-basin figures with matplotlib: success-rate heat maps per camera and interaction mode,
and success rate against each displacement with binomial (Wilson) confidence intervals.

Units are the CLI's and the CSV's: translation [m], rotation [rad]. The colour map is ``cividis``
(perceptually uniform and readable with colour-vision deficiencies); every cell shows its rate in
% and its sample count; a cell without samples is hatched and said so in the caption.
"""

from __future__ import annotations

import math

import matplotlib as mpl
import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator, PercentFormatter

from ..core.kernels import FloatArray
from ..studies.basin import FIGURE_FILES, BasinResult
from .figures import RC, figure_bytes, freeze_layout, note_below

#: A (camera, mode) label longer than this many characters (a sweep's, with its grid point) puts
#: the heatmaps' rates on a second title line and the rate curves' legend below the axes.
LONG_LABEL = 24

#: z of the two-sided 95 % normal quantile, for the Wilson intervals.
Z95 = 1.959963984540054
COLORMAP = "cividis"


def wilson_interval(hits: FloatArray, counts: FloatArray, z: float = Z95) -> tuple[FloatArray, FloatArray]:
    """Wilson score interval of a binomial proportion ``hits / counts`` (NaN where counts = 0):
    centre ``(p + z^2/2n) / (1 + z^2/n)``, half width ``z sqrt(p (1 - p)/n + z^2/4n^2) / (1 + z^2/n)``."""
    hits, n = np.asarray(hits, dtype=float), np.asarray(counts, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        p = hits / n
        den = 1.0 + z * z / n
        centre = (p + z * z / (2.0 * n)) / den
        half = z * np.sqrt(p * (1.0 - p) / n + z * z / (4.0 * n * n)) / den
    return centre - half, centre + half


def _cells(result: BasinResult, key: tuple[str, str]) -> tuple[FloatArray, FloatArray]:
    """(rate, count) on the (translation bin, rotation bin) grid of ``result.grid``."""
    rate = result.grid(key)
    b = result.config.bins
    ti = np.clip((result.translation / result.config.max_translation * b).astype(int), 0, b - 1)
    ri = np.clip((result.rotation / result.config.max_rotation * b).astype(int), 0, b - 1)
    counts = np.zeros((b, b))
    np.add.at(counts, (ti, ri), 1.0)
    return rate, counts


def heatmaps(result: BasinResult, freeze: bool = True) -> Figure:
    """One heat map per (camera, mode): success rate [%] over initial translation [m] (rows) and
    rotation [rad] (columns), each cell with its rate and sample count, one shared colour bar.
    ``freeze`` False: the layout is left to the first save (:func:`basin_figure_files`)."""
    cfg = result.config
    keys = list(result.runs)
    cols = min(len(keys), 3)
    rows = math.ceil(len(keys) / cols)
    b = cfg.bins
    cell_font = 6.0 if b <= 6 else 4.5 if b <= 12 else 0.0  # no text in cells too small to read
    with mpl.rc_context(RC | {"axes.grid": False}):
        fig = Figure(figsize=(2.9 * cols + 1.0, 2.7 * rows + 0.9), layout="constrained")
        axes = fig.subplots(rows, cols, squeeze=False)
        extent = (0.0, cfg.max_rotation, cfg.max_translation, 0.0)
        image = None
        empty_cells = 0
        # a sweep's keys carry its grid point ("current g=0.5 noise=1px"): the rate on a second
        # line of every title, which would otherwise run into the next panel's
        split = "\n" if max(len(f"{c} / {m}") for c, m in keys) > LONG_LABEL else ": "
        for ax, key in zip(axes.flat, keys):
            rate, counts = _cells(result, key)
            image = ax.imshow(
                100.0 * rate, cmap=COLORMAP, vmin=0.0, vmax=100.0, extent=extent, aspect="auto", interpolation="nearest"
            )
            empty = counts == 0
            empty_cells += int(empty.sum())
            dt, dr = cfg.max_translation / b, cfg.max_rotation / b
            for i, j in zip(*np.nonzero(empty)):
                ax.add_patch(
                    mpl.patches.Rectangle(
                        (j * dr, i * dt), dr, dt, facecolor="0.92", edgecolor="0.6", hatch="///", linewidth=0.0
                    )
                )
            if cell_font:
                for i in range(b):
                    for j in range(b):
                        if counts[i, j]:
                            v = 100.0 * rate[i, j]
                            ax.text(
                                (j + 0.5) * dr,
                                (i + 0.5) * dt,
                                f"{v:.0f}%\nn={counts[i, j]:.0f}",
                                ha="center",
                                va="center",
                                fontsize=cell_font,
                                color="black" if v > 55 else "white",
                            )
            overall = 100.0 * float(np.mean(result.runs[key]["success"]))
            rate_text = f"{overall:.1f}% of {len(result.translation)}"
            ax.set_title(f"{key[0]} / {key[1]}{split}{rate_text}", loc="left")
            ax.set_xlabel("initial rotation [rad]")
            ax.set_ylabel("initial translation [m]")
            ax.xaxis.set_major_locator(MaxNLocator(5))
            ax.yaxis.set_major_locator(MaxNLocator(5))
        for ax in axes.flat[len(keys) :]:
            ax.set_visible(False)
        bar = fig.colorbar(image, ax=list(axes.flat[: len(keys)]), shrink=0.9)
        bar.set_label("success rate [%]")
        note = (
            f"{cfg.samples} random starts (seed {cfg.seed}), {cfg.steps} steps each; success: final pose within "
            f"{cfg.translation_tol * 1000:g} mm and {np.degrees(cfg.rotation_tol):g} deg, every line kept usable"
        )
        if empty_cells:
            note += "; hatched: no sample in that cell"
        if not cell_font:
            note += "; rates and sample counts per cell: basin_rates.csv"
        fig.suptitle("convergence basin", fontsize=9.5)
        note_below(fig, note)
    return freeze_layout(fig) if freeze else fig


def rate_curves(result: BasinResult, freeze: bool = True) -> Figure:
    """Success rate [%] against the initial translation [m] and rotation [rad] (bin centres), one
    curve per (camera, mode), with 95 % Wilson intervals; the legend beside the data."""
    cfg = result.config
    below = max((len(f"{c} / {m}") for c, m in result.runs), default=0) > LONG_LABEL
    with mpl.rc_context(RC):
        rows = math.ceil(len(result.runs) / 2) if below else 0  # the legend's, below the axes
        fig = Figure(figsize=(7.2, 2.8 + 0.2 * rows + (0.3 if below else 0.0)), layout="constrained")
        axes = fig.subplots(1, 2, sharey=True)
        markers = "osD^v<>"
        for ax, axis, label in zip(
            axes, ("translation", "rotation"), ("initial translation [m]", "initial rotation [rad]")
        ):
            for k, key in enumerate(result.runs):
                centres, rate, counts = result.rate_by(key, axis)
                lo, hi = wilson_interval(rate * counts, counts)
                ok = counts > 0
                line = ax.plot(
                    centres[ok],
                    100.0 * rate[ok],
                    marker=markers[k % len(markers)],
                    markersize=3.5,
                    label=f"{key[0]} / {key[1]}",
                )[0]
                ax.fill_between(
                    centres[ok], 100.0 * lo[ok], 100.0 * hi[ok], color=line.get_color(), alpha=0.18, linewidth=0.0
                )
            top = cfg.max_translation if axis == "translation" else cfg.max_rotation
            ax.set_xlim(0.0, top)
            ax.set_xlabel(label)
            ax.xaxis.set_major_locator(MaxNLocator(6))
        axes[0].set_ylabel("success rate [%]")
        axes[0].set_ylim(-2.0, 102.0)
        axes[0].yaxis.set_major_formatter(PercentFormatter(decimals=0))
        # a figure legend "outside": the constrained layout makes room for it (an axes legend
        # anchored right of the axes was cut at the figure's edge)
        handles, labels = axes[1].get_legend_handles_labels()
        if below:  # a sweep's grid points: below, in columns
            fig.legend(handles, labels, loc="outside lower center", frameon=False, ncols=2, title="camera / L")
        else:
            fig.legend(handles, labels, loc="outside right upper", frameon=False, title="camera / L")
        fig.suptitle(
            f"success rate per bin ({cfg.samples} starts, {cfg.bins} bins; bands: 95 % Wilson intervals)", fontsize=9.0
        )
    return freeze_layout(fig) if freeze else fig


def basin_figure_files(result: BasinResult, dpi: int | None = None) -> dict[str, bytes]:
    """The figures ``basin`` and ``sweep`` write: ``basin_heatmap`` and ``basin_rates``, each as
    PNG (``dpi``) and PDF. Each figure is drawn once per format: the PNG's draw runs the layout
    engine, which is then switched off, so the PDF has the same geometry without a layout pass
    of its own (nor the extra draw of :func:`~.figures.freeze_layout`)."""
    files: dict[str, bytes] = {}
    heat_png, heat_pdf, rates_png, rates_pdf = FIGURE_FILES
    figures = ((heat_png, heat_pdf, heatmaps(result, freeze=False)), (rates_png, rates_pdf, rate_curves(result, False)))
    for png, pdf, fig in figures:
        files[png] = figure_bytes(fig, "png", dpi)
        fig.set_layout_engine("none")
        files[pdf] = figure_bytes(fig, "pdf", dpi)
    return files
