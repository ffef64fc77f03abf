"""What every command shares: the scenario options and their errors, the progress line, Ctrl-C."""

from __future__ import annotations

import argparse
import logging
import signal
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ..console import EXIT_INTERRUPTED, finite_float, option_int  # noqa: F401 (EXIT_INTERRUPTED: the commands')
from ..errors import ParaservoError, ScenarioError

log = logging.getLogger("paraservo_viz")
#: Option that sets each scenario key: an error about the key names the option when it was given.
OPTION_KEYS = {
    "noise.pixels": "--noise",
    "noise.seed": "--seed",
    "control.dt": "--dt",
    "control.gain": "--gain",
    "control.interaction": "--mode",
    "features": "--features",
    "camera.feature_set": "--feature-set",
    "stop.max_steps": "--steps",
    "perspective.fov_deg": "--fov",
}
#: Options of the scenario that render uses only with --trajectory.
RUN_OPTIONS = ("noise", "seed", "mode", "gain", "dt", "features", "feature_set", "steps", "settle")
IMAGE_EXTENSIONS = ("png", "jpg", "jpeg")


#: Resolution of PNG figures [dots per inch] (PDF and SVG are vector): the default and the range.
DEFAULT_DPI = 150
DPI_RANGE = (50, 600)


def add_dpi_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--dpi", type=option_int, metavar="N", help=f"PNG figure resolution (default {DEFAULT_DPI})")


def check_dpi(dpi: int | None) -> None:
    """``--dpi`` in :data:`DPI_RANGE` (None: the default)."""
    if dpi is not None and not DPI_RANGE[0] <= dpi <= DPI_RANGE[1]:
        raise ParaservoError(f"--dpi: must be in {DPI_RANGE[0]}..{DPI_RANGE[1]}, got {dpi}")


def add_scenario_args(p: argparse.ArgumentParser, scenario: bool = True, all_modes: bool = False) -> None:
    """The scenario options of a run command (``scenario=False``: without ``--scenario``, for a
    command whose positional argument names the scenario; ``all_modes``: ``--mode all`` is
    offered, for a command that runs every mode)."""
    if scenario:
        p.add_argument("--scenario", default="paper", help="'paper' (Section 4) or a scenario JSON file")
    p.add_argument("--noise", type=finite_float, metavar="PX", help="image noise amplitude [px] (paper: 1)")
    p.add_argument("--seed", type=option_int, help="random seed of the noise")
    p.add_argument(
        "--mode",
        choices=("current", "desired", "mean", "all") if all_modes else ("current", "desired", "mean"),
        help="interaction matrix used by the law" + (" ('all': each of the three)" if all_modes else ""),
    )
    p.add_argument("--gain", type=finite_float, metavar="G", help="constant gain lambda [1/s]")
    p.add_argument("--dt", type=finite_float, metavar="S", help="control period [s]")
    p.add_argument(
        "--features",
        choices=("analytic", "image", "tracked"),
        help="feature source: the model (+ noisy arc points), the rendered lines, or the tracker in the camera image",
    )
    p.add_argument(
        "--feature-set",
        metavar="normal_ratio|sphere",
        help="the unified camera's features (scenario key camera.feature_set): (n_x, n_y)/n_z (default) "
        "or the sphere normal h (3 per line)",
    )
    add_settle_arg(p)


def add_settle_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--settle",
        action="store_const",
        const=True,
        help="stop a run once |e| settles (no progress over 3 time constants; scenario key stop.settle): "
        "noisy runs end at their noise floor instead of the step limit",
    )


def scenario_from_args(args: argparse.Namespace):
    """The scenario named by --scenario with the command-line overrides applied (validated)."""
    from ..scenario import resolve_scenario

    sc = resolve_scenario(args.scenario)
    try:
        sc = apply_options(sc, args)
    except ScenarioError as exc:
        raise option_error(exc, args) from None
    for note in sc.lines.corrections:
        print(f"note: {note}", file=sys.stderr)
    print_control_warnings(sc.control, sc.dt)
    return sc


