"""``basin``: convergence-basin maps from random initial poses (batched)."""

from __future__ import annotations

import argparse
import json
from typing import Any

from ..console import option_int
from ..errors import ParaservoError, ScenarioError
from ..outputs import check_entries, check_folder, json_safe, shown, write_files
from .common import (
    STATUS,
    add_scenario_args,
    finite_float,
    make_folder,
    option_error,
    refuse_unused,
    remove_folders,
    scenario_from_args,
)
from .sweep import add_executor_args, check_executor_args, make_executor_from_args, rate_progress


def register(sub: Any) -> None:
    """Add the ``basin`` command to the subparsers ``sub``."""
    p = sub.add_parser("basin", help="convergence-basin map from random initial poses (batched)")
    add_scenario_args(p, all_modes=True)
    p.add_argument("--samples", type=option_int, default=500, metavar="N", help="random starts (default 500)")
    p.add_argument(
        "--max-translation", type=finite_float, default=0.3, metavar="M", help="largest start offset [m] (default 0.3)"
    )
    p.add_argument(
        "--max-rotation", type=finite_float, default=0.6, metavar="R", help="largest start rotation [rad] (default 0.6)"
    )
    p.add_argument(
        "--camera", choices=("omni", "perspective", "both"), default="both", help="the servo camera(s) (default both)"
    )
    p.add_argument("--fov", type=finite_float, metavar="DEG", help="perspective field of view [deg] (default 100)")
    p.add_argument(
        "--bins", type=option_int, default=6, metavar="N", help="bins of the rate tables and maps (default 6)"
    )
    p.add_argument(
        "--xi", default=None, metavar="LIST", help="run the omni camera as UnifiedCamera(xi) for each value: 0,0.5,1"
    )
    p.add_argument("--steps", type=option_int, default=3000, metavar="N", help="most iterations per run (default 3000)")
    add_executor_args(p)
    p.add_argument(
        "--out", default="basin", metavar="DIR", help="folder of the files, created after the runs (default basin/)"
    )
    p.add_argument("--json", action="store_true", help="print the success rates as JSON")
    p.set_defaults(func=cmd_basin)


def xi_values(text: str | None, scenario: Any) -> tuple[float, ...]:
    """``--xi 0,0.5,0.8,1`` -> (0.0, 0.5, 0.8, 1.0); each checked now (range, and the scenario's
    lines seen at its desired pose by that camera), before any run. None -> ()."""
    from ..core.unified import unified_like
    from ..errors import DegenerateGeometryError
    from ..sim import Simulator

    if text is None:
        return ()
    values: list[float] = []
    items = text.split(",")
    for k, item in enumerate(items, 1):
        try:
            xi = finite_float(item)
        except argparse.ArgumentTypeError as exc:
            raise ScenarioError("xi", f"item {k} of {len(items)}: {exc}") from None
        if not 0.0 <= xi <= 10.0:
            raise ScenarioError("xi", f"each value must be in [0, 10], got {xi:g}")
        try:
            Simulator(scenario.replace(camera=unified_like(scenario.camera, xi), noise_px=0.0))
        except DegenerateGeometryError as exc:
            raise ScenarioError("xi", f"{item.strip()}: {exc}") from None
        values.append(xi)
    if len(set(values)) != len(values):
        raise ScenarioError("xi", "a value is given twice")
    return tuple(values)


def cmd_basin(args: argparse.Namespace) -> int:
    from ..control import INTERACTION_MODES
    from ..imaging.basin_figures import basin_figure_files
    from ..sensors import CAMERAS, camera_sensor
    from ..studies.basin import BASIN_FILES, BasinConfig, basin_files, run_basin
    from ..studies.batch import check_batchable

    refuse_unused(args)
    sc = scenario_from_args(args)
    try:
        check_batchable(sc)
    except ScenarioError as exc:
        raise ParaservoError(f"--scenario {args.scenario}: {exc}") from None
    cameras = CAMERAS if args.camera == "both" else (args.camera,)
    if args.fov is not None and "perspective" not in cameras:
        raise ParaservoError("--fov: only the perspective camera has a field of view: use --camera perspective or both")
    fov = 100.0 if args.fov is None else args.fov
    modes = INTERACTION_MODES if args.mode == "all" else (args.mode or sc.control.interaction,)
    try:
        cfg = BasinConfig(
            samples=args.samples,
            max_translation=args.max_translation,
            max_rotation=args.max_rotation,
            cameras=cameras,
            modes=modes,
            seed=args.seed if args.seed is not None else 0,
            fov_deg=fov,
            steps=args.steps,
            bins=args.bins,
            xis=xi_values(args.xi, sc),
        )
        for camera in cameras:
            camera_sensor(camera, sc.camera, fov)
    except ScenarioError as exc:
        if exc.where in ("samples", "max-translation", "max-rotation", "bins", "camera", "mode", "xi"):
            raise ParaservoError(f"--{exc.where}: {exc.why}") from None
        raise option_error(exc, args) from None
    check_executor_args(args)
    out = check_folder(args.out, "--out")
    check_entries(out, BASIN_FILES)  # a folder named basin_rates.csv: refused now, not after the runs
    runs = cfg.samples * len(cfg.modes) * (len(cfg.xis) + ("perspective" in cameras) if cfg.xis else len(cameras))
    executor = make_executor_from_args(args, runs)
    try:
        show = rate_progress()
        res = run_basin(sc, cfg, lambda done, total: show(done, total, 0), executor, args.chunk or 0)
    finally:
        executor.close()
    STATUS.end()
    files: dict[str, Any] = dict(basin_files(res, sc))
    files.update(basin_figure_files(res))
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
        print(f"wrote {shown(out)}/{', '.join(files)}")
    return 0
