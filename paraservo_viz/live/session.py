"""A live servo session shared by every browser: one simulator, its recording and a real-time loop.

Pure Python + numpy (no viser): the app drives it through this handle, the tests drive it directly.
All public methods are thread-safe (one lock); the loop thread steps the simulator at
``dt / speed`` wall-clock seconds per iteration, catching up in bounded bursts if it falls
behind. Nothing a reader does (rendering, a slow browser) runs under the loop's timing.

A live run ends where :func:`~paraservo_viz.sim.simulator.simulate` stops, by the same
:class:`~paraservo_viz.sim.stop_rules.StopRules` (converged, settled, max steps, diverging,
target unreachable, a degenerate step; a noisy run, or one measured in the image, always has the
settle rule): the servo pauses there, :attr:`SessionState.stop_reason` holds ``simulate``'s
``stop_reason`` (exports carry it) and :attr:`SessionState.message` the pause line; "Run" again
continues, with an event saying so. A desired pose that cannot be servoed to
(:func:`~paraservo_viz.sim.stop_rules.target_problem`) pauses the run whatever set it.
Failures never kill the session; an invalid change raises :class:`ScenarioError` and leaves
the session as it was. The recording survives pause, gain and target changes and is cleared only
by :meth:`ServoSession.reset`.
"""

from __future__ import annotations

import logging
import threading
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..core.unified import model_summary
from ..errors import DegenerateGeometryError, ParaservoError, ScenarioError
from ..imaging import make_sensor, sensor_like
from ..robot import ArmStep
from ..scenario import Scenario
from ..sensors import FeatureUnits, LineSensor
from ..sim import Simulator, Step, Trajectory
from ..sim.monitor import WarningLog, control_warnings, distance_scale
from ..sim.stop_rules import StopRules, degenerate_reason, stop_kind, target_problem
from .pace import PaceMeter
from .recording import DEFAULT_CAPACITY, Recorder

log = logging.getLogger("paraservo_viz.session")

SPEED_RANGE = (0.1, 10.0)
#: at most this many iterations per loop wake-up when catching up (keeps the lock short), and for
#: at most this long [s] (a step that renders and tracks a camera image takes ~20 ms: a burst of
#: 50 held the lock for over a second and the viewer drew nothing meanwhile; at 50 ms the viewer got
#: the lock between bursts of three such steps, 14 images/s reached a page, at 15 ms 29 /s:
#: bench/app_stream.py --features tracked)
MAX_BURST = 50
MAX_BURST_S = 0.015


@dataclass(frozen=True)
class SessionState:
    """What a viewer needs to draw one frame (a consistent snapshot)."""

    scenario: Scenario
    k: int
    t: float
    running: bool
    speed: float
    cMo: np.ndarray
    cdMo: np.ndarray
    s_star: np.ndarray
    last: Step | None
    message: str | None
    recorded: int
    revision: int
    warnings: tuple[str, ...] = field(default=())
    #: with an arm: the joints [rad or m] at k and the arm's last step (damping, velocity scale, stops)
    q: np.ndarray | None = None
    arm_step: ArmStep | None = None
    #: why the servo stopped itself, in ``simulate``'s words (``converged: |e| < 1e-09``, ``settled
    #: (...) at step k``, ...), None while it runs or after a command; its kind (``stop_rules.STOP_KINDS``)
    stop_reason: str | None = None
    stop_kind: str | None = None
    #: the run (a load, Reset or Restart starts the next) and how often each kind of warning began in it
    run: int = 0
    warning_counts: tuple[tuple[str, int], ...] = ()
    #: x real time the run has gone at over its last seconds (:class:`~.pace.PaceMeter`); None
    #: when paused or in its first second. Below ``speed`` where a step costs more than dt / speed.
    achieved_speed: float | None = None