def scenario_inputs(spec: str, sc) -> list[tuple[str, Path]]:
    """The files a run reads, which no output may replace: the scenario file (``spec``; none for
    ``paper``), its calibration file (``camera.calibration``, relative to the scenario's folder)
    and its URDF file (a built-in robot is not a user's file)."""
    if spec == "paper":
        return []
    from ..inputs import read_input
    from ..robot import is_robot_name
    from ..scenario.scenario_file import parse_json

    path = Path(spec)
    found = [("scenario file", path)]
    try:  # read again (bounded, already validated): the scenario keeps the calibration's values, not its path
        camera = parse_json(read_input(path, "scenario")).get("camera")
    except (ParaservoError, AttributeError):
        camera = None
    if isinstance(camera, dict) and isinstance(camera.get("calibration"), str) and camera["calibration"]:
        found.append(("calibration file", path.parent / camera["calibration"]))
    if sc.robot is not None and not is_robot_name(sc.robot.urdf):
        found.append(("URDF file", Path(sc.robot.urdf_path)))
    return found


def check_out(out: str | Path | None, spec: str, sc) -> None:
    """``--out`` (None: not given) checked again now that the scenario is loaded: none of its
    input files (:func:`scenario_inputs`); a CSV's side-car included."""
    if out is None:
        return
    from ..outputs import check_not_input

    inputs = scenario_inputs(spec, sc)
    check_not_input(out, inputs)
    if Path(out).suffix.lower() == ".csv":
        from ..export import sidecar_path

        check_not_input(sidecar_path(out), inputs)


def print_control_warnings(law, dt: float) -> list[str]:
    """Print (and return) what the gain and dt say before a run (``warning: lambda dt = ...``)."""
    from ..sim.monitor import control_warnings

    found = control_warnings(law, dt)
    for w in found:
        print(f"warning: {w}", file=sys.stderr)
    return found


def given_options(args: argparse.Namespace) -> set[str]:
    """The scenario options typed on the command line (``--noise``, ``--gain``, ...)."""
    names = ("noise", "seed", "mode", "gain", "dt", "features", "feature_set", "steps", "fov", "settle")
    return {f"--{n.replace('_', '-')}" for n in names if getattr(args, n, None) is not None}


def option_error(exc: ScenarioError, args: argparse.Namespace) -> ParaservoError:
    """``exc`` naming the option the user typed (``--noise: ...``) instead of the scenario key
    (``noise.pixels: ...``), when the value came from that option."""
    option = OPTION_KEYS.get(exc.where)
    if option is not None and option in given_options(args):
        return ParaservoError(f"{option}: {exc.why}")
    return exc


def apply_options(sc, args: argparse.Namespace):
    """``sc`` with the options typed; every value is checked by the scenario itself (one table
    of ranges: :mod:`paraservo_viz.scenario.scenario`), so an option's range is its key's."""
    from ..control import ControlLaw

    changes: dict = {}
    if args.noise is not None:
        changes["noise_px"] = args.noise
    if args.seed is not None:
        changes["seed"] = args.seed
    if args.dt is not None:
        changes["dt"] = args.dt
    if args.features is not None:
        changes["feature_source"] = args.features
    if getattr(args, "feature_set", None) is not None:
        changes["feature_set"] = args.feature_set
    if getattr(args, "settle", None):
        changes["settle"] = True
    if (args.mode is not None and args.mode != "all") or args.gain is not None:
        law = sc.control
        changes["control"] = ControlLaw(
            gain=law.gain if args.gain is None else args.gain,
            interaction=law.interaction if args.mode in (None, "all") else args.mode,
            sv_threshold=law.sv_threshold,
            max_linear_speed=law.max_linear_speed,
            max_angular_speed=law.max_angular_speed,
        )
    if getattr(args, "steps", None) is not None:  # its range is the scenario's (stop.max_steps)
        changes["max_steps"] = args.steps
    return sc.replace(**changes) if changes else sc


class StatusLine:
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


STATUS = StatusLine()


#: A progress line to a file or pipe (not a terminal): at each 10 % of the run, and at least this
#: often [s] (a 10M-step run's 10 % can take an hour).
LOG_PROGRESS_S = 30.0


