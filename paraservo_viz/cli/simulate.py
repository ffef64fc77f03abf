"""``simulate``: run the servo headless, print a summary, export the trajectory."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from ..console import option_int
from ..outputs import json_safe, shown
from .common import (
    EXIT_INTERRUPTED,
    STATUS,
    StopOnCtrlC,
    add_scenario_args,
    check_out,
    progress_printer,
    scenario_from_args,
)


def register(sub: Any) -> None:
    """Add the ``simulate`` command to the subparsers ``sub``."""
    p = sub.add_parser("simulate", help="run the servo headless and print a summary")
    add_scenario_args(p)
    p.add_argument("--steps", type=option_int, metavar="N", help="maximum number of iterations")
    p.add_argument(
        "--out", metavar="FILE", help="export the trajectory (.csv with FILE.csv.meta.json beside it, .json or .npz)"
    )
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.set_defaults(func=cmd_simulate)


def cmd_simulate(args: argparse.Namespace) -> int:
    from ..export import check_trajectory_destination, write_trajectory
    from ..imaging import make_sensor
    from ..sim import simulate

    if args.out is not None:
        check_trajectory_destination(args.out, "--out")
    sc = scenario_from_args(args)
    check_out(args.out, args.scenario, sc)
    sensor = make_sensor(sc)
    with StopOnCtrlC() as ctrl_c:
        tr = simulate(sc, sensor=sensor, progress=progress_printer(), should_stop=ctrl_c)
    STATUS.end()
    from ..sim.monitor import control_warnings

    printed = set(control_warnings(sc.control, sc.dt))  # printed at load (scenario_from_args)
    for ev in tr.events:
        if ev not in printed:
            print(f"warning: {ev}", file=sys.stderr)
    if args.out is not None:
        write_trajectory(tr, args.out, sc, option="--out")
    summary = tr.summary()
    summary["scenario"] = sc.name
    if args.out is not None:
        summary["out"] = str(args.out)
    if args.json:
        print(json.dumps(json_safe(summary), allow_nan=False))
    else:
        print(
            f"{sc.name}: {summary['steps']} steps ({summary['time_s']:.2f} s simulated), {summary['stop_reason']}\n"
            f"final |e| = {summary['final_error_norm']:.3e}, "
            f"translation error = {summary['translation_error_m']:.3e} m, "
            f"rotation error = {summary['rotation_error_rad']:.3e} rad"
            + (f"\nwrote {shown(args.out)}" if args.out is not None else "")
        )
    if ctrl_c.asked:
        print("interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    return 0
