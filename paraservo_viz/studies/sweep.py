"""Parameter sweeps: a design of runs split into chunks, each chunk one call of the batched simulator
(:func:`~paraservo_viz.studies.batch.simulate_batch`, noisy or not), run by an executor
(:mod:`.executors`: this process, local processes or a Dask cluster), gathered into one table.

Design (:class:`SweepDesign`): the grid ``cameras x modes x gains x noises x fovs x translations x
rotations`` (the *points*; the field of view only for the perspective camera), each run from
``samples`` starts for each seed of ``seeds``. Sample i of seed s draws everything random from its
own stream, ``np.random.default_rng(SeedSequence(s, spawn_key=(i,)))``: the unit displacement
magnitudes (uniform in [0, 1), times ``max_translation`` [m] / ``max_rotation`` [rad]; or the
exact magnitude of a ``translations`` / ``rotations`` value), the two uniform directions and its
noise seed. So a run depends only on (point, seed, sample), never on the chunk it lands in or on
the executor: every executor and chunk size gives the same bits (``tests/studies/test_sweep.py``), and
every point is run from the same starts (a fair comparison).

Runs are numbered point-major: ``run = (point * len(seeds) + seed index) * samples + sample``; a
chunk is at most ``chunk`` consecutive samples of one point and seed.

Nothing lost (:func:`run_sweep` with ``out``): each finished chunk is written to
``out/chunks/cNNNNNN.npz`` and recorded in ``out/manifest.json`` (the options, their hash, the
chunk list, the chunks done), each file atomically; a re-run with the same options skips the chunks
done, a folder of other options is refused. At the end: ``sweep_runs.csv``, ``sweep_runs.npz``
(the same columns, :data:`RUN_COLUMNS`) and ``sweep.meta.json``.
"""

from __future__ import annotations

import dataclasses
import io
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

import numpy as np

from ..control import INTERACTION_MODES
from ..control.law import MAX_GAIN
from ..errors import ScenarioError
from ..inputs import describe
from ..outputs import json_text, text_writer
from ..scenario.scenario import MAX_NOISE_PX, Scenario
from ..sensors import CAMERAS, camera_sensor
from ..sim.trajectory import POSE_TOLERANCE_M, POSE_TOLERANCE_RAD
from ..version import __version__
from .batch import STATUS_NAMES, check_batchable, displaced_poses, simulate_batch
from .chunk_store import CHUNKS, MANIFEST, ChunkStore, auto_chunk, chunk_bounds  # noqa: F401 (CHUNKS, MANIFEST: re-exported)
from .executors import Executor, InlineExecutor

RUNS_CSV, RUNS_NPZ, META = "sweep_runs.csv", "sweep_runs.npz", "sweep.meta.json"
MAX_RUNS = 100_000_000


