"""Convergence-basin maps: how often the servo reaches the desired pose from random displaced starts,
for each camera (omni / perspective) and interaction mode, against the initial displacement.

All cameras and modes are run from the same seeded initial poses (a fair comparison); runs go
through :func:`~paraservo_viz.studies.batch.simulate_batch` in chunks. A run succeeds when every line stayed
visible and usable all the way and its final pose is within the tolerances
(:meth:`~paraservo_viz.studies.batch.BatchResult.success`, the tolerances of
:mod:`~paraservo_viz.sim.trajectory`: 1 mm and 0.1 degree).

Files (:func:`write_basin`, each written atomically): ``basin_samples.csv`` (one row per camera,
mode and sample), ``basin_rates.csv`` (success rate per displacement bin) and ``basin.meta.json``
(the settings, the scenario, the package version and the unit of every column).
"""

from __future__ import annotations

import csv
import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import numpy as np
from numpy.typing import NDArray

from ..control import INTERACTION_MODES
from ..core.unified import XI_MAX, unified_like
from ..errors import ParaservoError, ScenarioError
from ..outputs import Writer, json_safe, json_text, text_writer, write_files
from ..scenario.scenario import Scenario
from ..sensors import CAMERAS
from ..sim.trajectory import POSE_TOLERANCE_M, POSE_TOLERANCE_RAD
from ..version import __version__
from .batch import STATUS_NAMES
from .sweep import MAX_RUNS, SweepDesign, SweepResult, point_labels, run_sweep


@dataclass(frozen=True)
class BasinConfig:
    """Sampling and success settings (metres, radians)."""

    samples: int = 500
    max_translation: float = 0.3
    max_rotation: float = 0.6
    cameras: tuple[str, ...] = CAMERAS
    modes: tuple[str, ...] = ("current",)
    seed: int = 0
    fov_deg: float = 100.0
    steps: int = 3000
    translation_tol: float = POSE_TOLERANCE_M
    rotation_tol: float = POSE_TOLERANCE_RAD
    bins: int = 6
    #: ``basin --xi``: run the omni camera as ``UnifiedCamera(xi)`` for each value (the scenario's
    #: image scale, default field for xi: :func:`~paraservo_viz.core.unified.unified_like`), keyed
    #: ``unified xi=X``; empty: the scenario's own camera
    xis: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        for xi in self.xis:
            if not (isinstance(xi, (int, float)) and 0.0 <= xi <= XI_MAX):
                raise ScenarioError("xi", f"each value must be in [0, {XI_MAX:g}], got {xi!r}")
        if self.xis and "omni" not in self.cameras:
            raise ScenarioError("xi", "the xi values are for the omni camera: not with --camera perspective")
        if not 1 <= self.samples <= 1_000_000:
            raise ScenarioError("samples", f"must be in 1..1000000, got {self.samples}")
        for name, hi in (("max_translation", 10.0), ("max_rotation", np.pi)):
            v = getattr(self, name)
            if not (np.isfinite(v) and 0 < v <= hi):
                raise ScenarioError(name.replace("_", "-"), f"must be in (0, {hi:g}], got {v}")
        for c in self.cameras:
            if c not in CAMERAS:
                raise ScenarioError("camera", f"must be omni, perspective or both, got {c!r}")
        for m in self.modes:
            if m not in INTERACTION_MODES:
                raise ScenarioError("mode", f"must be one of {', '.join(INTERACTION_MODES)} or all, got {m!r}")
        if not 1 <= self.bins <= 50:
            raise ScenarioError("bins", f"must be in 1..50, got {self.bins}")
        if self.runs > MAX_RUNS:  # as a sweep's design
            raise ScenarioError("samples", f"the basin has {self.runs} runs, more than {MAX_RUNS}")

    @property
    def runs(self) -> int:
        """Runs of the basin: each sample for every camera (with ``xis``: one per xi, and the
        perspective camera once if asked for) and every mode."""
        cameras = len(self.xis) + ("perspective" in self.cameras) if self.xis else len(self.cameras)
        return self.samples * cameras * len(self.modes)


