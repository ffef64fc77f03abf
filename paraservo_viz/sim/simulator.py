"""The simulated robot: a free-flying camera servoed from its line features (ViSP's vpSimulatorCamera),
or the camera carried by a robot arm (eye-in-hand, ViSP's vpSimulatorViper850).

:class:`Simulator` is a handle on one running servo (pose, desired features, random stream);
:func:`simulate` runs a scenario to convergence and returns a :class:`Trajectory`.
Each step k: measure s_k at cMo_k, evaluate T_k = -lambda L^+ (s_k - s*), then move the camera
exactly: ``cMo_{k+1} = exp(T_k dt)^-1 cMo_k``. With an arm (``scenario.robot``) the state is q:
``cMo_k = (wMb bMe(q_k) eMc)^-1`` exactly, ``qdot_k = J_c(q_k)^+ T_k`` (damped least squares,
velocity and position limits: :class:`~paraservo_viz.robot.Arm`), ``q_{k+1} = q_k + qdot_k dt``;
:class:`~paraservo_viz.sim.stop_rules.ReachWatch` stops a run whose target the arm cannot reach.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np

from ..control import ControlLaw, ControlOutput, control_law
from ..core.features import stack_interaction
from ..core.kernels import FloatArray
from ..core.se3 import integrate_entries, integrate_twist, matrix_to_pose, pose_error, pose_to_matrix
from ..errors import DegenerateGeometryError, ParaservoError
from ..robot import ArmStep
from ..scenario.scenario import Scenario
from ..sensors import LineSensor, Measurement, camera_sensor
from .fast_path import OmniFastPath
from .monitor import WarningLog, control_warnings
from .recording import Recorder
from .stop_rules import StopRules, budget_reason, degenerate_reason
from .trajectory import Step, Trajectory

#: cond(L) above this is reported as ill-conditioned (the paper's scenario stays near 15).
COND_WARNING = 1e4


def error_norm(error: FloatArray) -> FloatArray:
    """|s - s*| over the last axis, the squares summed left to right, written out (so that
    :func:`error_norm_scalar` gives the same bits for one scenario as this for a batch)."""
    sq = error * error
    acc = sq[..., 0].copy()
    for k in range(1, sq.shape[-1]):
        acc += sq[..., k]
    return np.sqrt(acc)


def error_norm_scalar(error: list[float]) -> float:
    """:func:`error_norm` of one error vector given as Python floats."""
    acc = error[0] * error[0]
    for x in error[1:]:
        acc = acc + x * x
    return math.sqrt(acc)


def law_step(
    sensor: LineSensor,
    law: ControlLaw,
    n_c: FloatArray,
    u_c: FloatArray,
    s: FloatArray,
    s_star: FloatArray,
    L_star: FloatArray,
) -> tuple[FloatArray, FloatArray, ControlOutput]:
    """The servo task at one pose, batched over leading axes: (error s - s*, stacked L, law output).

    n_c, u_c (B, N, 3); s (B, 2N); s*, L* of the desired pose. The single-scenario
    :class:`Simulator` calls it with B = 1 and the batched simulator with B scenarios, so both
    run the same arithmetic (tests/test_batch.py checks they agree bit for bit).
    """
    L = stack_interaction(sensor.interaction(n_c, u_c))
    error = sensor.error(s, s_star)
    return error, L, control_law(law, error, L, L_star)


class Simulator:
    """A running servo for one scenario and one sensor (default: the scenario's omni camera).

    ``sensor``: a :class:`~paraservo_viz.sensors.LineSensor` whose ``feature_source`` is the
    scenario's (``paraservo_viz.make_sensor(scenario)`` builds it); default: the scenario's omni
    camera with analytic features (image features need the imaging layer's sensor).
    ``use_fast_path`` (default True): evaluate the common case (omni camera, analytic features,
    constant gain, no saturation, a few infinite lines) by
    :class:`~paraservo_viz.sim.fast_path.OmniFastPath` (``fast_path``), ~2x faster and the same
    bits; False always composes the layers (tests compare the two).
    Not thread-safe: the app serialises access with a lock.
    """

    def __init__(self, scenario: Scenario, sensor: LineSensor | None = None, use_fast_path: bool = True) -> None:
        self._scenario = scenario
        sensor = (
            sensor if sensor is not None else camera_sensor("omni", scenario.camera, feature_set=scenario.feature_set)
        )
        self.sensor = _checked_sensor(scenario, sensor)
        self.use_fast_path = use_fast_path
        self.fast_path: OmniFastPath | None = None
        self._fast = None  # the fast path's result of the step being taken
        self.arm = scenario.robot.arm if scenario.robot is not None else None
        #: the arm's last step (velocities, damping, limits), None before the first or without an arm
        self.last_arm_step: ArmStep | None = None
        self.reset()

    @property
    def scenario(self) -> Scenario:
        return self._scenario

    def reset(self, pose: FloatArray | None = None, q: FloatArray | None = None) -> None:
        """Back to the scenario's initial pose (or ``pose``), time 0, random stream reseeded. With an arm
        the start is q0 (or ``q``, checked against the limits); ``pose`` is then refused."""
        sc = self._scenario
        if self.arm is not None:
            if pose is not None:
                raise ParaservoError("the camera is carried by an arm: reset it to joint values q, not to a pose")
            self._set_q(sc.robot.q0 if q is None else self.arm.check_q(q, "q"))  # type: ignore[union-attr]
        else:
            self.cMo = pose_to_matrix(sc.initial_pose if pose is None else pose)
        self.last_arm_step = None
        self.k = 0
        self.t = 0.0
        self.rng = np.random.default_rng(sc.seed)
        self._update_desired()

    def reconfigure(self, scenario: Scenario, sensor: LineSensor | None = None) -> None:
        """Adopt new settings (gain, mode, noise, desired pose...) keeping the current pose and time;
        ``sensor`` replaces the sensor (default: the same one, on the new omni camera if it changed)."""
        if sensor is None:
            sensor = self.sensor
            if scenario.camera is not self._scenario.camera and sensor.name == "omni":
                if type(sensor.camera) is type(scenario.camera):  # type: ignore[attr-defined]
                    sensor = dataclasses.replace(sensor, camera=scenario.camera)
                else:  # the camera model changed
                    sensor = camera_sensor("omni", scenario.camera, feature_set=scenario.feature_set)
        self.sensor = _checked_sensor(scenario, sensor)
        old, self._scenario = self._scenario, scenario
        if scenario.robot is not old.robot:
            self._adopt_arm(scenario)
        self._update_desired()

    def _adopt_arm(self, scenario: Scenario) -> None:
        """A new arm (or none): the joints keep their values if the new arm takes them, else go to its q0."""
        self.arm = scenario.robot.arm if scenario.robot is not None else None
        self.last_arm_step = None
        if self.arm is None:
            return
        q = getattr(self, "q", None)
        try:
            q = self.arm.check_q(q, "q") if q is not None else scenario.robot.q0  # type: ignore[union-attr]
        except ParaservoError:
            q = scenario.robot.q0  # type: ignore[union-attr]
        self._set_q(q)

    def _set_q(self, q: FloatArray) -> None:
        """The arm's joints [rad or m] and what follows from them: cMo = cMw(q) and J_c(q)."""
        self.q = np.array(q, dtype=float)
        self.cMo, self._J = self.arm.camera_state(self.q)  # type: ignore[union-attr]

    def set_sensor(self, sensor: LineSensor) -> None:
        """Servo with another camera model from the current pose (s*, L* recomputed for it).
        Raises DegenerateGeometryError (and keeps the old sensor) if it cannot see the desired image."""
        old = self.sensor
        self.sensor = _checked_sensor(self._scenario, sensor)
        try:
            self._update_desired()
        except DegenerateGeometryError:
            self.sensor = old
            self._update_desired()
            raise

    def _update_desired(self) -> None:
        sc = self._scenario
        cdMo = pose_to_matrix(sc.desired_pose)
        n_d, u_d = sc.lines.in_camera(cdMo[None])
        try:
            self.sensor.check(n_d[0], u_d[0], self.segments_in_camera(cdMo))
        except DegenerateGeometryError as exc:
            raise DegenerateGeometryError(
                f"{exc.why} at the desired pose ({self.sensor.name} camera): no target to servo to", exc.index
            ) from None
        self.cdMo = cdMo
        self.s_star = self.sensor.features(n_d, u_d).reshape(-1)
        self.L_star = stack_interaction(self.sensor.interaction(n_d, u_d))[0]
        self.fast_path = OmniFastPath.build(sc, self.sensor, self.s_star, self.L_star) if self.use_fast_path else None
        self._fast_path_sensor = self.sensor

    def segments_in_camera(self, cMo: FloatArray | None = None) -> FloatArray | None:
        """Segment end points (N, 2, 3) in the camera frame of cMo (default: current), or None."""
        return self._scenario.lines.segments_in(self.cMo if cMo is None else cMo)

    @property
    def pose(self) -> FloatArray:
        """Current cMo as a pose vector (t [m], theta u [rad])."""
        return matrix_to_pose(self.cMo)

    def pose_error(self) -> tuple[float, float]:
        """(translation [m], rotation [rad]) from the current camera to the desired one."""
        dt, dr = pose_error(self.cMo, self.cdMo)
        return float(dt), float(dr)

    def lines_in_camera(self) -> tuple[FloatArray, FloatArray]:
        return self._scenario.lines.in_camera(self.cMo)

    def evaluate(self) -> Step:
        """Measure and evaluate the control law at the current pose, without moving."""
        if self.fast_path is not None and self.sensor is self._fast_path_sensor:
            r = self.fast_path.evaluate(self.cMo)
            if r is not None:
                self._fast = r
                return Step(self.k, self.t, self.cMo, r.s, r.error, r.error_norm, r.control, None, ())
        sc = self._scenario
        cMo = self.cMo[None]
        n_c, u_c = sc.lines.in_camera(cMo)
        ends = self.segments_in_camera()
        warnings = self.sensor.check(n_c[0], u_c[0], ends)
        meas = self._measure(n_c[0], u_c[0], ends)
        s = self.sensor.features(n_c, u_c).reshape(1, -1) if meas is None else meas.s.reshape(1, -1)
        error, _, batch = law_step(self.sensor, sc.control, n_c, u_c, s, self.s_star, self.L_star)
        out = batch.take(0)
        if out.pinv.rank < 6:
            warnings.append(f"rank(L) = {out.pinv.rank} < 6: some camera motions are not controlled")
        elif out.pinv.cond_exceeds(COND_WARNING):
            warnings.append(
                f"cond(L) = {out.pinv.cond:.3g}: L is ill-conditioned, the velocities are sensitive to noise"
            )
        if out.saturation < 1.0:
            warnings.append(f"velocity saturated (scaled by {out.saturation:.3g})")
        e = error[0]
        return Step(self.k, self.t, self.cMo, s[0], e, error_norm_scalar(e.tolist()), out, meas, tuple(warnings))

    def _measure(self, n_c: FloatArray, u_c: FloatArray, ends: FloatArray | None) -> Measurement | None:
        """The scenario's feature source at one pose: None for the noise-free model (s from the
        model itself), else the sensor's :class:`Measurement` (noisy arc points, or the rendered image)."""
        sc = self._scenario
        at_pose = getattr(self.sensor, "measure_at_pose", None)
        if at_pose is not None:  # a sensor that looks at the image of the scene at the pose (tracked features)
            return at_pose(self.cMo, self.k, n_c, u_c, ends)
        if sc.feature_source != "analytic" or sc.noise_px > 0:
            return self.sensor.measure(n_c, u_c, sc.noise_px, self.rng, sc.points_per_line, ends)
        return None

    def step(self) -> Step:
        """One iteration: evaluate at the current pose, then move the camera by exp(T dt) (with an arm:
        q by qdot dt, ``qdot = J_c^+ T`` within the limits; the step gains q, qdot and the arm's warnings)."""
        self._fast = None
        st = self.evaluate()
        fast = self._fast
        if fast is not None and self.arm is None:  # the fast path's floats: T is certified finite
            out = integrate_entries(fast.pose, fast.twist, float(self._scenario.dt))
            self.cMo = np.array(out + (0.0, 0.0, 0.0, 1.0)).reshape(4, 4)  # as integrate_twist
            self.k += 1
            self.t = self.k * self._scenario.dt
            return st
        if not all(map(math.isfinite, st.control.T.tolist())):
            raise DegenerateGeometryError("the control law gave a non-finite velocity; the step was refused")
        if self.arm is not None:
            a = self.arm.servo_step(st.control.T, self.q, self._scenario.dt, self._J)
            st = Step(  # built directly: dataclasses.replace costs ~2 us, a tenth of a step
                st.k,
                st.t,
                st.cMo,
                st.s,
                st.error,
                st.error_norm,
                st.control,
                st.measurement,
                st.warnings + a.warnings,
                self.q,
                a.qdot,
            )
            self.last_arm_step = a
            self._set_q(a.q)
        else:
            self.cMo = integrate_twist(self.cMo[None], st.control.T[None], self._scenario.dt)[0]
        self.k += 1
        self.t = self.k * self._scenario.dt
        return st


def _checked_sensor(scenario: Scenario, sensor: LineSensor) -> LineSensor:
    """``sensor``, refused when it does not measure the scenario's feature source."""
    if sensor.feature_source != scenario.feature_source:
        raise ParaservoError(
            f"features: the scenario measures {scenario.feature_source!r} features but the {sensor.name} sensor "
            f"gives {sensor.feature_source!r} ones: build it with paraservo_viz.make_sensor(scenario)"
        )
    return sensor


def simulate(
    scenario: Scenario,
    steps: int | None = None,
    sensor: LineSensor | None = None,
    progress: Callable[[int, int, float], None] | None = None,
    capacity: int | None = None,
    should_stop: Callable[[], bool] | None = None,
) -> Trajectory:
    """Run the servo from the initial pose until |e| < stop_tolerance or ``steps`` (default
    ``scenario.max_steps``) iterations. The run stops early, with the reason in ``stop_reason``
    (the steps before are kept), on a degenerate configuration, on divergence
    (:class:`~paraservo_viz.sim.monitor.DivergenceWatch`: ``diverging (...) at step k``, |e| or the
    camera running away), with ``scenario.settle`` when |e| has settled
    (:class:`~paraservo_viz.sim.monitor.SettleWatch`: ``settled (...) at step k``), or when
    ``should_stop()`` (asked before each step) is true (``interrupted at step k``).

    The steps are recorded by a :class:`~paraservo_viz.sim.recording.Recorder` of ``capacity``
    rows (default :func:`~paraservo_viz.sim.recording.default_capacity`: 100 000 rows, 368 bytes
    each with 3 lines): a longer run keeps its older half at a reduced rate, so memory is bounded
    for any number of steps; the summary counts every step. Warnings become ``events`` (each kind
    listed a few times, then counted: :class:`~paraservo_viz.sim.monitor.WarningLog`), after those
    of the gain and dt (:func:`~paraservo_viz.sim.monitor.control_warnings`).
    ``progress(k, total, |e|)`` is called every 1% of the run (and at least every 1000 steps).
    """
    sim = Simulator(scenario, sensor)
    total = scenario.max_steps if steps is None else steps
    every = max(1, min(1000, total // 100))
    recorder = Recorder.for_scenario(scenario, capacity, sim.sensor)
    log = WarningLog()
    rules = StopRules(scenario, sim.cMo, sim.cdMo, steps=total)
    stop_reason = budget_reason(total)
    for k in range(total):
        if should_stop is not None and should_stop():
            stop_reason = f"interrupted at step {k}"
            break
        try:
            st = sim.step()
        except DegenerateGeometryError as exc:
            stop_reason = degenerate_reason(k, exc)
            break
        recorder.append(st, sim.s_star)
        if st.warnings or log.active:
            log.update(k, st.warnings)
        if progress is not None and k % every == 0:
            progress(k, total, st.error_norm)
        why = rules.check(k, st.error_norm, sim)
        if why is not None:
            stop_reason = why
            break
    recorder.events = control_warnings(scenario.control, scenario.dt) + log.finish()
    return recorder.trajectory(sim.pose, scenario.desired_pose, stop_reason, end_time=sim.t)
