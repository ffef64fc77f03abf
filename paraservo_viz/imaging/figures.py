"""Publication figures of a run with matplotlib: the paper's Fig. 4 (velocities) and Fig. 5 (feature
errors), |e| on a log axis and the pose error, with units on every axis and a title block.

matplotlib is used through :class:`matplotlib.figure.Figure` only (no pyplot, no global backend
state: safe in a server thread); :func:`save_figure` writes PNG, PDF or SVG deterministically (no
dates in the metadata, a fixed SVG hash salt), so the same run gives the same bytes.

Data come from a :class:`RunData`: per-step arrays with their units, built from a
:class:`~paraservo_viz.sim.trajectory.Trajectory` (:meth:`RunData.from_trajectory`) or from an
exported table (:meth:`RunData.from_columns`). Line colours are :func:`.style.line_colors`, as in
the omni image and the 3D view; lines are numbered from 1.
"""

from __future__ import annotations

import io
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib as mpl
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ..core.kernels import FloatArray
from ..core.se3 import pose_error, pose_to_matrix
from ..errors import ParaservoError
from ..sensors import PARACATADIOPTRIC_FEATURES, FeatureUnits
from .panels import FIGURE_FORMATS, PANELS
from .style import AXIS_COLORS, line_colors

#: Matplotlib settings of every figure: print-friendly sizes, no chart junk, deterministic output.
RC = {
    "font.size": 8.5,
    "axes.titlesize": 9.0,
    "axes.labelsize": 8.5,
    "legend.fontsize": 7.5,
    "xtick.labelsize": 7.5,
    "ytick.labelsize": 7.5,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "lines.linewidth": 1.2,
    "svg.hashsalt": "paraservo-viz",
    "svg.fonttype": "path",
    "pdf.fonttype": 42,
}
_AXES = ("x", "y", "z")
#: Columns of the min/max envelope a long run's curves are drawn with (:func:`decimate`): more than
#: the run figure's axes have pixels at 300 dpi (~5.8 in wide: 1750 px), so the picture is the same.
DRAW_COLUMNS = 2000


@dataclass(frozen=True)
class RunInfo:
    """What the title block says about a run: scenario name, interaction mode, gain [1/s] (or
    "adaptive"), noise [px], seed, feature source, stop reason; ``changed``: what changed during
    the run (the trajectory's ``changed``: the title's values are then those at its end)."""

    name: str = "run"
    mode: str = ""
    gain: str = ""
    noise_px: float | None = None
    seed: int | None = None
    features: str = ""
    stop_reason: str = ""
    changed: tuple[str, ...] = ()

    @classmethod
    def from_scenario(cls, scenario, stop_reason: str = "", changed: Sequence[str] = ()) -> RunInfo:
        """The title block of a :class:`~paraservo_viz.scenario.scenario.Scenario`'s run (its
        values at the run's end where ``changed`` is not empty)."""
        g = scenario.control.gain
        gain = f"{g:g} 1/s" if isinstance(g, float) else "adaptive"
        return cls(
            scenario.name,
            scenario.control.interaction,
            gain,
            scenario.noise_px,
            scenario.seed,
            scenario.feature_source,
            stop_reason,
            tuple(changed),
        )

    def title(self) -> str:
        parts = [self.name]
        if self.mode:
            parts.append(f"L: {self.mode}")
        if self.gain:
            parts.append(f"lambda = {self.gain}")
        if self.noise_px is not None:
            parts.append(f"noise {self.noise_px:g} px" + (f" (seed {self.seed})" if self.seed is not None else ""))
        if self.features:
            parts.append(f"features: {self.features}")
        title = ",  ".join(parts)
        if self.changed:
            what = [f"the {w}" for w in self.changed]
            words = what[0] if len(what) == 1 else ", ".join(what[:-1]) + " and " + what[-1]
            title += f"\n({words} changed during the run: the values at its end; see the events)"
        return title