@dataclass(frozen=True)
class SweepDesign:
    """The runs of a sweep (metres, radians, pixels, degrees). ``gains`` None: the scenario's gain;
    ``translations`` / ``rotations`` empty: magnitudes uniform in [0, max] (as ``basin``)."""

    samples: int = 100
    max_translation: float = 0.3
    max_rotation: float = 0.6
    translations: tuple[float, ...] = ()
    rotations: tuple[float, ...] = ()
    cameras: tuple[str, ...] = ("omni",)
    modes: tuple[str, ...] = ("current",)
    gains: tuple[float | None, ...] = (None,)
    noises: tuple[float, ...] = (0.0,)
    fovs: tuple[float, ...] = (100.0,)
    seeds: tuple[int, ...] = (0,)
    steps: int = 3000
    chunk: int = 0  # runs per chunk (one simulate_batch call); 0: from the workers (chunk_store.auto_chunk)
    translation_tol: float = POSE_TOLERANCE_M
    rotation_tol: float = POSE_TOLERANCE_RAD

    def __post_init__(self) -> None:
        for name in ("translations", "rotations", "cameras", "modes", "gains", "noises", "fovs", "seeds"):
            values = tuple(getattr(self, name))
            object.__setattr__(self, name, values)
            if name not in ("translations", "rotations") and not values:
                raise ScenarioError(name, "needs at least one value")
            twice = next((v for i, v in enumerate(values) if v in values[:i]), None)
            if twice is not None:  # each grid value once: a repeated one would only run the same runs again
                shown = f" {twice:g}" if isinstance(twice, (int, float)) else ""
                raise ScenarioError(name[:-1], f"the value{shown} is given twice")
        if not 1 <= self.samples <= 10_000_000:
            raise ScenarioError("samples", f"must be in 1..10000000, got {self.samples}")
        if not 0 <= self.chunk <= 1_000_000:
            raise ScenarioError("chunk", f"must be in 1..1000000 runs, got {self.chunk}")
        if not 1 <= self.steps <= 10_000_000:
            raise ScenarioError("steps", f"must be in 1..10000000, got {self.steps}")
        for name, hi in (("max_translation", 10.0), ("max_rotation", np.pi)):
            v = getattr(self, name)
            if not (np.isfinite(v) and 0 < v <= hi):
                raise ScenarioError(name.replace("_", "-"), f"must be in (0, {hi:g}], got {v}")
        for name, hi in (("translations", 10.0), ("rotations", np.pi)):
            for v in getattr(self, name):
                if not (np.isfinite(v) and 0 <= v <= hi):
                    raise ScenarioError(name[:-1], f"values must be in [0, {hi:g}], got {v}")
        for c in self.cameras:
            if c not in CAMERAS:
                raise ScenarioError("camera", f"must be one of {', '.join(CAMERAS)}, got {c!r}")
        for m in self.modes:
            if m not in INTERACTION_MODES:
                raise ScenarioError("mode", f"must be one of {', '.join(INTERACTION_MODES)}, got {m!r}")
        for g in self.gains:
            if g is not None and not (np.isfinite(g) and 0 < g <= MAX_GAIN):
                raise ScenarioError("gain", f"values must be in (0, {MAX_GAIN:g}] 1/s (the scenario's range), got {g}")
        for v in self.noises:
            if not (np.isfinite(v) and 0 <= v <= MAX_NOISE_PX):
                raise ScenarioError(
                    "noise", f"values must be in [0, {MAX_NOISE_PX:g}] px (the scenario's range), got {v}"
                )
        for s in self.seeds:
            if not 0 <= s < 2**63:
                raise ScenarioError("seed", f"values must be in 0..2^63-1, got {describe(s)}")
        if self.runs > MAX_RUNS:
            raise ScenarioError("samples", f"the design has {self.runs} runs, more than {MAX_RUNS}")

    @property
    def points(self) -> list[dict[str, Any]]:
        """The grid points (camera, mode, gain, noise_px, fov_deg, translation, rotation); NaN
        translation / rotation: uniform in [0, max]; fov NaN for the omni camera."""
        out = []
        for camera in self.cameras:
            fovs = self.fovs if camera == "perspective" else (float("nan"),)
            for mode in self.modes:
                for gain in self.gains:
                    for noise in self.noises:
                        for fov in fovs:
                            for t in self.translations or (float("nan"),):
                                for r in self.rotations or (float("nan"),):
                                    out.append(
                                        {"camera": camera, "mode": mode, "gain": gain, "noise_px": noise}
                                        | {"fov_deg": fov, "translation": t, "rotation": r}
                                    )
        return out

    @property
    def runs(self) -> int:
        return len(self.points) * len(self.seeds) * self.samples

    def chunks(self) -> list[tuple[int, int, int, int]]:
        """(point, seed index, first sample, end sample) of every chunk, in run order: each series
        cut in equal pieces of at most ``chunk`` runs (:func:`.chunk_store.chunk_bounds`)."""
        if not self.chunk:
            raise ValueError("chunks() needs a chunk size: SweepDesign.with_chunk(workers) first")
        bounds = chunk_bounds(self.samples, self.chunk)
        return [(p, k, a, b) for p in range(len(self.points)) for k in range(len(self.seeds)) for a, b in bounds]

    def with_chunk(self, workers: int) -> SweepDesign:
        """This design with its chunk size fixed: ``chunk`` if set, else :func:`.chunk_store.auto_chunk`
        for ``workers``."""
        if self.chunk:
            return self
        series = len(self.points) * len(self.seeds)
        return dataclasses.replace(self, chunk=auto_chunk(self.samples, series, workers))

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class SweepContext:
    """What every chunk of a sweep shares: sent once to each worker (Dask: scattered), while a
    chunk's own task is four integers (:meth:`SweepDesign.chunks`)."""

    scenario: Scenario
    design: SweepDesign


