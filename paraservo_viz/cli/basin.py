"""``basin``: convergence-basin maps from random initial poses (batched)."""

from __future__ import annotations

import argparse
import json
from typing import Any

from ..errors import ParaservoError, ScenarioError
from ..outputs import check_folder, json_safe, write_files
from .common import (
    STATUS,
    add_scenario_args,
    make_folder,
    option_error,
    progress_bar,
    refuse_unused,
    remove_folders,
    scenario_from_args,
)


def register(sub: Any) -> None:
    """Add the ``basin`` command to the subparsers ``sub``."""
    p = sub.add_parser("basin", help="convergence-basin map from random initial poses (batched)")
    add_scenario_args(p)
    p.add_argument("--samples", type=int, default=500)
    p.add_argument("--max-translation", type=float, default=0.3, metavar="M", help="[m]")
    p.add_argument("--max-rotation", type=float, default=0.6, metavar="R", help="[rad]")
    p.add_argument("--camera", choices=("omni", "perspective", "both"), default="both")
    p.add_argument("--fov", type=float, default=100.0, help="perspective field of view [deg]")
    p.add_argument("--bins", type=int, default=6)
    p.add_argument("--steps", type=int, default=3000, help="iterations per run")
    p.add_argument("--out", default="basin", metavar="DIR", help="folder of the files (created after the runs)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_basin)


def cmd_basin(args: argparse.Namespace) -> int:
    from ..control import INTERACTION_MODES
    from ..imaging.charts import heatmaps, rate_curves
    from ..imaging.draw import encode_png
    from ..sensors import CAMERAS, camera_sensor
    from ..sim.basin import BasinConfig, basin_files, run_basin

    refuse_unused(args)
    sc = scenario_from_args(args)
    cameras = CAMERAS if args.camera == "both" else (args.camera,)
    modes = INTERACTION_MODES if args.mode == "all" else (args.mode or sc.control.interaction,)
    try:
        cfg = BasinConfig(
            samples=args.samples,
            max_translation=args.max_translation,
            max_rotation=args.max_rotation,
            cameras=cameras,
            modes=modes,
            seed=args.seed if args.seed is not None else 0,
            fov_deg=args.fov,
            steps=args.steps,
            bins=args.bins,
        )
        for camera in cameras:
            camera_sensor(camera, sc.camera, args.fov)
    except ScenarioError as exc:
        if exc.where in ("samples", "max-translation", "max-rotation", "bins", "camera", "mode"):
            raise ParaservoError(f"--{exc.where}: {exc.why}") from None
        raise option_error(exc, args) from None
    out = check_folder(args.out, "--out")
    res = run_basin(sc, cfg, progress_bar())
    STATUS.end()
    files: dict[str, Any] = dict(basin_files(res, sc))
    files["basin_heatmap.png"] = encode_png(heatmaps(res))
    files["basin_rates.png"] = encode_png(rate_curves(res))
    created = make_folder(out)
    try:
        write_files([(out / name, content) for name, content in files.items()], "--out")
    except BaseException:
        remove_folders(created)
        raise
    summary = res.summary()
    if args.json:
        print(json.dumps(json_safe({"success_rate": summary, "out": str(out)}), allow_nan=False))
    else:
        for k, v in summary.items():
            print(f"{k:24} success {v * 100:5.1f}% of {cfg.samples}")
        print(f"wrote {out}/{', '.join(files)}")
    return 0