@dataclass(frozen=True)
class RunData:
    """Per-step arrays of a run (K steps, N lines of k features): t [s], twist (K, 6) [m/s, rad/s],
    error (K, k N) = s - s* and error_norm (K,) in the units of ``features`` (the sensor's: 1/m for
    the paper's camera), pose (K, 6) cMo, desired_pose (6,)."""

    t: FloatArray
    twist: FloatArray
    error: FloatArray
    error_norm: FloatArray
    pose: FloatArray
    desired_pose: FloatArray
    features: FeatureUnits = PARACATADIOPTRIC_FEATURES

    @property
    def n_lines(self) -> int:
        return self.error.shape[1] // self.features.per_line

    @classmethod
    def from_trajectory(cls, tr) -> RunData:
        """From a :class:`~paraservo_viz.sim.trajectory.Trajectory`."""
        return cls(tr.t, tr.twist, tr.error, tr.error_norm, tr.pose, tr.desired_pose, tr.feature_units)

    @classmethod
    def from_columns(
        cls,
        table: Mapping[str, np.ndarray],
        desired_pose: Sequence[float],
        features: FeatureUnits = PARACATADIOPTRIC_FEATURES,
    ) -> RunData:
        """From an exported table (``export.read_table``): columns ``t``, ``tx..tuz``, ``vx..wz``,
        ``e{i}_x``, ``e{i}_y`` (and ``e{i}_z`` with 3 features per line; lines numbered from 0 or
        from 1), ``error_norm``; ``features`` the export's (``export.features_of`` its metadata)."""
        axes = features.columns
        try:
            t = np.asarray(table["t"], dtype=float)
            pose = np.column_stack([table[k] for k in ("tx", "ty", "tz", "tux", "tuy", "tuz")])
            twist = np.column_stack([table[k] for k in ("vx", "vy", "vz", "wx", "wy", "wz")])
            lines = sorted({int(k[1:-2]) for k in table if k.startswith("e") and k[-2] == "_" and k[1:-2].isdigit()})
            error = (
                np.column_stack([table[f"e{i}_{c}"] for i in lines for c in axes]) if lines else np.zeros((len(t), 0))
            )
            norm = np.asarray(table["error_norm"], dtype=float)
        except KeyError as exc:
            raise ParaservoError(f"the trajectory has no column {exc.args[0]!r}: not a paraservo-viz export?") from None
        return cls(t, twist, error, norm, pose, np.asarray(desired_pose, dtype=float), features)

    def pose_errors(self) -> tuple[FloatArray, FloatArray]:
        """(translation [m], rotation [rad]) of each step's pose from the desired one."""
        te, re = pose_error(pose_to_matrix(self.pose), pose_to_matrix(self.desired_pose))
        return np.atleast_1d(te), np.atleast_1d(re)


def parse_panels(what: str | Sequence[str]) -> tuple[str, ...]:
    """``"errors,velocities"`` -> ("errors", "velocities"); every name must be a key of :data:`PANELS`."""
    names = [w.strip() for w in (what.split(",") if isinstance(what, str) else what) if w.strip()]
    bad = [w for w in names if w not in PANELS]
    if bad or not names:
        raise ParaservoError(f"--what {','.join(names) or repr(what)}: each must be one of {', '.join(PANELS)}")
    return tuple(dict.fromkeys(names))


def _rgb(c: Sequence[int]) -> tuple[float, float, float]:
    return (c[0] / 255.0, c[1] / 255.0, c[2] / 255.0)


def _legend_right(ax: Axes) -> None:
    """Legend outside the data, at the right of the axes."""
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False, borderaxespad=0.0)


#: Line styles of a line's feature components (e_x solid, e_y dashed, e_z dotted, as in Fig. 5).
_COMPONENT_STYLES = ("-", "--", ":")


def _symbol(component: str) -> str:
    """Mathtext of a feature component: ``x``, ``\\rho``, ``\\theta``; ``x/\\rho`` of mixed features."""
    return "/".join(c if len(c) == 1 else "\\" + c for c in component.split("/"))


def _unit_label(features: FeatureUnits) -> str:
    """The y unit of the feature errors: ``1/m``, ``1``, or ``$\\rho$: 1, $\\theta$: rad``."""
    if len(set(features.units)) == 1:
        return features.units[0]
    return ", ".join(f"${_symbol(c)}$: {u}" for c, u in zip(features.components, features.units))


