"""Batched simulator: B scenarios that differ in their initial pose, stepped at once (numpy over
scenarios and lines, no Python loop over scenarios). For convergence-basin maps (issue 6).

Each step runs exactly the arithmetic of :class:`~paraservo_viz.simulation.Simulator` (the shared
:func:`~paraservo_viz.simulation.law_step` and :func:`~paraservo_viz.se3.integrate_twist`), so every
scenario's trajectory is bit for bit the single simulator's (``tests/test_batch.py``). A scenario
stops, as :func:`~paraservo_viz.simulation.simulate` would, when |e| falls under the tolerance
(after that step's motion), when a line is lost or degenerate (before moving), or when the velocity
is not finite. The batch runs noise-free (analytic features): noise needs one random stream per
scenario, which is what the single simulator is for.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .errors import ParaservoError
from .scenario import Scenario
from .se3 import integrate_twist, matrix_to_pose, pose_error, pose_to_matrix
from .sensors import LineSensor, OmniLineSensor
from .simulation import Simulator, error_norm, law_step, segments_in_camera

FloatArray = NDArray[np.float64]

#: Status codes of :class:`BatchResult`.
RUNNING, CONVERGED, MAX_STEPS, LOST, NONFINITE = 0, 1, 2, 3, 4
STATUS_NAMES = {RUNNING: "running", CONVERGED: "converged", MAX_STEPS: "max steps", LOST: "lost line", NONFINITE: "non-finite"}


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

    def success(self, translation_tol: float = 1e-3, rotation_tol: float = np.radians(0.1)) -> NDArray[np.bool_]:
        """Runs that kept every line usable all the way and ended within the pose tolerances
        (converged, or still closing in slowly at the step limit)."""
        kept = (self.status == CONVERGED) | (self.status == MAX_STEPS)
        return kept & (self.translation_error < translation_tol) & (self.rotation_error < rotation_tol)


def simulate_batch(
    scenario: Scenario,
    initial_poses: FloatArray,
    sensor: LineSensor | None = None,
    steps: int | None = None,
) -> BatchResult:
    """Run ``scenario`` from each of ``initial_poses`` (B, 6) to its desired pose, all at once."""
    poses = np.asarray(initial_poses, dtype=float)
    if poses.ndim != 2 or poses.shape[1] != 6 or not np.all(np.isfinite(poses)):
        raise ParaservoError("initial_poses must be a finite (B, 6) array of pose vectors")
    sensor = sensor if sensor is not None else OmniLineSensor(scenario.camera)
    ref = Simulator(scenario.replace(noise_px=0.0), sensor)  # s*, L* and their checks
    B = len(poses)
    total = scenario.max_steps if steps is None else steps
    cMo = pose_to_matrix(poses)
    status = np.zeros(B, dtype=np.int64)
    taken = np.zeros(B, dtype=np.int64)
    last_norm = np.full(B, np.nan)
    segments = scenario.lines.segments
    lines = scenario.lines
    for _ in range(total):
        act = np.flatnonzero(status == RUNNING)
        if not len(act):
            break
        M = cMo[act]
        n_c, u_c = lines.in_camera(M)
        ok, _ = sensor.usable(n_c, u_c, segments_in_camera(M, segments))
        lost = ~ok.all(axis=-1)
        status[act[lost]] = LOST
        keep = ~lost
        act, M, n_c, u_c = act[keep], M[keep], n_c[keep], u_c[keep]
        s = sensor.features(n_c, u_c).reshape(len(act), -1)
        error, _, out = law_step(sensor, scenario.control, n_c, u_c, s, ref.s_star, ref.L_star)
        finite = np.all(np.isfinite(out.T), axis=-1)
        status[act[~finite]] = NONFINITE
        act, M, T, error = act[finite], M[finite], out.T[finite], error[finite]
        cMo[act] = integrate_twist(M, T, scenario.dt)
        taken[act] += 1
        norm = error_norm(error)
        last_norm[act] = norm
        status[act[norm < scenario.stop_tolerance]] = CONVERGED
    status[status == RUNNING] = MAX_STEPS
    te, re = pose_error(cMo, ref.cdMo)
    return BatchResult(matrix_to_pose(cMo), taken, status, last_norm, te, re)


def random_initial_poses(desired_pose: FloatArray, count: int, max_translation: float, max_rotation: float, rng: np.random.Generator) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Poses displaced from the desired one: the camera moved by a random rigid motion whose
    translation and rotation magnitudes are uniform in [0, max] (uniform random directions).

    Returns the poses (count, 6) and the two magnitudes (count,) [m], [rad].
    """
    from .se3 import exp_twist

    def directions() -> FloatArray:
        d = rng.normal(size=(count, 3))
        return d / np.linalg.norm(d, axis=1, keepdims=True)

    t_mag = rng.uniform(0.0, max_translation, count)
    r_mag = rng.uniform(0.0, max_rotation, count)
    # cdMc: the current camera in the desired frame; cMo = cdMc^-1 cdMo
    cdMc = np.tile(np.eye(4), (count, 1, 1))
    cdMc[:, :3, :3] = exp_twist(np.concatenate([np.zeros((count, 3)), directions() * r_mag[:, None]], axis=1), 1.0)[:, :3, :3]
    cdMc[:, :3, 3] = directions() * t_mag[:, None]
    from .se3 import inverse

    cMo = inverse(cdMc) @ pose_to_matrix(desired_pose)
    return matrix_to_pose(cMo), t_mag, r_mag
