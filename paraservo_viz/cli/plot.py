"""``plot``: the figure of a run (the paper's Fig. 4 and Fig. 5, |e|, pose error) as PNG, PDF or SVG.

RUN is a scenario (``paper`` or a scenario file: simulated first, with the options of
``simulate``) or an exported trajectory (``.csv`` with its ``.csv.meta.json`` side-car, ``.json``,
``.npz``), whose metadata gives the desired pose and the title block.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Any

from ..console import option_int
from ..errors import ParaservoError
from ..inputs import describe, printable, read_input
from ..outputs import check_destination, shown
from .common import (
    STATUS,
    StopOnCtrlC,
    add_dpi_arg,
    add_scenario_args,
    check_dpi,
    check_out,
    progress_printer,
    scenario_from_args,
)

#: Trajectory files ``plot`` reads (a ``.json`` is a trajectory when its ``format`` says so).
TRAJECTORY_FORMAT = "paraservo-viz trajectory"


def register(sub: Any) -> None:
    """Add the ``plot`` command to the subparsers ``sub``."""
    from ..imaging.panels import PANELS

    p = sub.add_parser("plot", help="figure of a run (Fig. 4, Fig. 5, |e|, pose error): PNG, PDF or SVG")
    p.add_argument("run", metavar="RUN", help="'paper', a scenario file, or an exported trajectory (.csv/.json/.npz)")
    add_scenario_args(p, scenario=False)
    p.add_argument("--steps", type=option_int, metavar="N", help="maximum number of iterations (RUN a scenario)")
    p.add_argument("--what", default=",".join(PANELS), help=f"panels, comma-separated: {', '.join(PANELS)}")
    p.add_argument("--out", default="run.pdf", metavar="FILE.png|.pdf|.svg")
    add_dpi_arg(p)
    p.set_defaults(func=cmd_plot)


def _trajectory_bytes(path: Path) -> bytes | None:
    """The bytes of ``path`` if it is an exported trajectory (by its extension, or a JSON whose
    ``format`` says so), read once by the bounded reader; None for a scenario file."""
    suffix = path.suffix.lower()
    if suffix not in (".csv", ".npz", ".json"):
        return None
    data = read_input(path, "export")
    if suffix == ".json" and TRAJECTORY_FORMAT.encode() not in data[:4096]:
        return None
    return data


def _read_trajectory(path: Path, data: bytes):
    """(RunData, RunInfo) of an exported trajectory; one-line errors for a file that is not one."""
    from ..export import features_of, read_export, unreadable_why
    from ..imaging.figures import RunData, RunInfo
    from ..scenario.scenario_file import scenario_from_dict

    meta, table = read_export(path, data)
    if not isinstance(meta, dict) or meta.get("format") != TRAJECTORY_FORMAT or "desired_pose" not in meta:
        raise ParaservoError(
            f"{printable(str(path))}: not a paraservo-viz trajectory (no format / desired_pose in its metadata)"
        )
    _check_rows(path, meta, table)
    _check_finite(path, table)
    try:
        run = RunData.from_columns(table, meta["desired_pose"], features_of(meta))
    except (ValueError, TypeError, KeyError, IndexError, OverflowError) as exc:
        if isinstance(exc, ParaservoError):  # a column missing: said with the file's name
            raise ParaservoError(f"{printable(str(path))}: {exc}") from None
        why = unreadable_why(exc)
        raise ParaservoError(f"{printable(str(path))}: not a readable paraservo-viz trajectory ({why})") from None
    _check_poses(path, run)
    info = RunInfo(name=printable(path.name), stop_reason=printable(str(meta.get("stop_reason", ""))))
    if isinstance(meta.get("scenario"), dict):
        try:  # a file's content names no other file: the scenario is read with paths refused
            sc = scenario_from_dict(meta["scenario"], upload=True)
            info = RunInfo.from_scenario(sc, info.stop_reason, changed_of(meta))
        except ParaservoError:
            pass  # a scenario this version cannot read: the file name stands in the title
    return run, info


def changed_of(meta: dict) -> tuple[str, ...]:
    """What changed during an exported run (its metadata's ``changed``: the known words of
    :data:`~paraservo_viz.sim.recording.LIVE_CHANGES` only, each once, in its order; none in older exports)."""
    from ..sim.recording import LIVE_CHANGES

    raw = meta.get("changed")
    if not isinstance(raw, list):
        return ()
    return tuple(dict.fromkeys(w for w in raw if isinstance(w, str) and w in LIVE_CHANGES))


def _check_rows(path: Path, meta: dict, table: dict) -> None:
    """The rows a trajectory holds are the ones its metadata counts, at finite increasing times: a
    file cut short, or edited (a NaN time), is refused rather than plotted as if whole."""
    import numpy as np

    t = np.asarray(table.get("t", ()), dtype=float)
    rows = meta.get("rows")
    if isinstance(rows, int) and not isinstance(rows, bool) and rows != len(t):
        raise ParaservoError(
            f"{printable(str(path))}: holds {len(t)} rows, its metadata says {describe(rows)} "
            "(a file cut short or edited?)"
        )
    if not (np.all(np.isfinite(t)) and np.all(np.diff(t) > 0)):
        raise ParaservoError(f"{printable(str(path))}: its t column is not finite and increasing (an edited file?)")


def plotted_columns(table: dict) -> list[str]:
    """The columns a figure of an export draws: ``t``, the pose, the twist, every error
    ``e{i}_{axis}`` and ``error_norm`` (those a real export may hold NaN in, a tracked run's
    residuals before its tracker started, or an infinite cond(L), are not drawn)."""
    from ..export import POSE_COLUMNS, TWIST_COLUMNS

    errors = [k for k in table if k.startswith("e") and k[-2:-1] == "_" and k[1:-2].isdigit()]
    return [k for k in ("t", *POSE_COLUMNS, *TWIST_COLUMNS, *errors, "error_norm") if k in table]


def _check_finite(path: Path, table: dict) -> None:
    """Every value a figure draws is a finite number (an inf, a NaN or a number beyond the float
    range, which a CSV reads as inf, is an edited file: plotted, it warned and drew nothing); else
    one line naming the column and the row (from 1). The poses' errors: :func:`_check_poses`."""
    import numpy as np

    for name in plotted_columns(table):
        bad = np.flatnonzero(~np.isfinite(np.asarray(table[name], dtype=float)))
        if bad.size:
            raise ParaservoError(
                f"{printable(str(path))}: column {printable(name)}, row {bad[0] + 1}: "
                f"{describe(float(table[name][bad[0]]))} is not a finite number (an edited file?)"
            )