def progress_printer() -> Callable[[int, int, float], None]:
    """The run's progress line on stderr after its first second: on a terminal at each call (every
    1 % of the run and at least every 1000 steps: ``simulate``), to a file at each 10 % and at least
    every :data:`LOG_PROGRESS_S`."""
    start = time.perf_counter()
    tty = sys.stderr.isatty()
    last = [-1, start]  # the 10 % bucket last shown, and when

    def show(k: int, total: int, err: float) -> None:
        pct = 100 * k // max(total, 1)
        now = time.perf_counter()
        if now - start < 1.0 or (not tty and pct // 10 == last[0] and now - last[1] < LOG_PROGRESS_S):
            return
        last[0], last[1] = pct // 10, now
        STATUS.show(f"step {k}/{total} ({pct}%) |e| = {err:.3e}")

    return show


class StopOnCtrlC:
    """While active, the first Ctrl-C (SIGINT) only sets :attr:`asked` (the run stops at its next
    step, keeping what was done); a second one raises KeyboardInterrupt as usual. A process that
    was started with SIGINT ignored (a background job of a non-interactive shell, POSIX) keeps
    ignoring it, as every command does (Python's own rule: no KeyboardInterrupt then)."""

    def __init__(self) -> None:
        self.asked = False
        self._previous: Any = None

    def __call__(self) -> bool:
        return self.asked

    def _on_sigint(self, signum: int, frame: Any) -> None:
        self.asked = True
        signal.signal(signal.SIGINT, signal.default_int_handler)

    def __enter__(self) -> StopOnCtrlC:
        ignored = signal.getsignal(signal.SIGINT) is signal.SIG_IGN
        if threading.current_thread() is threading.main_thread() and not ignored:
            self._previous = signal.signal(signal.SIGINT, self._on_sigint)
        return self

    def __exit__(self, *exc: Any) -> None:
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)


class _InterruptLine:
    """Whether the Ctrl-C line of this command was said already (:func:`say_interrupted`)."""

    said = False


def say_interrupted(detail: str) -> None:
    """Say the Ctrl-C line now, with what was kept (``interrupted: kept 3 of 10 chunks in swi: run
    the same command to resume``): one line, said before the workers are stopped (a second Ctrl-C
    then must not lose it); the command line's own ``interrupted`` is not said again."""
    from ..console import say

    STATUS.end()
    say(f"interrupted: {detail}")
    _InterruptLine.said = True


def interrupt_said(reset: bool = False) -> bool:
    """Whether :func:`say_interrupted` said the Ctrl-C line (``reset``: and forget it, for the next
    command run in this process)."""
    said = _InterruptLine.said
    if reset:
        _InterruptLine.said = False
    return said


def refuse_unused(args: argparse.Namespace) -> None:
    """Options a command would ignore are refused, not silently dropped."""
    if args.command == "basin":
        if args.noise is not None and args.noise != 0:
            raise ParaservoError(
                "--noise: basin runs are noise-free (batched, analytic features): use simulate for a noisy run"
            )
        if args.features in ("image", "tracked"):
            raise ParaservoError(
                f"--features {args.features}: basin runs use analytic features (batched): "
                f"use simulate --features {args.features}"
            )
    if args.command == "render" and not args.trajectory:
        for name in RUN_OPTIONS:
            if getattr(args, name, None) is not None:
                raise ParaservoError(
                    f"--{name.replace('_', '-')}: only used with --trajectory (render draws one pose without a run)"
                )


def make_folder(folder: Path) -> list[Path]:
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
        remove_folders(missing)
        raise ParaservoError(f"--out {folder}: cannot create the folder ({exc.strerror or exc})") from None
    return missing


def remove_folders(created: list[Path]) -> None:
    for p in reversed(created):
        try:
            p.rmdir()
        except OSError:
            pass


def stop_children(timeout_s: float = 2.0) -> None:
    """End the worker processes a Ctrl-C left behind (a pool interrupted while it was starting one
    has not registered it, and Python's exit would wait for that process forever)."""
    import multiprocessing  # here: most commands start no process

    children = multiprocessing.active_children()
    for p in children:
        p.terminate()
    end = time.monotonic() + timeout_s
    for p in children:
        p.join(max(0.0, end - time.monotonic()))
        if p.is_alive():
            p.kill()