def decimate(t: FloatArray, y: FloatArray, columns: int = DRAW_COLUMNS) -> tuple[FloatArray, FloatArray]:
    """The points of a curve that its drawing at ``columns`` pixel columns needs: with more than
    ``2 columns`` samples, the samples are cut into ``columns`` equal runs of consecutive steps and
    each run keeps its smallest and its largest value (a NaN, a gap of a log axis, counts as the
    largest, so a gap stays a gap), in time order, plus the first and last sample. A line drawn
    through those spans, in each column, its run's min to max, as the line through all of them does:
    at the figure's resolution the same picture (zoomed into a PDF, the wiggles within one column
    are gone), with at most ``2 columns + 2`` points (a 10 000-step run: 4002, 2.5x fewer path
    vertices to lay out and write). Shorter curves are returned as they are."""
    n = len(t)
    if n <= 2 * columns:
        return t, y
    column = np.arange(n) * columns // n  # run of consecutive samples of each sample
    order = np.lexsort((y, column))  # by column, then by value (NaN last)
    ends = np.flatnonzero(np.diff(column[order])) + 1
    first = np.concatenate([[0], ends])  # the smallest of each column
    last = np.concatenate([ends - 1, [n - 1]])  # the largest (or a NaN)
    keep = np.unique(np.concatenate([[0, n - 1], order[first], order[last]]))
    return t[keep], y[keep]


def _curve(ax: Axes, t: FloatArray, y: FloatArray, log: bool = False, **style) -> None:
    """``ax.plot`` (``semilogy`` with ``log``) of ``y`` over ``t`` through :func:`decimate`."""
    (ax.semilogy if log else ax.plot)(*decimate(t, y), **style)


def _errors(ax: Axes, run: RunData) -> None:
    colours = line_colors(run.n_lines)
    f = run.features
    for i in range(run.n_lines):
        c = _rgb(colours[i])
        for j, comp in enumerate(f.components):
            _curve(
                ax,
                run.t,
                run.error[:, f.per_line * i + j],
                color=c,
                linestyle=_COMPONENT_STYLES[j],
                label=f"line {i + 1}: $e_{comp if len(comp) == 1 else '{' + _symbol(comp) + '}'}$",
            )
    ax.set_ylabel(f"$s - s^*$ [{_unit_label(f)}]")


def _velocities(axes: Sequence[Axes], run: RunData) -> None:
    for ax, (off, sym, unit) in zip(axes, ((0, "v", "m/s"), (3, r"\omega", "rad/s"))):
        for k, a in enumerate(_AXES):
            _curve(ax, run.t, run.twist[:, off + k], color=AXIS_COLORS[k], label=f"${sym}_{a}$")  # the app's
        ax.set_ylabel(f"{'translational' if off == 0 else 'rotational'} [{unit}]")
        _legend_right(ax)


def _norm(ax: Axes, run: RunData) -> None:
    norm = np.where(run.error_norm > 0, run.error_norm, np.nan)
    _curve(ax, run.t, norm, log=True, color="0.15", label=r"$\|s - s^*\|$")
    ax.set_ylabel(f"$\\|s - s^*\\|$ [{run.features.norm_unit}]")
    _legend_right(ax)


def _pose(axes: Sequence[Axes], run: RunData) -> None:
    te, re = run.pose_errors()
    for ax, values, label in zip(axes, (te, re), ("translation error [m]", "rotation error [rad]")):
        _curve(ax, run.t, np.where(values > 0, values, np.nan), log=True, color="0.15", label=label.split(" [")[0])
        ax.set_ylabel(label)