def sample_draws(seed: int, start: int, stop: int) -> dict[str, np.ndarray]:
    """The random draws of samples start..stop-1 of ``seed``, each from its own stream
    ``default_rng(SeedSequence(seed, spawn_key=(i,)))``: unit magnitudes (n,), unit directions (n, 3)
    of the translation and the rotation, noise seed (n,)."""
    n = stop - start
    u = np.empty((n, 2))
    dirs = np.empty((n, 2, 3))
    noise_seed = np.empty(n, dtype=np.int64)
    for j, i in enumerate(range(start, stop)):
        g = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(i,)))
        u[j] = g.random(2)
        dirs[j] = g.normal(size=(2, 3))
        noise_seed[j] = g.integers(0, 2**63 - 1)
    dirs /= np.linalg.norm(dirs, axis=-1, keepdims=True)
    return {"u_t": u[:, 0], "u_r": u[:, 1], "dir_t": dirs[:, 0], "dir_r": dirs[:, 1], "noise_seed": noise_seed}


def point_scenario(scenario: Scenario, point: dict[str, Any], steps: int) -> Scenario:
    """The scenario of one grid point: its interaction mode, gain, noise and step limit."""
    law = dataclasses.replace(
        scenario.control,
        interaction=point["mode"],
        gain=scenario.control.gain if point["gain"] is None else point["gain"],
    )
    return scenario.replace(control=law, noise_px=point["noise_px"], max_steps=steps)


def keep_freed_memory() -> None:
    """glibc: keep freed blocks up to 32 MiB mapped (``mallopt`` trim threshold 32 MiB, mmap
    threshold 16 MiB), as the batch's own trick does where glibc's thresholds are still dynamic.
    Dask's nanny starts its workers with ``MALLOC_TRIM_THRESHOLD_=65536``, which freezes them: each
    step's freed temporaries were returned to the OS and faulted back in (a 2-worker LocalCluster
    ran at a third of the local processes' speed). No effect elsewhere (other C libraries)."""
    global _MALLOC_TUNED
    if _MALLOC_TUNED:
        return
    _MALLOC_TUNED = True
    try:
        import ctypes

        libc = ctypes.CDLL("libc.so.6")
        libc.mallopt(-1, 32 << 20)  # M_TRIM_THRESHOLD
        libc.mallopt(-3, 16 << 20)  # M_MMAP_THRESHOLD
    except (OSError, AttributeError):
        pass


_MALLOC_TUNED = False


def run_chunk(context: SweepContext, chunk: tuple[int, int, int, int]) -> dict[str, np.ndarray]:
    """One chunk (point, seed index, first sample, end sample): its starts, one
    :func:`simulate_batch` call, the per-run columns."""
    keep_freed_memory()
    d = context.design
    point_index, seed_index, start, stop = chunk
    p = d.points[point_index]
    draws = sample_draws(d.seeds[seed_index], start, stop)
    t_mag = (
        draws["u_t"] * d.max_translation if np.isnan(p["translation"]) else np.full(len(draws["u_t"]), p["translation"])
    )
    r_mag = draws["u_r"] * d.max_rotation if np.isnan(p["rotation"]) else np.full(len(draws["u_r"]), p["rotation"])
    sc = point_scenario(context.scenario, p, d.steps)
    poses = displaced_poses(sc.desired_pose, draws["dir_t"] * t_mag[:, None], draws["dir_r"] * r_mag[:, None])
    sensor = camera_sensor(p["camera"], sc.camera, 100.0 if np.isnan(p["fov_deg"]) else p["fov_deg"], sc.feature_set)
    res = simulate_batch(sc, poses, sensor, seeds=draws["noise_seed"])
    return {
        "sample": np.arange(start, stop),
        "translation_m": t_mag,
        "rotation_rad": r_mag,
        "noise_seed": draws["noise_seed"],
        "status": res.status,
        "steps": res.steps,
        "final_error_norm": res.error_norm,
        "translation_error_m": res.translation_error,
        "rotation_error_rad": res.rotation_error,
        "success": res.success(d.translation_tol, d.rotation_tol),
    }


