"""Command line: ``python -m paraservo_viz simulate|render ...``.

Bad input exits with status 2 and one line on stderr; unexpected errors exit 1 with one line and
the traceback in the log file (see :func:`log_path`). Nothing prints a traceback to the user.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from .console import EXIT_BAD_INPUT, Parser, log_path, setup_logging
from .errors import ParaservoError

log = logging.getLogger("paraservo_viz")


def _add_scenario_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--scenario", default="paper", help="'paper' (Section 4) or a scenario JSON file")
    p.add_argument("--noise", type=float, metavar="PX", help="image noise amplitude [px] (paper: 1)")
    p.add_argument("--seed", type=int, help="random seed of the noise")
    p.add_argument(
        "--mode",
        choices=("current", "desired", "mean", "all"),
        help="interaction matrix used by the law ('all': basin only)",
    )
    p.add_argument("--gain", type=float, metavar="G", help="constant gain lambda [1/s]")
    p.add_argument("--dt", type=float, metavar="S", help="control period [s]")
    p.add_argument(
        "--features",
        choices=("analytic", "image"),
        help="feature source: the model (+ noisy arc points) or the rendered image",
    )


def scenario_from_args(args: argparse.Namespace):
    """The scenario named by --scenario with the command-line overrides applied (validated)."""
    from .control import ControlLaw
    from .sim import resolve_scenario

    sc = resolve_scenario(args.scenario)
    changes: dict = {}
    if args.noise is not None:
        changes["noise_px"] = args.noise
    if args.seed is not None:
        changes["seed"] = args.seed
    if args.dt is not None:
        changes["dt"] = args.dt
    if args.features is not None:
        changes["feature_source"] = args.features
    if args.mode == "all" and args.command != "basin":
        raise ParaservoError("--mode all is only for the basin command")
    if (args.mode is not None and args.mode != "all") or args.gain is not None:
        law = sc.control
        changes["control"] = ControlLaw(
            gain=law.gain if args.gain is None else args.gain,
            interaction=law.interaction if args.mode in (None, "all") else args.mode,
            sv_threshold=law.sv_threshold,
            max_linear_speed=law.max_linear_speed,
            max_angular_speed=law.max_angular_speed,
        )
    if getattr(args, "steps", None) is not None:
        if args.steps < 1:
            raise ParaservoError(f"--steps must be >= 1, got {args.steps}")
        changes["max_steps"] = args.steps
    sc = sc.replace(**changes) if changes else sc
    for note in sc.lines.corrections:
        print(f"note: {note}", file=sys.stderr)
    return sc


def _progress_printer() -> Callable[[int, int, float], None]:
    start = time.perf_counter()
    tty = sys.stderr.isatty()
    last = [-1]

    def show(k: int, total: int, err: float) -> None:
        pct = 100 * k // max(total, 1)
        if time.perf_counter() - start < 1.0 or (not tty and pct // 10 == last[0]):
            return
        last[0] = pct // 10
        msg = f"step {k}/{total} ({pct}%) |e| = {err:.3e}"
        print(f"\r{msg}" if tty else msg, end="" if tty else "\n", file=sys.stderr, flush=True)

    return show


def cmd_simulate(args: argparse.Namespace) -> int:
    from .export import format_from_path, write_trajectory
    from .imaging import make_sensor
    from .sim import simulate

    if args.steps is not None and args.steps < 1:
        raise ParaservoError(f"--steps must be >= 1, got {args.steps}")
    if args.out:
        format_from_path(args.out)
    sc = scenario_from_args(args)
    tr = simulate(sc, sensor=make_sensor(sc), progress=_progress_printer())
    if sys.stderr.isatty():
        print("\r", end="", file=sys.stderr)
    for ev in tr.events:
        print(f"warning: {ev}", file=sys.stderr)
    if args.out:
        write_trajectory(tr, args.out, sc)
    summary = tr.summary()
    summary["scenario"] = sc.name
    if args.out:
        summary["out"] = str(args.out)
    if args.json:
        print(json.dumps(summary))
    else:
        print(
            f"{sc.name}: {summary['steps']} steps ({summary['time']:.2f} s simulated), {summary['stop_reason']}\n"
            f"final |e| = {summary['final_error_norm']:.3e}, "
            f"translation error = {summary['translation_error_m']:.3e} m, "
            f"rotation error = {summary['rotation_error_rad']:.3e} rad" + (f"\nwrote {args.out}" if args.out else "")
        )
    return 0


def _simulate_or_reason(scenario, sensor):
    """(trajectory, None) or (None, why) when the run cannot even start (e.g. desired image lacks a line)."""
    from .sim import simulate

    try:
        return simulate(scenario, sensor=sensor), None
    except ParaservoError as exc:
        return None, f"cannot start: {exc}"


def cmd_compare(args: argparse.Namespace) -> int:
    from .imaging import make_sensor
    from .sensors import CAMERAS

    sc = scenario_from_args(args)
    rows = {}
    for camera in CAMERAS:
        tr, why = _simulate_or_reason(sc, make_sensor(sc, camera, args.fov))
        if tr is None:
            rows[camera] = {"steps": 0, "stop_reason": why, "converged": False}
            continue
        summ = tr.summary()
        summ["converged"] = tr.stop_reason.startswith("converged")
        summ["lost_line"] = "lost" in tr.stop_reason
        rows[camera] = summ
    if args.json:
        print(json.dumps({"scenario": sc.name, "fov_deg": args.fov, **rows}))
        return 0
    print(
        f"{sc.name}: omnidirectional (paracatadioptric) vs perspective (fov {args.fov:g} deg), "
        "same lines, poses and law"
    )
    fields = [
        ("steps", "{}"),
        ("converged", "{}"),
        ("final_error_norm", "{:.3e}"),
        ("translation_error_m", "{:.3e}"),
        ("rotation_error_rad", "{:.3e}"),
    ]
    print(f"{'':22}{'omni':>18}{'perspective':>18}")
    for name, fmt in fields:
        cells = [fmt.format(rows[c][name]) if name in rows[c] else "-" for c in ("omni", "perspective")]
        print(f"{name:22}{cells[0]:>18}{cells[1]:>18}")
    for c in ("omni", "perspective"):
        print(f"{c}: {rows[c]['stop_reason']}")
    return 0


def cmd_basin(args: argparse.Namespace) -> int:
    from .control import INTERACTION_MODES
    from .imaging.charts import heatmaps, rate_curves, write_png
    from .sensors import CAMERAS
    from .sim.basin import BasinConfig, run_basin, write_csv, write_rates_csv

    sc = scenario_from_args(args)
    cameras = CAMERAS if args.camera == "both" else (args.camera,)
    modes = INTERACTION_MODES if args.mode == "all" else (args.mode or sc.control.interaction,)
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
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ParaservoError(f"--out {out}: cannot create the folder ({exc.strerror or exc})") from None
    bar = _progress_bar()
    res = run_basin(sc, cfg, bar)
    print(file=sys.stderr)
    write_csv(res, out / "basin_samples.csv")
    write_rates_csv(res, out / "basin_rates.csv")
    write_png(heatmaps(res), out / "basin_heatmap.png")
    write_png(rate_curves(res), out / "basin_rates.png")
    summary = res.summary()
    if args.json:
        print(json.dumps({"success_rate": summary, "out": str(out)}))
    else:
        for k, v in summary.items():
            print(f"{k:24} success {v * 100:5.1f}% of {cfg.samples}")
        print(f"wrote {out}/basin_samples.csv, basin_rates.csv, basin_heatmap.png, basin_rates.png")
    return 0


def _progress_bar() -> Callable[[int, int], None]:
    tty = sys.stderr.isatty()

    def show(done: int, total: int) -> None:
        filled = int(30 * done / max(total, 1))
        msg = f"[{'#' * filled}{'.' * (30 - filled)}] {done}/{total} runs"
        print(f"\r{msg}" if tty else msg, end="" if tty else "\n", file=sys.stderr, flush=True)

    return show


def cmd_render(args: argparse.Namespace) -> int:
    from .core.se3 import pose_to_matrix
    from .imaging import make_sensor
    from .imaging.draw import encode_png
    from .imaging.omni import render_scenario
    from .imaging.style import FIGURE_STYLE, RenderStyle
    from .sim import simulate
    from .sim.scenario import check_pose

    sc = scenario_from_args(args)
    if args.pose == "initial":
        pose = sc.initial_pose
    elif args.pose == "desired":
        pose = sc.desired_pose
    else:
        try:
            values = [float(v) for v in args.pose.split(",")]
        except ValueError:
            raise ParaservoError(
                f"--pose must be initial, desired or 6 comma-separated numbers, got {args.pose!r}"
            ) from None
        pose = check_pose(values, "--pose")
    traj = simulate(sc, sensor=make_sensor(sc)) if args.trajectory else None
    img = render_scenario(
        sc, pose_to_matrix(pose), trajectory=traj, style=FIGURE_STYLE if traj is not None else RenderStyle()
    )
    try:
        Path(args.out).write_bytes(encode_png(img))
    except OSError as exc:
        raise ParaservoError(f"--out {args.out}: cannot write ({exc.strerror or exc})") from None
    print(f"wrote {args.out} ({img.shape[1]}x{img.shape[0]})")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="paraservo-viz", description="Paracatadioptric visual servoing from lines")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    p = sub.add_parser("simulate", help="run the servo headless and print a summary")
    _add_scenario_args(p)
    p.add_argument("--steps", type=int, metavar="N", help="maximum number of iterations")
    p.add_argument("--out", metavar="FILE", help="export the trajectory (.csv, .json or .npz)")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("render", help="write the omnidirectional image of a pose (PNG)")
    _add_scenario_args(p)
    p.add_argument("--pose", default="initial", help="initial, desired, or tx,ty,tz,tux,tuy,tuz")
    p.add_argument("--trajectory", action="store_true", help="simulate first and draw the whole run (paper Fig. 3)")
    p.add_argument("--out", default="omni.png", metavar="FILE.png")
    p.set_defaults(func=cmd_render)

    p = sub.add_parser("compare", help="servo the scenario with the omni camera and with a perspective camera")
    _add_scenario_args(p)
    p.add_argument("--fov", type=float, default=100.0, help="perspective camera horizontal field of view [deg]")
    p.add_argument("--steps", type=int, metavar="N", help="maximum number of iterations")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_compare)

    p = sub.add_parser("basin", help="convergence-basin map from random initial poses (batched)")
    _add_scenario_args(p)
    p.add_argument("--samples", type=int, default=500)
    p.add_argument("--max-translation", type=float, default=0.3, metavar="M", help="[m]")
    p.add_argument("--max-rotation", type=float, default=0.6, metavar="R", help="[rad]")
    p.add_argument("--camera", choices=("omni", "perspective", "both"), default="both")
    p.add_argument("--fov", type=float, default=100.0, help="perspective field of view [deg]")
    p.add_argument("--bins", type=int, default=6)
    p.add_argument("--steps", type=int, default=3000, help="iterations per run")
    p.add_argument("--out", default="basin", metavar="DIR")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_basin)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    setup_logging()
    try:
        args = build_parser().parse_args(argv)
        return int(args.func(args))
    except ParaservoError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # last resort: one line for the user, details in the log
        log.exception("unexpected error")
        print(f"internal error: {type(exc).__name__}: {exc} (details in {log_path()})", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