def run_figure(run: RunData, info: RunInfo = RunInfo(), what: Sequence[str] = tuple(PANELS)) -> Figure:
    """The figure of a run: one row of axes per panel of ``what`` (keys of :data:`PANELS`), time
    [s] on every x axis, units on every y axis, the title block of ``info`` on top. A run of more
    than ``2 DRAW_COLUMNS`` steps is drawn at the figure's pixel resolution: each curve through its
    min/max envelope over :data:`DRAW_COLUMNS` columns (:func:`decimate`), not every sample."""
    panels = parse_panels(what)
    rows = sum(PANELS[p][1] for p in panels)
    with mpl.rc_context(RC):
        fig = Figure(figsize=(7.0, 1.75 * rows + 0.8), layout="constrained")
        axes = list(fig.subplots(rows, 1, sharex=True, squeeze=False)[:, 0])
        fig.suptitle(info.title(), fontsize=9.5)
        k = 0
        for p in panels:
            title, n = PANELS[p]
            group = axes[k : k + n]
            k += n
            group[0].set_title(title, loc="left")
            if p == "errors":
                _errors(group[0], run)
                _legend_right(group[0])
            elif p == "velocities":
                _velocities(group, run)
            elif p == "norm":
                _norm(group[0], run)
            else:
                _pose(group, run)
        for ax in axes:
            ax.set_xlabel("t [s]")
            ax.label_outer()
        if info.stop_reason:
            note_below(fig, f"{len(run.t)} steps; {info.stop_reason}")
    return freeze_layout(fig)


def note_below(fig: Figure, text: str) -> None:
    """A small grey caption line under the axes, with room made for it in the constrained layout."""
    height, lines = fig.get_figheight(), 1 + len(text) // int(14 * fig.get_figwidth())
    margin = (0.08 + 0.12 * lines) / height
    fig.get_layout_engine().set(rect=(0.0, margin, 1.0, 1.0 - margin))
    fig.text(0.01, 0.04 / height, text, fontsize=6.5, color="0.3", va="bottom", wrap=True)


def freeze_layout(fig: Figure) -> Figure:
    """Run the layout engine once and fix the result, so every later save draws the same geometry
    (constrained layout iterates from the current state: two saves would differ in the 6th digit)."""
    with mpl.rc_context(RC):
        fig.draw_without_rendering()
    fig.set_layout_engine("none")
    return fig


def figure_format(path: str | Path) -> str:
    """The figure format of a file name: png, pdf or svg (else a one-line error)."""
    ext = Path(path).suffix.lower().lstrip(".")
    if ext not in FIGURE_FORMATS:
        raise ParaservoError(f"--out {path}: a figure is written as .png, .pdf or .svg, not {ext or 'no extension'!r}")
    return ext


def figure_rgb(fig: Figure, dpi: int = 100) -> np.ndarray:
    """The figure as an (H, W, 3) uint8 RGB image (for a GUI image), drawn by Agg at ``dpi``."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    with mpl.rc_context(RC):
        fig.set_dpi(dpi)
        canvas = FigureCanvasAgg(fig)
        canvas.draw()
        return np.asarray(canvas.buffer_rgba())[..., :3].copy()


def pdf_pages(figures: Sequence[Figure]) -> bytes:
    """Several figures as one PDF, a page each, deterministic (no dates)."""
    from matplotlib.backends.backend_pdf import PdfPages

    buf = io.BytesIO()
    with (
        mpl.rc_context(RC),
        PdfPages(buf, metadata={"CreationDate": None, "ModDate": None, "Producer": None, "Creator": None}) as pdf,
    ):
        for fig in figures:
            pdf.savefig(fig)
    return buf.getvalue()


def figure_bytes(fig: Figure, fmt: str, dpi: int | None = None) -> bytes:
    """The figure as PNG, PDF or SVG bytes, deterministic (no dates, fixed hash salt); ``dpi``
    [dots per inch] sets a PNG's resolution (default 150)."""
    dpi = 150 if dpi is None else dpi
    if fmt not in FIGURE_FORMATS:
        raise ParaservoError(f"figure format must be one of {', '.join(FIGURE_FORMATS)}, got {fmt!r}")
    metadata = {
        "png": {"Software": None},
        "pdf": {"CreationDate": None, "ModDate": None, "Producer": None, "Creator": None},
        "svg": {"Date": None, "Creator": None},
    }[fmt]
    buf = io.BytesIO()
    with mpl.rc_context(RC):
        fig.savefig(buf, format=fmt, dpi=dpi, metadata=metadata)
    return buf.getvalue()