#: The columns of the run table, with their units.
RUN_COLUMNS = {
    "run": "index of the run (from 0; point-major, then seed, then sample)",
    "point": "index of the grid point",
    "camera": "omni or perspective",
    "mode": "interaction matrix: current, desired or mean",
    "gain": "constant gain lambda [1/s] (empty: the scenario's, possibly adaptive)",
    "noise_px": "image noise amplitude [px]",
    "fov_deg": "perspective field of view [deg] (empty for omni)",
    "seed": "the sweep seed of the sample",
    "sample": "index of the start (the same starts for every point)",
    "translation_m": "initial displacement, translation [m]",
    "rotation_rad": "initial displacement, rotation [rad]",
    "noise_seed": "seed of the run's noise stream (Scenario.seed of the single simulator)",
    "status": "converged, max steps, lost line, non-finite, flown off, diverging or settled (README: Failure modes)",
    "steps": "iterations (integer)",
    "final_error_norm": "|s - s*| at the last step",
    "translation_error_m": "final pose error, translation [m]",
    "rotation_error_rad": "final pose error, rotation [rad]",
    "success": "1 if every line stayed usable and the final pose is within the tolerances, else 0",
}


@dataclass
class SweepResult:
    """The design and the run table (:data:`RUN_COLUMNS`, one array each, in run order)."""

    design: SweepDesign
    table: dict[str, np.ndarray]

    def summary(self) -> dict[str, float]:
        """Success rate per grid point, keyed by its label."""
        ok, point = self.table["success"], self.table["point"]
        return {label: float(ok[point == i].mean()) for i, label in enumerate(point_labels(self.design))}


def point_labels(design: SweepDesign) -> list[str]:
    """``camera / mode`` and the other values that vary over the grid, for each point."""
    varying = [
        (key, fmt)
        for key, values, fmt in (
            ("gain", design.gains, "g={:g}"),
            ("noise_px", design.noises, "noise={:g}px"),
            ("fov_deg", design.fovs, "fov={:g}"),
            ("translation", design.translations, "t={:g}m"),
            ("rotation", design.rotations, "r={:g}rad"),
        )
        if len(values) > 1
    ]
    labels = []
    for p in design.points:
        extra = [fmt.format(p[k]) for k, fmt in varying if p[k] is not None and not np.isnan(p[k])]
        labels.append(" ".join([f"{p['camera']} / {p['mode']}", *extra]))
    return labels


# --- running, with the folder of finished chunks -------------------------------------------------


def run_sweep(
    scenario: Scenario,
    design: SweepDesign,
    executor: Executor | None = None,
    out: Path | ChunkStore | None = None,
    progress: Callable[[int, int, int], None] | None = None,
) -> SweepResult:
    """Run every chunk of ``design`` on ``executor`` (default: this process) and gather the table.

    ``design.chunk`` 0: the chunking of ``out``'s manifest when resuming, else
    :meth:`SweepDesign.with_chunk` for the executor's workers. ``out``: the folder of finished
    chunks (resumed if it holds this sweep's manifest), or its :class:`ChunkStore` already opened; None keeps
    them in memory.
    ``progress(runs done, runs in all, runs done before this call)`` after each chunk.
    """
    check_batchable(scenario)
    executor = executor or InlineExecutor()
    store = ChunkStore(out, scenario, design) if isinstance(out, Path) else out
    if store is None:
        design = design.with_chunk(executor.workers)
    else:
        if not store.design.chunk:  # resumed: the manifest's chunk size is already set
            store.set_design(store.design.with_chunk(executor.workers))
        design = store.design
    chunks = design.chunks()
    results: dict[int, dict[str, np.ndarray]] = {}
    done = store.open() if store is not None else set()
    todo = [i for i in range(len(chunks)) if i not in done]
    size = [c[3] - c[2] for c in chunks]
    before = sum(size[i] for i in done)
    count = before
    if store is not None:
        store.write_manifest()
    if progress is not None:
        progress(count, design.runs, before)
    tasks = [chunks[i] for i in todo]
    for j, cols in executor.map_unordered(run_chunk, tasks, SweepContext(scenario, design)):
        i = todo[j]
        if store is not None:
            store.save(i, cols)
        else:
            results[i] = cols
        count += size[i]
        if progress is not None:
            progress(count, design.runs, before)
    parts = [results[i] if i in results else store.load(i) for i in range(len(chunks))]  # type: ignore[union-attr]
    return SweepResult(design, _table(design, chunks, parts))