@dataclass
class BasinResult:
    """Per-sample displacement and, per (camera, mode), the outcome of every sample."""

    config: BasinConfig
    translation: NDArray[np.float64]
    rotation: NDArray[np.float64]
    runs: dict[tuple[str, str], dict[str, np.ndarray]] = field(default_factory=dict)

    def rate_by(self, key: tuple[str, str], axis: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Success rate per displacement bin along ``axis`` ('translation' or 'rotation'):
        (bin centres, rates, counts)."""
        x = self.translation if axis == "translation" else self.rotation
        top = self.config.max_translation if axis == "translation" else self.config.max_rotation
        edges = np.linspace(0.0, top, self.config.bins + 1)
        idx = np.clip(np.digitize(x, edges) - 1, 0, self.config.bins - 1)
        ok = self.runs[key]["success"]
        counts = np.bincount(idx, minlength=self.config.bins)
        hits = np.bincount(idx, weights=ok.astype(float), minlength=self.config.bins)
        with np.errstate(invalid="ignore", divide="ignore"):
            rate = hits / counts
        return 0.5 * (edges[1:] + edges[:-1]), rate, counts

    def grid(self, key: tuple[str, str]) -> np.ndarray:
        """Success rate on the (translation bin, rotation bin) grid; NaN for empty cells."""
        b = self.config.bins
        ti = np.clip((self.translation / self.config.max_translation * b).astype(int), 0, b - 1)
        ri = np.clip((self.rotation / self.config.max_rotation * b).astype(int), 0, b - 1)
        ok = self.runs[key]["success"].astype(float)
        counts = np.zeros((b, b))
        hits = np.zeros((b, b))
        np.add.at(counts, (ti, ri), 1.0)
        np.add.at(hits, (ti, ri), ok)
        with np.errstate(invalid="ignore", divide="ignore"):
            return hits / counts

    def summary(self) -> dict[str, float]:
        return {f"{c} / {m}": float(r["success"].mean()) for (c, m), r in self.runs.items()}


def run_basin(
    scenario: Scenario,
    config: BasinConfig,
    progress: Callable[[int, int], None] | None = None,
    executor: Any = None,
    chunk: int = 0,
) -> BasinResult:
    """Sample ``config.samples`` starts around the desired pose and run every camera and mode, on
    the sweep engine (:func:`~paraservo_viz.studies.sweep.run_sweep`; ``executor`` default: this
    process): start i is drawn from its own stream (sweep seed ``config.seed``, index i), so the
    result does not depend on the executor or the chunk size (``chunk`` 0: balanced over the
    executor's workers, :func:`~paraservo_viz.studies.chunk_store.auto_chunk`)."""
    if config.xis:
        return _run_basin_xis(scenario, config, progress, executor, chunk)
    design = SweepDesign(
        samples=config.samples,
        max_translation=config.max_translation,
        max_rotation=config.max_rotation,
        cameras=config.cameras,
        modes=config.modes,
        fovs=(config.fov_deg,),
        seeds=(config.seed,),
        steps=config.steps,
        chunk=chunk,
        translation_tol=config.translation_tol,
        rotation_tol=config.rotation_tol,
    )
    show = None if progress is None else (lambda done, total, before: progress(done, total))
    result = basin_from_sweep(run_sweep(scenario, design, executor, None, show), config.bins)
    result.config = config
    return result


def xi_camera_name(xi: float) -> str:
    """The camera key of ``basin --xi`` runs: ``unified xi=0.8``."""
    return f"unified xi={xi:g}"


def _run_basin_xis(
    scenario: Scenario, config: BasinConfig, progress: Callable[[int, int], None] | None, executor: Any, chunk: int
) -> BasinResult:
    """:func:`run_basin` with the omni camera replaced by ``UnifiedCamera(xi)`` for each of ``config.xis``
    (the same starts for every xi; the perspective camera, if asked for, once)."""
    runs = [
        (scenario.replace(camera=unified_like(scenario.camera, xi)), ("omni",), xi_camera_name(xi)) for xi in config.xis
    ]
    if "perspective" in config.cameras:
        runs.append((scenario, ("perspective",), "perspective"))
    total = len(runs) * len(config.modes) * config.samples
    result: BasinResult | None = None
    for j, (sc, cameras, name) in enumerate(runs):
        done = j * len(config.modes) * config.samples
        show = None if progress is None else (lambda k, _n, done=done: progress(done + k, total))
        part = run_basin(sc, dataclasses.replace(config, cameras=cameras, xis=()), show, executor, chunk)
        if result is None:
            result = BasinResult(config, part.translation, part.rotation)
        result.runs.update({(name, mode): r for (_, mode), r in part.runs.items()})
    assert result is not None
    return result


def basin_from_sweep(sweep: SweepResult, bins: int = 6) -> BasinResult:
    """The runs of a sweep as a :class:`BasinResult` (its tables and figures): one entry per grid point, keyed
    (camera, mode and the other values that vary); every point has the same starts. Only for
    random magnitudes (no ``translations`` / ``rotations`` lists)."""
    d = sweep.design
    if d.translations or d.rotations:
        raise ParaservoError("basin figures need random displacements (no --translation / --rotation lists)")
    per = len(d.seeds) * d.samples
    cfg = BasinConfig(
        samples=min(per, 1_000_000),
        max_translation=d.max_translation,
        max_rotation=d.max_rotation,
        cameras=tuple(dict.fromkeys(d.cameras)),
        modes=tuple(dict.fromkeys(d.modes)),
        seed=d.seeds[0],
        steps=d.steps,
        translation_tol=d.translation_tol,
        rotation_tol=d.rotation_tol,
        bins=bins,
    )
    t = sweep.table
    res = BasinResult(cfg, t["translation_m"][:per], t["rotation_rad"][:per])
    for i, (p, label) in enumerate(zip(d.points, point_labels(d))):
        rows = slice(i * per, (i + 1) * per)
        res.runs[(p["camera"], label.split(" / ", 1)[1])] = {
            "status": t["status"][rows],
            "steps": t["steps"][rows],
            "error_norm": t["final_error_norm"][rows],
            "translation_error": t["translation_error_m"][rows],
            "rotation_error": t["rotation_error_rad"][rows],
            "success": t["success"][rows],
        }
    return res


SAMPLE_COLUMNS = {
    "camera": "omni or perspective (basin --xi: unified xi=X)",
    "mode": "interaction matrix: current, desired or mean",
    "sample": "index of the initial pose (from 0; the same poses for every camera and mode)",
    "translation_m": "m",
    "rotation_rad": "rad",
    "status": "converged, max steps, lost line, non-finite, flown off, diverging or settled (README: Failure modes)",
    "steps": "iterations (integer)",
    "final_error_norm": "|s - s*| (1/m for omni; rho [1], theta [rad] for perspective)",
    "translation_error_m": "m",
    "rotation_error_rad": "rad",
    "success": "1 if every line stayed usable and the final pose is within the tolerances, else 0",
}
RATE_COLUMNS = {
    "camera": "omni or perspective",
    "mode": "interaction matrix",
    "axis": "translation or rotation: the displacement binned",
    "bin_centre_m": "m (translation rows; empty on rotation rows)",
    "bin_centre_rad": "rad (rotation rows; empty on translation rows)",
    "success_rate": "fraction in [0, 1] (empty: no sample in the bin)",
    "count": "samples in the bin (integer)",
}
SAMPLES_FILE, RATES_FILE, META_FILE = "basin_samples.csv", "basin_rates.csv", "basin.meta.json"
#: The figures' files (:func:`~paraservo_viz.imaging.basin_figures.basin_figure_files`), each in PNG and PDF.
FIGURE_FILES = tuple(f"{name}.{ext}" for name in ("basin_heatmap", "basin_rates") for ext in ("png", "pdf"))
#: Every file ``basin`` writes in its folder (checked before the runs: :func:`~paraservo_viz.outputs.check_entries`).
BASIN_FILES = (SAMPLES_FILE, RATES_FILE, META_FILE, *FIGURE_FILES)


def _write_samples(result: BasinResult, f: IO[str]) -> None:
    w = csv.writer(f, lineterminator="\n")
    w.writerow(list(SAMPLE_COLUMNS))
    for (camera, mode), r in result.runs.items():
        for i in range(len(result.translation)):
            w.writerow(
                [
                    camera,
                    mode,
                    i,
                    repr(float(result.translation[i])),
                    repr(float(result.rotation[i])),
                    STATUS_NAMES[int(r["status"][i])],
                    int(r["steps"][i]),
                    repr(float(r["error_norm"][i])),
                    repr(float(r["translation_error"][i])),
                    repr(float(r["rotation_error"][i])),
                    int(r["success"][i]),
                ]
            )


def _write_rates(result: BasinResult, f: IO[str]) -> None:
    w = csv.writer(f, lineterminator="\n")
    w.writerow(list(RATE_COLUMNS))
    for key in result.runs:
        for axis in ("translation", "rotation"):
            centres, rate, counts = result.rate_by(key, axis)
            for c, r, n in zip(centres, rate, counts):
                centre = repr(float(c))
                m, rad = (centre, "") if axis == "translation" else ("", centre)
                w.writerow([key[0], key[1], axis, m, rad, "" if not np.isfinite(r) else repr(float(r)), int(n)])


def basin_metadata(result: BasinResult, scenario: Scenario | None = None) -> dict[str, Any]:
    """The side-car of the basin files: settings (with units in the key names), scenario, version,
    success rates and the unit of every column."""
    cfg = result.config
    return json_safe(
        {
            "format": "paraservo-viz basin",
            "version": 1,
            "package_version": __version__,
            "config": {
                "samples": cfg.samples,
                "seed": cfg.seed,
                "max_translation_m": cfg.max_translation,
                "max_rotation_rad": cfg.max_rotation,
                "cameras": list(cfg.cameras),
                "xi": list(cfg.xis),
                "modes": list(cfg.modes),
                "fov_deg": cfg.fov_deg,
                "steps": cfg.steps,
                "bins": cfg.bins,
                "translation_tol_m": cfg.translation_tol,
                "rotation_tol_rad": cfg.rotation_tol,
                "noise_px": 0.0,
                "features": "analytic",
            },
            "scenario": scenario.to_dict() if scenario is not None else None,
            "success_rate": result.summary(),
            "units": {SAMPLES_FILE: SAMPLE_COLUMNS, RATES_FILE: RATE_COLUMNS},
        }
    )


def basin_files(result: BasinResult, scenario: Scenario | None = None) -> dict[str, Writer | str]:
    """``{file name: content}`` of the basin's CSV files and side-car (see :func:`write_basin`)."""
    meta = json_text(basin_metadata(result, scenario))
    return {
        META_FILE: meta,
        SAMPLES_FILE: text_writer(lambda f: _write_samples(result, f)),
        RATES_FILE: text_writer(lambda f: _write_rates(result, f)),
    }


def write_basin(result: BasinResult, folder: str | Path, scenario: Scenario | None = None) -> list[Path]:
    """Write the CSV files and their side-car into an existing ``folder``, all or none; their paths."""
    items = [(Path(folder) / name, content) for name, content in basin_files(result, scenario).items()]
    write_files(items)
    return [p for p, _ in items]


def write_csv(result: BasinResult, path: str | Path) -> None:
    """One row per (camera, mode, sample), written atomically (columns: :data:`SAMPLE_COLUMNS`)."""
    write_files([(path, text_writer(lambda f: _write_samples(result, f)))])


def write_rates_csv(result: BasinResult, path: str | Path) -> None:
    """Success rate per displacement bin, written atomically (columns: :data:`RATE_COLUMNS`)."""
    write_files([(path, text_writer(lambda f: _write_rates(result, f)))])