class ServoSession:
    """Thread-safe handle on the running servo (see module docstring)."""

    def __init__(self, scenario: Scenario, capacity: int = DEFAULT_CAPACITY, run_ends: bool = True) -> None:
        """``run_ends=False``: the run never ends by itself (no converged, settled or max steps; it
        still pauses on divergence, an unreachable target or a degenerate step)."""
        self._lock = threading.RLock()
        self._run_ends = run_ends
        self._sim = Simulator(scenario, make_sensor(scenario))
        self._recorder = Recorder.for_scenario(scenario, capacity, self._sim.sensor)
        self._running = False
        self._speed = 1.0
        self._message: str | None = None
        self._last: Step | None = None
        self._revision = 0
        self._stop = threading.Event()
        self._wake = threading.Event()
        self._thread: threading.Thread | None = None
        self._stop_reason: str | None = None
        self._run = 0
        self._log = WarningLog()
        self._target_paused = False  # the pause reason is the target's (cleared by a good target)
        self._pace = PaceMeter()
        self._resume = False  # ... which then runs again if it was running
        self._scale = distance_scale(self._sim.cMo, self._sim.cdMo)
        self._rules = self._new_rules()
        self._evaluate_now()

    # ---- loop -----------------------------------------------------------------------------------
    def start_loop(self) -> None:
        """Start the real-time loop thread (idempotent)."""
        if self._thread is None or not self._thread.is_alive():
            self._stop.clear()
            self._thread = threading.Thread(target=self._loop, name="servo-loop", daemon=True)
            self._thread.start()

    def stop_loop(self, timeout: float = 2.0) -> None:
        self._stop.set()
        self._wake.set()
        if self._thread is not None:
            self._thread.join(timeout)

    def _loop(self) -> None:
        next_t = time.perf_counter()
        while not self._stop.is_set():
            with self._lock:
                running, period = self._running, self._sim.scenario.dt / self._speed
                if not running:
                    self._pace.clear()  # a run measures its pace from its start
            if not running:
                self._wake.wait(0.05)
                self._wake.clear()
                next_t = time.perf_counter()
                continue
            now = time.perf_counter()
            if now < next_t:
                time.sleep(min(next_t - now, 0.05))
                continue
            due = min(int((now - next_t) / period) + 1, MAX_BURST)
            cut = False
            try:
                with self._lock:
                    for done in range(1, due + 1):
                        if not self._running:
                            break
                        self._step_locked()
                        if time.perf_counter() - now > MAX_BURST_S:
                            due, cut = done, True  # the rest after a pause that lets the readers in
                            break
                    self._pace.add(time.perf_counter(), self._sim.t)
            except Exception:  # never let the loop die; pause with the reason
                log.exception("servo loop error")
                with self._lock:
                    self._pause_locked("internal error in the servo loop (details in the log)")
            next_t += due * period
            if cut:
                time.sleep(0.002)  # a lock is not fair: without this the loop takes it straight back
            if time.perf_counter() - next_t > 1.0:  # too far behind (slow machine): drop the backlog
                next_t = time.perf_counter()

    # ---- commands -----------------------------------------------------------------------------
    def run(self) -> None:
        """Run (on from a stop: the rules start again there, noted in the events); a target that cannot
        be servoed to pauses it again at once, with the reason."""
        with self._lock:
            self._continue_locked()
            self._message = None
            self._running = True
            self._check_target()
            self._bump()
        self._wake.set()

    def pause(self) -> None:
        with self._lock:
            self._running = self._resume = False
            self._bump()

    def step(self) -> Step | None:
        """Exactly one iteration (pauses the loop first); the last pause's message goes, as with Run
        (a step that pauses again says so anew; a target that cannot be servoed to keeps its)."""
        with self._lock:
            self._running = False
            self._continue_locked()
            if not self._target_paused:
                self._message = None
            return self._step_locked()

    def reset(self) -> None:
        """Back to the scenario's initial pose; clears the recording."""
        with self._lock:
            self._running = False
            self._clear_stop()
            self._sim.reset()
            self._recorder.clear(tracked=self._sim.sensor.feature_source == "tracked")
            self._new_run()
            self._evaluate_now()

    def restart_from_current(self) -> None:
        """Make the current pose (with an arm: the current joints) the new start (time 0, recording
        cleared), keeping the target."""
        with self._lock:
            pose = self._sim.pose
            self._running = False
            self._clear_stop()
            if self._sim.arm is not None:
                self._sim.reset(q=self._sim.q)
            else:
                self._sim.reset(pose=pose)
            self._recorder.clear(tracked=self._sim.sensor.feature_source == "tracked")
            self._new_run()
            self._evaluate_now()

    def set_speed(self, speed: float) -> None:
        lo, hi = SPEED_RANGE
        if not (isinstance(speed, (int, float)) and np.isfinite(speed) and lo <= speed <= hi):
            raise ScenarioError("speed", f"must be in [{lo:g}, {hi:g}], got {speed!r}")
        with self._lock:
            self._speed = float(speed)
            self._pace.clear()
            self._bump()

    def update(self, **changes: Any) -> None:
        """Change scenario fields (gain/control, noise_px, desired_pose, ...) live.

        Validated first: on error nothing changes and :class:`ScenarioError` (or
        :class:`DegenerateGeometryError` for an unusable desired pose) is raised.
        """
        with self._lock:
            old, old_sensor = self._sim.scenario, self._sim.sensor
            new = old.replace(**changes)
            same = (new.feature_source, new.feature_set) == (old.feature_source, old.feature_set)
            if new.feature_source != "analytic" and type(new.camera) is not type(old.camera):
                same = False  # another camera model measured in the image: the imaging layer's sensor for it
            sensor = None if same else sensor_like(old_sensor, new)
            try:
                self._sim.reconfigure(new, sensor)
            except ParaservoError:
                self._sim.reconfigure(old, old_sensor)
                raise
            if Recorder.for_scenario(new, 4).joint_names != self._recorder.joint_names:  # another arm: new columns
                self._recorder = Recorder.for_scenario(new, self._recorder.capacity, self._sim.sensor)
            self._note_changes(old, new)
            self._adopt_features()
            self._evaluate_now()

    def set_sensor(self, sensor: LineSensor) -> None:
        """Servo with another camera (omni / perspective) from the current pose; recording kept."""
        with self._lock:
            self._sim.set_sensor(sensor)
            self._clear_stop()  # a pause reason of the other camera no longer applies
            self._adopt_features()
            self._evaluate_now()

    def adjust_sensor(self, change: Any) -> Any:
        """``change(sensor)`` on the session's sensor under the lock (e.g. a tracked line
        re-initialised by the user), then the features at the current pose measured again; returns
        what ``change`` returned. A stop on a step that could not be taken (kind "lost": a line the
        tracker lost) ends with it: noted in the events, no longer shown (the measurement again
        says whether the features are usable now). A ParaservoError from ``change`` leaves
        everything as it was."""
        with self._lock:
            out = change(self._sim.sensor)
            if self._stop_reason is not None and stop_kind(self._stop_reason) == "lost" and not self._target_paused:
                self._recorder.events.append(f"step {self._sim.k}: the sensor was adjusted after: {self._stop_reason}")
                self._clear_stop()
            self._evaluate_now()
            return out

    @property
    def sensor(self) -> LineSensor:
        with self._lock:
            return self._sim.sensor

    def load_scenario(self, scenario: Scenario) -> None:
        """Replace the whole scenario (an upload or a preset): back to its initial pose, recording cleared.
        The new simulator is built (and so validated) before anything changes."""
        with self._lock:
            new = Simulator(scenario, sensor_like(self._sim.sensor, scenario))
            self._running = False
            self._clear_stop()
            self._sim = new
            self._scale = distance_scale(new.cMo, new.cdMo)
            self._recorder = Recorder.for_scenario(scenario, self._recorder.capacity, new.sensor)
            self._new_run()
            self._evaluate_now()

    # ---- reading ------------------------------------------------------------------------------
    @property
    def scenario(self) -> Scenario:
        with self._lock:
            return self._sim.scenario

    @property
    def running(self) -> bool:
        with self._lock:
            return self._running

    def state(self) -> SessionState:
        with self._lock:
            sim = self._sim
            last = self._last
            warnings = tuple(control_warnings(sim.scenario.control, sim.scenario.dt))
            warnings += last.warnings if last is not None else ()
            if self._recorder.notice:
                warnings = warnings + (self._recorder.notice,)
            return SessionState(
                scenario=sim.scenario,
                k=sim.k,
                t=sim.t,
                running=self._running,
                speed=self._speed,
                cMo=sim.cMo.copy(),
                cdMo=sim.cdMo.copy(),
                s_star=sim.s_star.copy(),
                last=last,
                message=self._message,
                recorded=len(self._recorder),
                revision=self._revision,
                warnings=warnings,
                q=sim.q.copy() if sim.arm is not None else None,
                arm_step=sim.last_arm_step,
                stop_reason=self._stop_reason,
                stop_kind=stop_kind(self._stop_reason) if self._stop_reason else None,
                run=self._run,
                warning_counts=tuple(self._log.counts.items()),
                achieved_speed=self._pace.achieved() if self._running else None,
            )

    def trajectory(self) -> Trajectory:
        """The recording so far (for export)."""
        with self._lock:
            reason = self._stop_reason or self._message or ("running" if self._running else "paused")
            return self._recorder.trajectory(
                self._sim.pose, self._sim.scenario.desired_pose, reason, end_time=self._sim.t
            )

    def recent(self, name: str, last: int) -> np.ndarray:
        """A copy of the last ``last`` recorded values of one column (see :meth:`Recorder.series`)."""
        with self._lock:
            return self._recorder.series(name, last).copy()

    def camera_positions(self, max_points: int | None = None) -> np.ndarray:
        """The recorded camera centres [m] (see :meth:`Recorder.positions`)."""
        with self._lock:
            return self._recorder.positions(max_points)

    def pose_error(self) -> tuple[float, float]:
        with self._lock:
            return self._sim.pose_error()

    @property
    def feature_units(self) -> FeatureUnits:
        """The recording's features: the sensor's, or "mixed" after a change of units with the same k."""
        with self._lock:
            return self._recorder.features

    # ---- internals ----------------------------------------------------------------------------
    def _bump(self) -> None:
        self._revision += 1

    def _note_changes(self, old: Scenario, new: Scenario) -> None:
        """The recording's events say what a live change set and from which step: the target, the
        gain, the feature source, the camera (a drag or a slider's burst: one event, its end)."""
        k, note = self._sim.k, self._recorder.note
        if not np.array_equal(new.desired_pose, old.desired_pose):
            r = new.desired_pose
            note("target", k, f"the desired pose is now t* = ({r[0]:.6g}, {r[1]:.6g}, {r[2]:.6g}) m, "
                 f"theta u* = ({r[3]:.6g}, {r[4]:.6g}, {r[5]:.6g}) rad")  # fmt: skip
        if new.control != old.control:
            c = new.control
            gain = f"lambda = {c.gain:g} 1/s" if isinstance(c.gain, float) else "an adaptive lambda"
            limits = [f"max |{w}| {v:g}" for w, v in (("v", c.max_linear_speed), ("w", c.max_angular_speed)) if v]
            note("law", k, f"the law is now {gain}, L {c.interaction}" + "".join(f", {x}" for x in limits))
        if new.feature_source != old.feature_source:
            note("feature source", k, f"the features are now {new.feature_source}")
        if new.camera is not old.camera and model_summary(new.camera) != model_summary(old.camera):
            note("camera", k, f"the camera is now a {model_summary(new.camera)}")

    def _adopt_features(self) -> None:
        """The recording follows the sensor: kept while its number of features per line stays (new
        units make it "mixed", the change is one of its events); another k per line starts a new
        recording (the columns differ), with that reason as its first event, and ends the stop of
        the recording before (settled, max steps, ...: the rules start again; a target that cannot
        be servoed to stays paused). A tracking sensor adds
        the tracker's columns (good sites, residual) to the rows from here."""
        sensor, k = self._sim.sensor, self._sim.k
        if self._recorder.set_features(sensor.feature_units, k):
            if sensor.feature_source == "tracked":
                self._recorder.track_sites()  # its columns from here (a live switch to tracked)
            return
        old = self._recorder.per_line
        self._recorder = Recorder.for_scenario(self._sim.scenario, self._recorder.capacity, sensor)
        self._recorder.events.append(
            f"step {k}: a new recording: the {sensor.name} sensor gives {sensor.features_per_line} features per "
            f"line, not {old}"
        )
        if not self._target_paused:  # the stop of the recording before is not this one's (Run: no "continued")
            self._clear_stop()

    def _new_rules(self) -> StopRules:
        """``simulate``'s stop rules for the scenario in force; a noisy run, or one measured in the
        image, settles (as ``simulate --settle``): it never reaches the stop tolerance."""
        sc, sim = self._sim.scenario, self._sim
        settle = sc.settle or sc.noise_px > 0 or sc.feature_source != "analytic"
        return StopRules(sc, sim.cMo, sim.cdMo, settle=settle, ends=self._run_ends)

    def _new_run(self) -> None:
        """A load, Reset or Restart: a new run for the warnings."""
        self._run += 1
        self._log = WarningLog()

    def _clear_stop(self) -> None:
        self._message = None
        self._resume = False
        self._stop_reason = None
        self._target_paused = False

    def _continue_locked(self) -> None:
        """On from a stop of the rules: they start again at this step (a converged run goes on
        until |e| has risen above the tolerance and fallen below it again; a settled one without the
        settle rule until the next change)."""
        if self._stop_reason is None or self._target_paused:
            return
        sim = self._sim
        self._recorder.events.append(f"step {sim.k}: Run: continued after {self._stop_reason}")
        settled = stop_kind(self._stop_reason) == "settled"  # on to watch the noise floor: no settle rule
        self._rules.restart(sim.k, sim.cMo, sim.cdMo, self._last_error(), converge=False, settle=not settled)
        self._stop_reason = None

    def _last_error(self) -> float | None:
        return self._last.error_norm if self._last is not None else None

    def _check_target(self) -> None:
        """Pause, with the reason, on a desired pose that cannot be servoed to; a good one clears
        such a pause."""
        sim = self._sim
        why = target_problem(sim.L_star, sim.cdMo, self._scale)
        if why is not None:
            self._resume = self._resume or self._running
            if self._message != f"paused: {why}":
                self._pause_locked(why)
            self._running = False
            self._stop_reason = why
            self._target_paused = True
        elif self._target_paused:  # e.g. a gizmo dragged through a bad pose and on: running again
            resume = self._resume
            self._clear_stop()
            self._running = resume

    def _pause_locked(self, why: str, reason: str | None = None) -> None:
        """Pause with the line ``paused: why``; ``reason``: the stop reason in ``simulate``'s words."""
        self._running = False
        self._message = f"paused: {why}"
        self._stop_reason = reason
        self._recorder.events.append(f"step {self._sim.k}: {self._message}")
        self._bump()

    def _evaluate_now(self) -> None:
        """Refresh the displayed features at the current pose without moving (after any change),
        the random stream untouched (a run then takes the same steps as ``simulate``); the stop
        rules start again from there, and the target is checked."""
        sim = self._sim
        rng = sim.rng.bit_generator.state
        try:
            self._last = sim.evaluate()
        except DegenerateGeometryError as exc:
            self._last = None
            self._message = str(exc)
        sim.rng.bit_generator.state = rng
        self._rules = self._new_rules()
        self._rules.restart(sim.k, sim.cMo, sim.cdMo, self._last_error())
        self._check_target()
        self._bump()

    def _step_locked(self) -> Step | None:
        sim = self._sim
        k = sim.k
        try:
            st = sim.step()
        except DegenerateGeometryError as exc:
            self._pause_locked(str(exc), degenerate_reason(k, exc))
            return None
        self._recorder.append(st, sim.s_star)
        self._last = st
        if st.warnings or self._log.active:
            self._log.update(k, st.warnings)
        reason = self._rules.check(k, st.error_norm, sim)
        if reason is not None:
            self._pause_locked(reason.removesuffix(f" at step {k}"), reason)
        self._bump()
        return st
