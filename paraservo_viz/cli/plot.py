"""``plot``: the figure of a run (the paper's Fig. 4 and Fig. 5, |e|, pose error) as PNG, PDF or SVG.

RUN is a scenario (``paper`` or a scenario file: simulated first, with the options of
``simulate``) or an exported trajectory (``.csv`` with its ``.csv.meta.json`` side-car, ``.json``,
``.npz``), whose metadata gives the desired pose and the title block.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ParaservoError
from ..outputs import check_destination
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
    from ..imaging.figures import PANELS

    p = sub.add_parser("plot", help="figure of a run (Fig. 4, Fig. 5, |e|, pose error): PNG, PDF or SVG")
    p.add_argument("run", metavar="RUN", help="'paper', a scenario file, or an exported trajectory (.csv/.json/.npz)")
    add_scenario_args(p, scenario=False)
    p.add_argument("--steps", type=int, metavar="N", help="maximum number of iterations (RUN a scenario)")
    p.add_argument("--what", default=",".join(PANELS), help=f"panels, comma-separated: {', '.join(PANELS)}")
    p.add_argument("--out", default="run.pdf", metavar="FILE.png|.pdf|.svg")
    add_dpi_arg(p)
    p.set_defaults(func=cmd_plot)


def _is_trajectory(path: Path) -> bool:
    """An exported trajectory (by its extension, or a JSON whose ``format`` says so)."""
    suffix = path.suffix.lower()
    if suffix in (".csv", ".npz"):
        return True
    if suffix != ".json":
        return False
    try:
        with open(path, "rb") as f:
            head = f.read(4096)
    except OSError as exc:
        raise ParaservoError(f"{path}: cannot read ({exc.strerror or exc})") from None
    return TRAJECTORY_FORMAT.encode() in head


def _read_trajectory(path: Path):
    """(RunData, RunInfo) of an exported trajectory; one-line errors for a file that is not one."""
    from ..export import features_of, read_table, sidecar_path
    from ..imaging.figures import RunData, RunInfo
    from ..scenario.scenario_file import scenario_from_dict

    try:
        if path.suffix.lower() == ".csv":
            meta = json.loads(sidecar_path(path).read_text())
        elif path.suffix.lower() == ".json":
            meta = json.loads(path.read_text())
        else:
            with np.load(path) as z:
                meta = json.loads(str(z["metadata"]))
        table = read_table(path)
    except FileNotFoundError as exc:
        raise ParaservoError(f"{exc.filename}: no such file (a CSV needs its .csv.meta.json side-car)") from None
    except (OSError, ValueError, KeyError, IndexError) as exc:
        raise ParaservoError(f"{path}: not a readable paraservo-viz trajectory ({type(exc).__name__})") from None
    if not isinstance(meta, dict) or meta.get("format") != TRAJECTORY_FORMAT or "desired_pose" not in meta:
        raise ParaservoError(f"{path}: not a paraservo-viz trajectory (no format / desired_pose in its metadata)")
    run = RunData.from_columns(table, meta["desired_pose"], features_of(meta))
    info = RunInfo(name=path.name, stop_reason=str(meta.get("stop_reason", "")))
    if isinstance(meta.get("scenario"), dict):
        try:
            info = RunInfo.from_scenario(scenario_from_dict(meta["scenario"]), info.stop_reason)
        except ParaservoError:
            pass  # a scenario this version cannot read: the file name stands in the title
    return run, info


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
    if args.run != "paper" and path.exists() and _is_trajectory(path):
        names = ("noise", "seed", "mode", "gain", "dt", "features", "feature_set", "steps")
        typed = [f"--{n.replace('_', '-')}" for n in names if getattr(args, n)]
        if typed:
            raise ParaservoError(f"{typed[0]}: only for a scenario RUN (a trajectory is plotted as recorded)")
        check_trajectory_out(out, path)
        run, info = _read_trajectory(path)
    else:
        args.scenario = args.run
        sc = scenario_from_args(args)
        check_out(out, args.scenario, sc)
        with StopOnCtrlC() as ctrl_c:
            tr = simulate(sc, sensor=make_sensor(sc), progress=progress_printer(), should_stop=ctrl_c)
        STATUS.end()
        run, info = RunData.from_trajectory(tr), RunInfo.from_scenario(sc, tr.stop_reason)
    if not len(run.t):
        raise ParaservoError(f"{args.run}: the run has no step to plot")
    fig = run_figure(run, info, what)
    atomic_write(out, figure_bytes(fig, out.suffix.lower().lstrip("."), args.dpi), "--out")
    print(f"wrote {out} ({', '.join(what)}; {len(run.t)} steps)", file=sys.stdout)
    return 0
