"""``sweep``: a grid of runs (gains, modes, noise, cameras, fields of view, seeds, start displacements)
on local processes or a Dask cluster, resumable (:mod:`paraservo_viz.studies.sweep`).

Also the executor options shared with ``basin`` (:func:`add_executor_args`, :func:`make_executor_from_args`)
and the progress line with runs/s and the time left (:func:`rate_progress`).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from dataclasses import replace
from typing import Any

from ..console import a_text_of, option_int
from ..errors import ParaservoError, ScenarioError
from ..outputs import check_entries, check_folder, json_safe, shown, write_files
from .common import OPTION_KEYS, STATUS, add_settle_arg, finite_float, print_control_warnings, say_interrupted

#: Without --workers/--dask, a sweep or basin of fewer runs runs in this process.
INLINE_RUNS = 512


def add_executor_args(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--workers", type=option_int, metavar="N", help="local processes (default: every core, this one for < 512 runs)"
    )
    p.add_argument(
        "--dask", metavar="ADDR", help="run on Dask: 'local' (a LocalCluster) or a scheduler tcp://HOST:8786"
    )
    p.add_argument(
        "--chunk",
        type=option_int,
        metavar="RUNS",
        help="runs per chunk (default: up to 4 chunks per worker, 2048..4096 runs)",
    )


def check_executor_args(args: argparse.Namespace) -> None:
    """The executor options, refused before any work (one line each)."""
    from ..studies.executors import check_dask_address, check_workers, dask_modules

    if args.chunk is not None and not 1 <= args.chunk <= 1_000_000:
        raise ParaservoError(f"--chunk: must be in 1..1000000 runs, got {args.chunk}")
    check_workers(args.workers, args.dask)
    if args.dask is not None:
        check_dask_address(args.dask)
        dask_modules()


def make_executor_from_args(args: argparse.Namespace, runs: int) -> Any:
    """The engine of ``--workers`` / ``--dask``; without either, fewer than :data:`INLINE_RUNS`
    runs run in this process (starting worker processes would cost more than they save)."""
    from ..studies.executors import InlineExecutor, make_executor

    if args.workers is None and args.dask is None and runs < INLINE_RUNS:
        return InlineExecutor()
    return make_executor(args.workers, args.dask)


def rate_progress() -> Callable[[int, int, int], None]:
    """``show(done, total, before)``: runs done, runs/s since the start, time left."""
    start = time.perf_counter()
    tty = sys.stderr.isatty()
    last = [-1.0]

    def show(done: int, total: int, before: int) -> None:
        now = time.perf_counter()
        if done < total and now - last[0] < (0.2 if tty else 10.0):
            return
        last[0] = now
        rate = (done - before) / max(now - start, 1e-9)
        left = (total - done) / rate if rate > 0 else float("inf")
        eta = "?" if left == float("inf") else f"{left:.0f} s" if left < 120 else f"{left / 60:.1f} min"
        filled = int(30 * done / max(total, 1))
        STATUS.show(f"[{'#' * filled}{'.' * (30 - filled)}] {done}/{total} runs, {rate:.0f} runs/s, ETA {eta}")

    return show


def _items(one: str, convert: Callable[[str], Any]) -> Callable[[str], tuple[Any, ...]]:
    """The parser of ``--name A,B,..``: every item converted, none empty (what the user typed is
    described by its position and length, never quoted; argparse names the option). ``convert``
    raises ValueError (then: "is not ``one``") or an ArgumentTypeError saying why."""

    def parse(text: str) -> tuple[Any, ...]:
        items = text.split(",")
        values = []
        for k, item in enumerate(items, 1):
            where = f"item {k} of {len(items)}"
            if not item.strip():
                raise argparse.ArgumentTypeError(f"{where} is empty (expected {one} per item)")
            try:
                values.append(convert(item.strip()))
            except argparse.ArgumentTypeError as exc:
                raise argparse.ArgumentTypeError(f"{where}: {exc}") from None
            except ValueError:
                raise argparse.ArgumentTypeError(f"{where} is not {one} ({a_text_of(item.strip())})") from None
        return tuple(values)

    return parse


def _finite(text: str) -> float:
    """A list item's number: :func:`finite_float` (1e400 or 400 digits: refused as typed, not as inf);
    text that is no number at all: ValueError, for :func:`_items`' message."""
    try:
        float(text)
    except ValueError:
        raise ValueError(text) from None
    return finite_float(text)


