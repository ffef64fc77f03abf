"""Command line: ``python -m paraservo_viz simulate|render ...``.

Bad input exits with status 2 and one line on stderr; unexpected errors exit 1 with one line and
the traceback in the log file (see :func:`log_path`). Nothing prints a traceback to the user.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Callable, Sequence

from .errors import ParaservoError

log = logging.getLogger("paraservo_viz")
EXIT_BAD_INPUT = 2


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit 2) instead of usage dumps."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise ParaservoError(f"{self.prog}: {message} (see --help)")


def log_path() -> Path:
    """Where details of errors go: $PARASERVO_LOG, else <tmp>/paraservo-viz.log."""
    return Path(os.environ.get("PARASERVO_LOG", Path(tempfile.gettempdir()) / "paraservo-viz.log"))


def setup_logging() -> None:
    if any(isinstance(h, logging.FileHandler) for h in log.handlers):
        return
    try:
        h: logging.Handler = logging.FileHandler(log_path())
    except OSError:
        h = logging.NullHandler()
    h.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
    log.addHandler(h)
    log.setLevel(logging.INFO)


def _add_scenario_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--scenario", default="paper", help="'paper' (Section 4) or a scenario JSON file")
    p.add_argument("--noise", type=float, metavar="PX", help="image noise amplitude [px] (paper: 1)")
    p.add_argument("--seed", type=int, help="random seed of the noise")
    p.add_argument("--mode", choices=("current", "desired", "mean"), help="interaction matrix used by the law")
    p.add_argument("--gain", type=float, metavar="G", help="constant gain lambda [1/s]")
    p.add_argument("--dt", type=float, metavar="S", help="control period [s]")


def scenario_from_args(args: argparse.Namespace):
    """The scenario named by --scenario with the command-line overrides applied (validated)."""
    from .control import ControlLaw
    from .scenario import resolve_scenario

    sc = resolve_scenario(args.scenario)
    changes: dict = {}
    if args.noise is not None:
        changes["noise_px"] = args.noise
    if args.seed is not None:
        changes["seed"] = args.seed
    if args.dt is not None:
        changes["dt"] = args.dt
    if args.mode is not None or args.gain is not None:
        law = sc.control
        changes["control"] = ControlLaw(
            gain=law.gain if args.gain is None else args.gain,
            interaction=law.interaction if args.mode is None else args.mode,
            sv_threshold=law.sv_threshold,
            max_linear_speed=law.max_linear_speed,
            max_angular_speed=law.max_angular_speed,
        )
    if getattr(args, "steps", None) is not None:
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
    from .simulation import simulate

    if args.steps is not None and args.steps < 1:
        raise ParaservoError(f"--steps must be >= 1, got {args.steps}")
    if args.out:
        format_from_path(args.out)
    sc = scenario_from_args(args)
    tr = simulate(sc, progress=_progress_printer())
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
            f"final |e| = {summary['final_error_norm']:.3e}, translation error = {summary['translation_error_m']:.3e} m, "
            f"rotation error = {summary['rotation_error_rad']:.3e} rad"
            + (f"\nwrote {args.out}" if args.out else "")
        )
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="paraservo-viz", description="Paracatadioptric visual servoing from lines")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    p = sub.add_parser("simulate", help="run the servo headless and print a summary")
    _add_scenario_args(p)
    p.add_argument("--steps", type=int, metavar="N", help="maximum number of iterations")
    p.add_argument("--out", metavar="FILE", help="export the trajectory (.csv, .json or .npz)")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.set_defaults(func=cmd_simulate)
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