def _check_poses(path: Path, run) -> None:
    """The desired pose is 6 finite numbers and every pose's error from it is finite, computed
    without a floating-point warning (finite values such as 1e300 overflow on the way)."""
    import numpy as np

    name = printable(str(path))
    if run.desired_pose.shape != (6,) or not np.all(np.isfinite(run.desired_pose)):
        raise ParaservoError(f"{name}: its metadata's desired_pose is not 6 finite numbers (an edited file?)")
    try:
        with np.errstate(over="raise", invalid="raise", divide="raise"):
            run.pose_errors()
    except FloatingPointError:
        with np.errstate(all="ignore"):
            te, re = run.pose_errors()
        bad = np.flatnonzero(~(np.isfinite(te) & np.isfinite(re)))
        row = f", row {bad[0] + 1}" if bad.size else ""
        raise ParaservoError(
            f"{name}: columns tx..tuz{row}: a pose too far out to plot (its error from the desired pose "
            "overflows: an edited file?)"
        ) from None


def check_trajectory_out(out: Path, path: Path) -> None:
    """``--out`` is not the export plotted (nor a CSV's side-car)."""
    from ..export import sidecar_path
    from ..outputs import check_not_input

    inputs = [("trajectory file", path)]
    if path.suffix.lower() == ".csv":
        inputs.append(("side-car", sidecar_path(path)))
    check_not_input(out, inputs)


def cmd_plot(args: argparse.Namespace) -> int:
    from ..imaging import make_sensor
    from ..imaging.figures import FIGURE_FORMATS, RunData, RunInfo, figure_bytes, parse_panels, run_figure
    from ..outputs import atomic_write
    from ..sim import simulate

    what = parse_panels(args.what)
    check_dpi(args.dpi)
    out = check_destination(args.out, "--out", FIGURE_FORMATS)
    path = Path(args.run)
    data = _trajectory_bytes(path) if args.run != "paper" and os.path.lexists(path) else None
    if data is not None:
        names = ("noise", "seed", "mode", "gain", "dt", "features", "feature_set", "steps")
        typed = [f"--{n.replace('_', '-')}" for n in names if getattr(args, n)]
        if typed:
            raise ParaservoError(f"{typed[0]}: only for a scenario RUN (a trajectory is plotted as recorded)")
        check_trajectory_out(out, path)
        run, info = _read_trajectory(path, data)
    else:
        args.scenario = args.run
        sc = scenario_from_args(args)
        check_out(out, args.scenario, sc)
        with StopOnCtrlC() as ctrl_c:  # the run stops cleanly at its next step, then nothing is written
            tr = simulate(sc, sensor=make_sensor(sc), progress=progress_printer(), should_stop=ctrl_c)
        if ctrl_c.asked:  # a figure of the cut-short run is not the run asked for (only simulate keeps its steps)
            raise KeyboardInterrupt
        STATUS.end()
        run, info = RunData.from_trajectory(tr), RunInfo.from_scenario(sc, tr.stop_reason)
    if not len(run.t):
        raise ParaservoError(f"{args.run}: the run has no step to plot")
    fig = run_figure(run, info, what)
    atomic_write(out, figure_bytes(fig, out.suffix.lower().lstrip("."), args.dpi), "--out")
    print(f"wrote {shown(out)} ({', '.join(what)}; {len(run.t)} steps)", file=sys.stdout)
    return 0