def _integer(text: str) -> int:
    """A list item's integer: :func:`option_int` (400 digits by their count); no integer: ValueError."""
    if not text.lstrip("+-").isdigit():
        raise ValueError(text)
    return option_int(text)


def _floats(unit: str = "") -> Callable[[str], tuple[float, ...]]:
    return _items(f"a number{unit}", _finite)


def register(sub: Any) -> None:
    """Add the ``sweep`` command to the subparsers ``sub``."""
    p = sub.add_parser("sweep", help="a grid of batched runs on local processes or Dask, resumable")
    p.add_argument("--scenario", default="paper", help="'paper' (Section 4) or a scenario JSON file")
    p.add_argument("--samples", type=option_int, default=100, help="starts per seed (default 100)")
    p.add_argument("--max-translation", type=finite_float, metavar="M", help="random starts up to M [m] (default 0.3)")
    p.add_argument("--max-rotation", type=finite_float, metavar="R", help="random starts up to R [rad] (default 0.6)")
    p.add_argument("--translation", type=_floats(" [m]"), metavar="M,..", help="exact magnitudes [m]")
    p.add_argument("--rotation", type=_floats(" [rad]"), metavar="R,..", help="exact magnitudes [rad]")
    p.add_argument("--camera", type=_items("a name", str), default=("omni",), metavar="C,..", help="omni, perspective")
    p.add_argument("--mode", type=_items("a name", str), default=None, metavar="M,..", help="current, desired, mean")
    p.add_argument("--gain", type=_floats(" [1/s]"), metavar="G,..", help="constant gains [1/s]")
    p.add_argument("--noise", type=_floats(" [px]"), default=(0.0,), metavar="PX,..", help="[px]")
    p.add_argument("--fov", type=_floats(" [deg]"), metavar="DEG,..", help="perspective (default 100)")
    p.add_argument("--seed", type=_items("an integer", _integer), default=(0,), metavar="S,..", help="sweep seeds")
    p.add_argument("--steps", type=option_int, default=3000, help="iterations per run")
    p.add_argument("--bins", type=option_int, default=6, help="displacement bins of the basin figures")
    add_settle_arg(p)
    add_executor_args(p)
    p.add_argument("--out", default="sweep", metavar="DIR", help="folder of the chunks and tables (resumable)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_sweep)


def refuse_contradictions(args: argparse.Namespace) -> None:
    """Options that another option makes meaningless are refused, not silently ignored."""
    for exact, limit in (("translation", "max_translation"), ("rotation", "max_rotation")):
        if getattr(args, exact) is not None and getattr(args, limit) is not None:
            raise ParaservoError(
                f"--{limit.replace('_', '-')} with --{exact}: the magnitudes are exact, the maximum would be "
                f"ignored: give one of the two"
            )
    if args.fov is not None and "perspective" not in args.camera:
        raise ParaservoError("--fov: only the perspective camera has a field of view: add --camera perspective")


def cmd_sweep(args: argparse.Namespace) -> int:
    from ..scenario import resolve_scenario
    from ..studies.sweep import SweepDesign, run_sweep, sweep_files

    check_executor_args(args)
    sc = resolve_scenario(args.scenario)
    from ..studies.batch import check_batchable

    try:
        check_batchable(sc)
    except ScenarioError as exc:
        raise ParaservoError(f"--scenario {args.scenario}: {exc}") from None
    if args.settle:
        sc = sc.replace(settle=True)
    refuse_contradictions(args)
    try:
        design = SweepDesign(
            samples=args.samples,
            max_translation=0.3 if args.max_translation is None else args.max_translation,
            max_rotation=0.6 if args.max_rotation is None else args.max_rotation,
            translations=args.translation or (),
            rotations=args.rotation or (),
            cameras=args.camera,
            modes=args.mode or (sc.control.interaction,),
            gains=args.gain or (None,),
            noises=args.noise,
            fovs=args.fov or (100.0,),
            seeds=args.seed,
            steps=args.steps,
            chunk=args.chunk or 0,
        )
        from ..sensors import camera_sensor

        for camera in design.cameras:
            for fov in design.fovs:
                camera_sensor(camera, sc.camera, fov)
    except ScenarioError as exc:  # the design's fields are named as their options; a sensor's keys through OPTION_KEYS
        raise ParaservoError(f"{OPTION_KEYS.get(exc.where, '--' + exc.where)}: {exc.why}") from None
    for gain in dict.fromkeys(design.gains):  # what each gain and dt say, before any work
        print_control_warnings(sc.control if gain is None else replace(sc.control, gain=gain), sc.dt)
    if not 1 <= args.bins <= 50:
        raise ParaservoError(f"--bins: must be in 1..50, got {args.bins}")
    out = check_folder(args.out, "--out")
    from ..studies.basin import BASIN_FILES
    from ..studies.sweep import META, RUNS_CSV, RUNS_NPZ, ChunkStore

    basin_too = not design.translations and not design.rotations  # random starts: a basin map too
    check_entries(out, (RUNS_CSV, RUNS_NPZ, META, *(BASIN_FILES if basin_too else ())))

    store = ChunkStore(out, sc, design)  # another sweep's folder: refused before any work
    executor = make_executor_from_args(args, design.runs)
    n_chunks = 0
    try:
        if not store.design.chunk:  # a resumed sweep has its manifest's chunks
            store.set_design(store.design.with_chunk(executor.workers))
        for note in store.notes:
            print(f"note: {note}", file=sys.stderr)
        n_chunks, done = len(store.chunks), store.open()
        if done:
            print(f"resuming: {len(done)} of {n_chunks} chunks already in {out}", file=sys.stderr)
        res = run_sweep(sc, store.design, executor, store, rate_progress())
    except KeyboardInterrupt:  # say what is kept first: a second Ctrl-C while the workers stop must not lose it
        say_interrupted(f"kept {len(store.done)} of {n_chunks} chunks in {shown(out)}: run the same command to resume")
        raise
    finally:
        executor.close()
    STATUS.end()
    try:
        files = dict(sweep_files(res, sc))
        if basin_too:
            files.update(_basin_files(res, sc, args.bins))
        write_files([(out / name, content) for name, content in files.items()], "--out")
    except KeyboardInterrupt:  # every chunk is kept: the same command writes the outputs from them
        say_interrupted(
            f"kept {n_chunks} of {n_chunks} chunks in {shown(out)}: run the same command to write the outputs"
        )
        raise
    summary = res.summary()
    if args.json:
        print(json.dumps(json_safe({"success_rate": summary, "runs": design.runs, "out": str(out)}), allow_nan=False))
    else:
        per = len(design.seeds) * design.samples
        for k, v in summary.items():
            print(f"{k:32} success {v * 100:5.1f}% of {per}")
        print(f"{design.runs} runs on {executor.name}; wrote {shown(out)}/{', '.join(files)}")
    return 0


def _basin_files(res: Any, sc: Any, bins: int) -> dict[str, Any]:
    """The basin tables and figures of a sweep of random starts."""
    from ..imaging.basin_figures import basin_figure_files
    from ..studies.basin import basin_files, basin_from_sweep

    basin = basin_from_sweep(res, bins)
    files: dict[str, Any] = dict(basin_files(basin, sc))
    files.update(basin_figure_files(basin))
    return files