def _table(design: SweepDesign, chunks: list[tuple[int, int, int, int]], parts: list[dict[str, np.ndarray]]) -> dict:
    points = design.points
    lengths = [len(p["sample"]) for p in parts]
    pidx = np.repeat([c[0] for c in chunks], lengths)
    sidx = np.repeat([c[1] for c in chunks], lengths)
    table: dict[str, np.ndarray] = {"run": np.arange(sum(lengths)), "point": pidx}
    table["camera"] = np.array([p["camera"] for p in points])[pidx]
    table["mode"] = np.array([p["mode"] for p in points])[pidx]
    table["gain"] = np.array([np.nan if p["gain"] is None else p["gain"] for p in points], dtype=float)[pidx]
    table["noise_px"] = np.array([p["noise_px"] for p in points], dtype=float)[pidx]
    table["fov_deg"] = np.array([p["fov_deg"] for p in points], dtype=float)[pidx]
    table["seed"] = np.array(design.seeds, dtype=np.int64)[sidx]
    for name in RUN_COLUMNS:
        if name not in table:
            table[name] = np.concatenate([p[name] for p in parts])
    return table


# --- files ---------------------------------------------------------------------------------------


def _write_runs_csv(result: SweepResult, f: IO[str]) -> None:
    import csv

    t = result.table
    w = csv.writer(f, lineterminator="\n")
    w.writerow(list(RUN_COLUMNS))
    floats = {"gain", "noise_px", "fov_deg", "translation_m", "rotation_rad"}
    floats |= {"final_error_norm", "translation_error_m", "rotation_error_rad"}
    cols = []
    for name in RUN_COLUMNS:
        a = t[name]
        if name == "status":
            cols.append([STATUS_NAMES[int(v)] for v in a])
        elif name in floats:
            cols.append(["" if not np.isfinite(v) else repr(v) for v in a.tolist()])
        elif a.dtype == bool:
            cols.append(a.astype(int).tolist())
        else:
            cols.append(a.tolist())
    w.writerows(zip(*cols))


def sweep_metadata(result: SweepResult, scenario: Scenario) -> dict[str, Any]:
    """The side-car: the design, the scenario, the version, the success rate per point, the units."""
    return {
        "format": "paraservo-viz sweep",
        "version": 1,
        "package_version": __version__,
        "design": result.design.to_dict(),
        "points": point_labels(result.design),
        "runs": int(len(result.table["run"])),
        "scenario": scenario.to_dict(),
        "success_rate": result.summary(),
        "units": {RUNS_CSV: RUN_COLUMNS, RUNS_NPZ: RUN_COLUMNS},
    }


def sweep_files(result: SweepResult, scenario: Scenario) -> dict[str, Any]:
    """``{file name: content}``: the run table as CSV and NPZ, and the side-car."""
    buf = io.BytesIO()
    np.savez(buf, **result.table)
    return {
        META: json_text(sweep_metadata(result, scenario)),
        RUNS_CSV: text_writer(lambda f: _write_runs_csv(result, f)),
        RUNS_NPZ: buf.getvalue(),
    }
