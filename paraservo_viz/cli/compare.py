"""``compare``: the same scenario servoed by the omni and by a perspective camera."""

from __future__ import annotations

import argparse
import json
import math
from typing import Any

from ..console import option_int
from ..errors import ParaservoError, ScenarioError
from ..outputs import json_safe
from .common import (
    add_scenario_args,
    finite_float,
    option_error,
    scenario_from_args,
)


def register(sub: Any) -> None:
    """Add the ``compare`` command to the subparsers ``sub``."""
    p = sub.add_parser("compare", help="servo the scenario with the omni camera and with a perspective camera")
    add_scenario_args(p)
    p.add_argument("--fov", type=finite_float, default=100.0, help="perspective camera horizontal field of view [deg]")
    p.add_argument("--steps", type=option_int, metavar="N", help="maximum number of iterations")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_compare)


def simulate_or_reason(scenario, sensor):
    """(trajectory, None) or (None, why) when the run cannot even start (e.g. desired image lacks a line)."""
    from ..sim import simulate

    try:
        return simulate(scenario, sensor=sensor), None
    except ParaservoError as exc:
        return None, f"cannot start: {exc}"


#: compare's table: (label with units, summary key, format).
COMPARE_ROWS = (
    ("reached r_d (1 mm, 0.1 deg)", "success", "{}"),
    ("converged (|e| < tolerance)", "converged", "{}"),
    ("steps", "steps", "{}"),
    ("time [s]", "time_s", "{:.2f}"),
    ("final |e| [feature units]", "final_error_norm", "{:.3e}"),
    ("translation error [m]", "translation_error_m", "{:.3e}"),
    ("rotation error [deg]", "rotation_error_deg", "{:.3e}"),
)


def cmd_compare(args: argparse.Namespace) -> int:
    from ..imaging import make_sensor
    from ..sensors import CAMERAS
    from ..sim.trajectory import POSE_TOLERANCE_M, POSE_TOLERANCE_RAD

    sc = scenario_from_args(args)
    try:
        sensors = {camera: make_sensor(sc, camera, args.fov) for camera in CAMERAS}  # every option checked first
    except ScenarioError as exc:
        raise option_error(exc, args) from None
    rows = {}
    for camera in CAMERAS:
        tr, why = simulate_or_reason(sc, sensors[camera])
        if tr is None:
            rows[camera] = {"steps": 0, "stop_reason": why, "success": False, "converged": False}
            continue
        summ = tr.summary()
        kept = tr.stop_reason.startswith(("converged", "reached"))  # no line lost, no divergence
        summ["success"] = kept and tr.reached_desired()
        summ["converged"] = tr.stop_reason.startswith("converged")
        summ["lost_line"] = "lost" in tr.stop_reason
        summ["rotation_error_deg"] = math.degrees(summ["rotation_error_rad"])
        rows[camera] = summ
    tolerance = {"translation_m": POSE_TOLERANCE_M, "rotation_rad": POSE_TOLERANCE_RAD}
    if args.json:
        print(
            json.dumps(
                json_safe({"scenario": sc.name, "fov_deg": args.fov, "tolerance": tolerance, **rows}), allow_nan=False
            )
        )
        return 0
    print(
        f"{sc.name}: omnidirectional (paracatadioptric) vs perspective (fov {args.fov:g} deg), "
        "same lines, poses and law"
    )
    print(f"{'':30}{'omni':>16}{'perspective':>16}")
    for label, key, fmt in COMPARE_ROWS:
        cells = [fmt.format(rows[c][key]) if key in rows[c] else "-" for c in ("omni", "perspective")]
        print(f"{label:30}{cells[0]:>16}{cells[1]:>16}")
    for c in ("omni", "perspective"):
        print(f"{c}: {rows[c]['stop_reason']}")
    return 0
