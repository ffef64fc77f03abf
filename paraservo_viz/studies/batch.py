"""Batched simulator: B scenarios that differ in their initial pose, stepped at once (numpy over
scenarios and lines, no Python loop over scenarios). For convergence-basin maps (issue 6).

Each step runs exactly the arithmetic of :class:`~paraservo_viz.sim.simulator.Simulator` (the shared
:func:`~paraservo_viz.sim.simulator.law_step` and :func:`~paraservo_viz.core.se3.integrate_twist`), so every
scenario's trajectory is bit for bit the single simulator's (``tests/studies/test_batch.py``): the core
evaluates the same written-out formulas on Python floats for one scenario and on arrays for many,
and its matrix products and LAPACK calls are per scenario. Runs are stepped in equal pieces of at
most :data:`CHUNK` scenarios, dropping the ones that stop. A scenario
stops, as :func:`~paraservo_viz.sim.simulator.simulate` would, when |e| falls under the tolerance
(after that step's motion), when a line is lost or degenerate (before moving), when the velocity
is not finite, when the camera has flown off or |e| diverges (the rules of
:class:`~paraservo_viz.sim.monitor.DivergenceWatch`, after the step's motion, run per run by
:class:`~paraservo_viz.sim.monitor.DivergenceArrays`), or, with ``scenario.settle``, when |e| has
settled (:class:`~paraservo_viz.sim.monitor.SettleWatch`, the same sums in the same order). With image
noise (``noise_px > 0``) each run draws from its own generator, ``np.random.default_rng(seeds[b])``
as the single simulator's, through the sensor's noise model batched over scenarios
(:func:`~paraservo_viz.studies.batch_noise.measure_batch`): the same numbers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..core.kernels import FloatArray, hypot3
from ..core.se3 import exp_twist, integrate_twist, inverse, matrix_to_pose, pose_error, pose_to_matrix
from ..errors import ParaservoError, ScenarioError
from ..scenario.scenario import Scenario
from ..sensors import LineSensor, camera_sensor
from ..sim.monitor import DivergenceArrays, SettleArrays, flown_off_limit, settle_window
from ..sim.simulator import Simulator, error_norm, law_step
from ..sim.trajectory import POSE_TOLERANCE_M, POSE_TOLERANCE_RAD, pose_reached
from .batch_noise import measure_batch
from .batch_step import BatchStep

#: Status codes of :class:`BatchResult`.
RUNNING, CONVERGED, MAX_STEPS, LOST, NONFINITE, FLOWN_OFF, SETTLED, DIVERGED = 0, 1, 2, 3, 4, 5, 6, 7
STATUS_NAMES = {
    RUNNING: "running",
    CONVERGED: "converged",
    MAX_STEPS: "max steps",
    LOST: "lost line",
    NONFINITE: "non-finite",
    FLOWN_OFF: "flown off",
    SETTLED: "settled",
    DIVERGED: "diverging",
}


@dataclass(frozen=True)
class BatchResult:
    """Outcome of each of B runs: final cMo vectors (B, 6), steps taken, status code, final |e| and
    pose error (translation [m], rotation [rad]) to the desired pose."""

    final_pose: FloatArray
    steps: NDArray[np.int64]
    status: NDArray[np.int64]
    error_norm: FloatArray
    translation_error: FloatArray
    rotation_error: FloatArray

    def success(
        self, translation_tol: float = POSE_TOLERANCE_M, rotation_tol: float = POSE_TOLERANCE_RAD
    ) -> NDArray[np.bool_]:
        """Runs that kept every line usable all the way and ended within the pose tolerances
        (converged, settled at their noise floor, or still closing in slowly at the step limit)."""
        kept = (self.status == CONVERGED) | (self.status == MAX_STEPS) | (self.status == SETTLED)
        return kept & pose_reached(self.translation_error, self.rotation_error, translation_tol, rotation_tol)


#: Most scenarios stepped together: large enough that numpy's per-call cost (~1 us) is shared by
#: many, small enough that the per-step arrays stay in cache. A batch of B runs is stepped in
#: ``ceil(B / CHUNK)`` equal pieces (the runs are independent: the same bits however they are cut).
#: Steady CPU time per scenario-iteration here (bench/batch.py's runs, load 3-5): 0.34 / 0.28 /
#: 0.27 / 0.25 / 0.25 us in pieces of 1500 / 3000 / 3334 / 5000 / 8000; B = 10000 took 0.29-0.31
#: in the former unequal pieces of 4096 + 4096 + 1808, 0.25-0.26 in 2 x 5000.
CHUNK = 8192
#: Fewer running scenarios than this take the composed path (numpy's per-call cost would dominate
#: the fast step's; the same bits either way). CPU us per step measured here (loaded machine), composed
#: vs fast: B = 1: 172 vs 318, 2: 418 vs 339, 4: 464 vs 350, 8: 544 vs 413, 32: 614 vs 452 (it was 32,
#: which left a 10-run basin on the slower path: 1.69 -> 1.11 s CPU for `basin --samples 10 --camera omni`).
FAST_MIN = 4


def _keep_freed_memory() -> None:
    """Make glibc keep the batch's freed temporaries mapped instead of returning them to the OS.

    Each step allocates and frees a few MB of arrays; with glibc's initial thresholds (128 KiB)
    the freed top of the heap is trimmed and page-faulted back in at the next step (thousands of
    faults per step, ~0.2-0.4 us per scenario-iteration here). Freeing one 16 MiB block, which
    glibc maps with mmap, raises its dynamic mmap/trim thresholds (to 16/32 MiB, for the whole
    process; no effect with other allocators). np.empty does not touch the pages: it costs two system calls.
    """
    block = np.empty(2 << 20)
    del block


def check_batchable(scenario: Scenario) -> None:
    """ScenarioError where the batch cannot run ``scenario`` as the single simulator would: a
    scenario with an arm (the batch moves a free camera; joints, limits and reach are not batched)."""
    if scenario.robot is not None:
        raise ScenarioError(
            "robot",
            "batched runs (basin, sweep) move a free camera: an arm's joints, limits and reach are not "
            "batched; run it with simulate, or remove the scenario's robot key",
        )


def simulate_batch(
    scenario: Scenario,
    initial_poses: FloatArray,
    sensor: LineSensor | None = None,
    steps: int | None = None,
    seeds: NDArray[np.int64] | None = None,
) -> BatchResult:
    """Run ``scenario`` from each of ``initial_poses`` (B, 6) to its desired pose, all at once.

    ``seeds`` (B,): the noise seed of each run (default: the scenario's seed for all); used only
    when ``scenario.noise_px > 0``.
    """
    check_batchable(scenario)
    poses = np.asarray(initial_poses, dtype=float)
    if poses.ndim != 2 or poses.shape[1] != 6 or not np.all(np.isfinite(poses)):
        raise ParaservoError("initial_poses must be a finite (B, 6) array of pose vectors")
    sensor = sensor if sensor is not None else camera_sensor("omni", scenario.camera, feature_set=scenario.feature_set)
    ref = Simulator(scenario.replace(noise_px=0.0), sensor)  # s*, L* and their checks
    B = len(poses)
    if B > 256:
        _keep_freed_memory()
    total = scenario.max_steps if steps is None else steps
    cMo = pose_to_matrix(poses)
    status = np.zeros(B, dtype=np.int64)
    taken = np.zeros(B, dtype=np.int64)
    last_norm = np.full(B, np.nan)
    generators = None
    if scenario.noise_px > 0:
        seeds = np.full(B, scenario.seed) if seeds is None else np.asarray(seeds)
        if seeds.shape != (B,):
            raise ParaservoError(f"seeds must have one seed per initial pose ({B}), got shape {seeds.shape}")
        generators = [np.random.default_rng(int(s)) for s in seeds]
    pieces = -(-B // CHUNK)
    for j in range(pieces):  # equal pieces: no small tail piece, where the per-call cost weighs more
        part = slice(j * B // pieces, (j + 1) * B // pieces)
        gens = None if generators is None else generators[part]
        _run(scenario, sensor, ref, total, cMo[part], status[part], taken[part], last_norm[part], gens)
    status[status == RUNNING] = MAX_STEPS
    te, re = pose_error(cMo, ref.cdMo)
    return BatchResult(matrix_to_pose(cMo), taken, status, last_norm, te, re)


def _run(
    scenario: Scenario,
    sensor: LineSensor,
    ref: Simulator,
    total: int,
    cMo: FloatArray,
    status: NDArray[np.int64],
    taken: NDArray[np.int64],
    last_norm: FloatArray,
    generators: list[np.random.Generator] | None = None,
) -> None:
    """Step the runs of one chunk, in place (views of the batch's arrays), until all have stopped.

    ``index`` maps the running poses to the chunk's runs; rows are dropped only when a run stops,
    so most steps gather nothing. The fast step holds the poses as 12 rows (:class:`BatchStep`),
    the composed path as matrices ``M`` (B, 4, 4); the fast step hands over when fewer than
    :data:`FAST_MIN` runs are left.
    """
    lines, law, dt, tol = scenario.lines, scenario.control, scenario.dt, scenario.stop_tolerance
    index = np.arange(len(cMo))
    far = flown_off_limit(cMo, ref.cdMo)  # per run [m]
    settle = SettleArrays(len(index), settle_window(law, dt)) if scenario.settle else None
    divergence = DivergenceArrays(len(index))
    fast = BatchStep.build(scenario, sensor, ref.fast_path) if generators is None else None
    rows = fast.rows(cMo) if fast is not None and len(index) >= FAST_MIN else None
    M = cMo.copy() if rows is None else None

    def stop(which: NDArray[np.bool_], code: int) -> None:
        """Record the runs ``which`` (a mask of the running ones) as stopped with ``code``, keep the rest."""
        nonlocal index, rows, M
        status[index[which]] = code
        keep = ~which
        if settle is not None:
            settle.keep(keep)
        divergence.keep(keep)
        if rows is None:
            cMo[index[which]] = M[which]
            M = M[keep]
        else:
            cMo[index[which]] = BatchStep.matrices([x[which] for x in rows])
            rows = [x[keep] for x in rows]
        index = index[keep]

    for _ in range(total):
        if not len(index):
            break
        if rows is not None and len(index) < FAST_MIN:  # few runs left: the composed path (same bits)
            M, rows = BatchStep.matrices(rows), None
        if rows is not None:  # the common case, laid out for the batch (the same bits)
            entries, seen = fast.lines(rows)
        else:
            n_c, u_c = lines.in_camera(M)
            ok, _ = sensor.usable(n_c, u_c, lines.segments_in(M))
            seen = ok.all(axis=-1)
        if np.count_nonzero(seen) < len(index):  # lost or degenerate: stop before moving
            stop(~seen, LOST)
            if rows is not None:
                entries = [x[:, seen] for x in entries]
            else:
                n_c, u_c = n_c[seen], u_c[seen]
            if not len(index):
                break
        if rows is not None:
            T, norm = fast.law(entries)  # T (6, B)
            finite = np.isfinite(T).all(axis=0)
        else:
            if generators is None:
                s = sensor.features(n_c, u_c).reshape(len(index), -1)
            else:  # noisy arc points, each run from its own stream
                ends = lines.segments_in(M)
                gens = [generators[i] for i in index]
                s = measure_batch(sensor, n_c, u_c, scenario.noise_px, gens, scenario.points_per_line, ends)
            error, _, out = law_step(sensor, law, n_c, u_c, s, ref.s_star, ref.L_star)
            T, norm = out.T, error_norm(error)
            finite = np.isfinite(T).all(axis=-1)
        if np.count_nonzero(finite) < len(index):  # the step is refused, the run stops
            stop(~finite, NONFINITE)
            T, norm = (T[:, finite], norm[finite]) if rows is not None else (T[finite], norm[finite])
        if rows is not None:
            rows = fast.integrate(rows, T, dt)
        else:
            M = integrate_twist(M, T, dt)
        if len(index) == len(cMo):  # nobody stopped yet: index is arange, no gather needed
            taken += 1
            last_norm[:] = norm
        else:
            taken[index] += 1
            last_norm[index] = norm
        done = norm < tol
        if np.count_nonzero(done):  # converged after this step's motion
            stop(done, CONVERGED)
            norm = norm[~done]
        x, y, z = (rows[k] for k in (3, 7, 11)) if rows is not None else (M[:, k, 3] for k in range(3))
        limit = far if len(index) == len(cMo) else far[index]
        away = ~(hypot3(x, y, z) <= limit)  # as origin_distance, after the motion
        if np.count_nonzero(away):
            stop(away, FLOWN_OFF)
            norm = norm[~away]
        diverged = divergence.update(norm)  # the |e| rules, as simulate's watch
        if np.count_nonzero(diverged):
            stop(diverged, DIVERGED)
            norm = norm[~diverged]
        if settle is not None:  # as simulate's SettleWatch, for the runs still going
            settled = settle.update(norm)
            if np.count_nonzero(settled):
                stop(settled, SETTLED)
    if len(index):
        cMo[index] = M if rows is None else BatchStep.matrices(rows)


def random_initial_poses(
    desired_pose: FloatArray, count: int, max_translation: float, max_rotation: float, rng: np.random.Generator
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Poses displaced from the desired one: the camera moved by a random rigid motion whose
    translation and rotation magnitudes are uniform in [0, max] (uniform random directions).

    Returns the poses (count, 6) and the two magnitudes (count,) [m], [rad].
    """

    def directions() -> FloatArray:
        d = rng.normal(size=(count, 3))
        return d / np.linalg.norm(d, axis=1, keepdims=True)

    t_mag = rng.uniform(0.0, max_translation, count)
    r_mag = rng.uniform(0.0, max_rotation, count)
    r_dir = directions()
    return displaced_poses(desired_pose, directions() * t_mag[:, None], r_dir * r_mag[:, None]), t_mag, r_mag


def displaced_poses(desired_pose: FloatArray, translation: FloatArray, rotation: FloatArray) -> FloatArray:
    """cMo (count, 6) of cameras moved from the desired pose by ``translation`` (count, 3) [m] and
    the rotation vector ``rotation`` (count, 3) [rad], both in the desired camera frame."""
    count = len(translation)
    # cdMc: the current camera in the desired frame; cMo = cdMc^-1 cdMo
    cdMc = np.tile(np.eye(4), (count, 1, 1))
    cdMc[:, :3, :3] = exp_twist(np.concatenate([np.zeros((count, 3)), rotation], axis=1), 1.0)[:, :3, :3]
    cdMc[:, :3, 3] = translation
    return matrix_to_pose(inverse(cdMc) @ pose_to_matrix(desired_pose))
