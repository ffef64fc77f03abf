"""Command line: ``python -m paraservo_viz simulate|render ...``.

Bad input exits with status 2 and one line on stderr, before any long work (options, scenario and
every output destination are checked first); unexpected errors exit 1 with one line and the
traceback in the log file (see :func:`log_path`). Nothing prints a traceback to the user.
Outputs are written atomically (:mod:`.outputs`): complete or not at all.

Ctrl-C (exit 130, ``interrupted`` on a line of its own): ``simulate`` ends the run at the next
step and writes and prints what was done, marked ``interrupted at step k`` (a second Ctrl-C
stops at once, writing nothing); the other commands write nothing (``basin`` leaves no folder).
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import signal
import sys
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from .console import EXIT_BAD_INPUT, Parser, log_path, setup_logging
from .errors import ParaservoError, ScenarioError
from .outputs import check_destination, check_folder, json_safe, write_files

log = logging.getLogger("paraservo_viz")
EXIT_INTERRUPTED = 130
#: Option that sets each scenario key: an error about the key names the option when it was given.
OPTION_KEYS = {
    "noise.pixels": "--noise",
    "noise.seed": "--seed",
    "control.dt": "--dt",
    "control.gain": "--gain",
    "control.interaction": "--mode",
    "features": "--features",
    "stop.max_steps": "--steps",
    "perspective.fov_deg": "--fov",
}
#: Options of the scenario that render uses only with --trajectory.
RUN_OPTIONS = ("noise", "seed", "mode", "gain", "dt", "features", "steps")
IMAGE_EXTENSIONS = ("png", "jpg", "jpeg")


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
    from .sim import resolve_scenario

    sc = resolve_scenario(args.scenario)
    try:
        sc = _apply_options(sc, args)
    except ScenarioError as exc:
        raise option_error(exc, args) from None
    for note in sc.lines.corrections:
        print(f"note: {note}", file=sys.stderr)
    return sc


def given_options(args: argparse.Namespace) -> set[str]:
    """The scenario options typed on the command line (``--noise``, ``--gain``, ...)."""
    names = ("noise", "seed", "mode", "gain", "dt", "features", "steps", "fov")
    return {f"--{n}" for n in names if getattr(args, n, None) is not None}


def option_error(exc: ScenarioError, args: argparse.Namespace) -> ParaservoError:
    """``exc`` naming the option the user typed (``--noise: ...``) instead of the scenario key
    (``noise.pixels: ...``), when the value came from that option."""
    option = OPTION_KEYS.get(exc.where)
    if option is not None and option in given_options(args):
        return ParaservoError(f"{option}: {exc.why}")
    return exc


def _apply_options(sc, args: argparse.Namespace):
    from .control import ControlLaw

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
    return sc.replace(**changes) if changes else sc


class _StatusLine:
    """The progress line on stderr: on a terminal rewritten in place (``\\r``) and ended by
    :meth:`end` before anything else is printed; elsewhere (a log) one line per update."""

    def __init__(self) -> None:
        self.open = 0  # length of the line on screen, 0: none

    def show(self, msg: str) -> None:
        if sys.stderr.isatty():
            print(f"\r{msg}{' ' * max(0, self.open - len(msg))}", end="", file=sys.stderr, flush=True)
            self.open = max(len(msg), 1)
        else:
            print(msg, file=sys.stderr, flush=True)

    def end(self) -> None:
        if self.open:
            print(file=sys.stderr, flush=True)
            self.open = 0


STATUS = _StatusLine()


def _progress_printer() -> Callable[[int, int, float], None]:
    start = time.perf_counter()
    tty = sys.stderr.isatty()
    last = [-1]

    def show(k: int, total: int, err: float) -> None:
        pct = 100 * k // max(total, 1)
        if time.perf_counter() - start < 1.0 or (not tty and pct // 10 == last[0]):
            return
        last[0] = pct // 10
        STATUS.show(f"step {k}/{total} ({pct}%) |e| = {err:.3e}")

    return show


class _StopOnCtrlC:
    """While active, the first Ctrl-C (SIGINT) only sets :attr:`asked` (the run stops at its next
    step, keeping what was done); a second one raises KeyboardInterrupt as usual."""

    def __init__(self) -> None:
        self.asked = False
        self._previous: Any = None

    def __call__(self) -> bool:
        return self.asked

    def _on_sigint(self, signum: int, frame: Any) -> None:
        self.asked = True
        signal.signal(signal.SIGINT, signal.default_int_handler)

    def __enter__(self) -> _StopOnCtrlC:
        if threading.current_thread() is threading.main_thread():
            self._previous = signal.signal(signal.SIGINT, self._on_sigint)
        return self

    def __exit__(self, *exc: Any) -> None:
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)


def cmd_simulate(args: argparse.Namespace) -> int:
    from .export import check_trajectory_destination, write_trajectory
    from .imaging import make_sensor
    from .sim import simulate

    if args.steps is not None and args.steps < 1:
        raise ParaservoError(f"--steps must be >= 1, got {args.steps}")
    if args.out is not None:
        check_trajectory_destination(args.out, "--out")
    sc = scenario_from_args(args)
    sensor = make_sensor(sc)
    with _StopOnCtrlC() as ctrl_c:
        tr = simulate(sc, sensor=sensor, progress=_progress_printer(), should_stop=ctrl_c)
    STATUS.end()
    for ev in tr.events:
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
            + (f"\nwrote {args.out}" if args.out is not None else "")
        )
    if ctrl_c.asked:
        print("interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    return 0


def _simulate_or_reason(scenario, sensor):
    """(trajectory, None) or (None, why) when the run cannot even start (e.g. desired image lacks a line)."""
    from .sim import simulate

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
    from .imaging import make_sensor
    from .sensors import CAMERAS
    from .sim.trajectory import POSE_TOLERANCE_M, POSE_TOLERANCE_RAD

    sc = scenario_from_args(args)
    try:
        sensors = {camera: make_sensor(sc, camera, args.fov) for camera in CAMERAS}  # every option checked first
    except ScenarioError as exc:
        raise option_error(exc, args) from None
    rows = {}
    for camera in CAMERAS:
        tr, why = _simulate_or_reason(sc, sensors[camera])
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


def _refuse_unused(args: argparse.Namespace) -> None:
    """Options a command would ignore are refused, not silently dropped."""
    if args.command == "basin":
        if args.noise is not None and args.noise != 0:
            raise ParaservoError(
                "--noise: basin runs are noise-free (batched, analytic features): use simulate for a noisy run"
            )
        if args.features == "image":
            raise ParaservoError(
                "--features image: basin runs use analytic features (batched): use simulate --features image"
            )
    if args.command == "render" and not args.trajectory:
        for name in RUN_OPTIONS:
            if getattr(args, name, None) is not None:
                raise ParaservoError(f"--{name}: only used with --trajectory (render draws one pose without a run)")


def _make_folder(folder: Path) -> list[Path]:
    """Create ``folder`` and its missing parents; the folders created, outermost first."""
    missing = []
    p = folder
    while not p.exists():
        missing.append(p)
        p = p.parent
    missing.reverse()
    try:
        for p in missing:
            p.mkdir()
    except OSError as exc:
        _remove_folders(missing)
        raise ParaservoError(f"--out {folder}: cannot create the folder ({exc.strerror or exc})") from None
    return missing


def _remove_folders(created: list[Path]) -> None:
    for p in reversed(created):
        try:
            p.rmdir()
        except OSError:
            pass


def cmd_basin(args: argparse.Namespace) -> int:
    from .control import INTERACTION_MODES
    from .imaging.charts import heatmaps, rate_curves
    from .imaging.draw import encode_png
    from .sensors import CAMERAS, camera_sensor
    from .sim.basin import BasinConfig, basin_files, run_basin

    _refuse_unused(args)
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
    res = run_basin(sc, cfg, _progress_bar())
    STATUS.end()
    files: dict[str, Any] = dict(basin_files(res, sc))
    files["basin_heatmap.png"] = encode_png(heatmaps(res))
    files["basin_rates.png"] = encode_png(rate_curves(res))
    created = _make_folder(out)
    try:
        write_files([(out / name, content) for name, content in files.items()], "--out")
    except BaseException:
        _remove_folders(created)
        raise
    summary = res.summary()
    if args.json:
        print(json.dumps(json_safe({"success_rate": summary, "out": str(out)}), allow_nan=False))
    else:
        for k, v in summary.items():
            print(f"{k:24} success {v * 100:5.1f}% of {cfg.samples}")
        print(f"wrote {out}/{', '.join(files)}")
    return 0


def _progress_bar() -> Callable[[int, int], None]:
    def show(done: int, total: int) -> None:
        filled = int(30 * done / max(total, 1))
        STATUS.show(f"[{'#' * filled}{'.' * (30 - filled)}] {done}/{total} runs")

    return show


def cmd_render(args: argparse.Namespace) -> int:
    from .core.se3 import pose_to_matrix
    from .imaging import make_sensor
    from .imaging.draw import encode_jpeg, encode_png
    from .imaging.omni import render_scenario
    from .imaging.style import FIGURE_STYLE, RenderStyle
    from .outputs import atomic_write
    from .sim import simulate
    from .sim.scenario import check_pose

    _refuse_unused(args)
    out = check_destination(args.out, "--out", IMAGE_EXTENSIONS)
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
    atomic_write(out, encode_png(img) if out.suffix.lower() == ".png" else encode_jpeg(img, 95), "--out")
    print(f"wrote {args.out} ({img.shape[1]}x{img.shape[0]})")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="paraservo-viz", description="Paracatadioptric visual servoing from lines")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    p = sub.add_parser("simulate", help="run the servo headless and print a summary")
    _add_scenario_args(p)
    p.add_argument("--steps", type=int, metavar="N", help="maximum number of iterations")
    p.add_argument(
        "--out", metavar="FILE", help="export the trajectory (.csv with FILE.csv.meta.json beside it, .json or .npz)"
    )
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("render", help="write the omnidirectional image of a pose (PNG or JPEG)")
    _add_scenario_args(p)
    p.add_argument("--pose", default="initial", help="initial, desired, or tx,ty,tz,tux,tuy,tuz")
    p.add_argument("--trajectory", action="store_true", help="simulate first and draw the whole run (paper Fig. 3)")
    p.add_argument("--steps", type=int, metavar="N", help="maximum number of iterations of the --trajectory run")
    p.add_argument("--out", default="omni.png", metavar="FILE.png|.jpg")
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
    p.add_argument("--out", default="basin", metavar="DIR", help="folder of the files (created after the runs)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_basin)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    setup_logging()
    try:
        args = build_parser().parse_args(argv)
        return int(args.func(args))
    except ParaservoError as exc:
        STATUS.end()
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        STATUS.end()
        print("interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as exc:  # last resort: one line for the user, details in the log
        STATUS.end()
        log.exception("unexpected error")
        print(f"internal error: {type(exc).__name__}: {exc} (details in {log_path()})", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
