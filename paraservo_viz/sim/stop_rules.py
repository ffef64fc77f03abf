"""When a run ends: the stop rules of :func:`~paraservo_viz.sim.simulator.simulate`, in one object
(:class:`StopRules`) that the CLI's runs and the app's live session both use, so that a live run
pauses at the step, and with the reason, where ``simulate`` stops.

The rules, asked after each step k (0-based) in this order: converged (|e| < ``stop_tolerance``),
diverging (:class:`~paraservo_viz.sim.monitor.DivergenceWatch`), target unreachable
(:class:`ReachWatch`, with an arm), settled (:class:`~paraservo_viz.sim.monitor.SettleWatch`, when
asked) and the step budget (``max_steps``). A degenerate step (a lost line, a plane through the
axis) ends the run too (:func:`degenerate_reason`).
"""

from __future__ import annotations

import math
from typing import Protocol

from ..control.pinv import pseudo_inverse
from ..core.kernels import FloatArray
from ..robot import Arm, ArmStep
from ..scenario.scenario import Scenario
from .monitor import DivergenceWatch, SettleWatch, distance_scale, origin_distance, runaway_distance, settle_window

#: An arm held (a joint stopped at a limit, or damped) for this many consecutive steps...
REACH_STEPS = 100
#: ... while |e| fell by less than this fraction over them: the target is unreachable.
REACH_PROGRESS = 0.01

#: What :func:`stop_kind` calls each end of a run.
STOP_KINDS = ("converged", "settled", "max steps", "diverging", "unreachable", "lost", "interrupted")


class ReachWatch:
    """An unreachable target, from the arm's steps (:meth:`update`): at each of ``steps`` consecutive
    steps a joint was stopped at a position limit (or the damping of a singularity was on), and |e|
    fell by less than ``progress`` (relative) over them. A converging servo loses a fraction
    ``1 - exp(-lambda dt steps)`` of |e| over them (86 % with the defaults lambda = 0.5 /s, dt = 0.02 s);
    an arm held at a limit keeps ~all of it."""

    def __init__(self, steps: int = REACH_STEPS, progress: float = REACH_PROGRESS) -> None:
        self.steps, self.progress = steps, progress
        self.reset()

    def reset(self) -> None:
        self._held = 0
        self._start = math.inf

    def update(self, arm_step: ArmStep, error_norm: float, arm: Arm) -> str | None:
        """The reason (``target unreachable: elbow_joint at its upper limit 3.142 ...``) once the rule holds."""
        stopped, damping = arm_step.motion.stopped, arm_step.velocities.damping
        if not stopped and damping <= 0.0:
            self._held = 0
            return None
        if self._held == 0:
            self._start = error_norm
        self._held += 1
        if self._held < self.steps:
            return None
        self._held = 0
        if error_norm < (1.0 - self.progress) * self._start:
            return None
        why = f"|e| = {error_norm:.3g} not decreasing over {self.steps} steps"
        if stopped:
            i = arm.joint_names.index(stopped[0])
            upper = float(arm_step.q[i]) >= float(arm.upper[i])
            side, limit = ("upper", float(arm.upper[i])) if upper else ("lower", float(arm.lower[i]))
            return f"target unreachable: {arm.joint_label(i)} at its {side} limit {limit:.4g} ({why})"
        return (
            f"target unreachable: near a singularity, sigma_min(J_c) = {arm_step.velocities.sigma_min:.3g} "
            f"(damped least squares; {why})"
        )


class _Stepped(Protocol):
    """What the rules read of a simulator after a step."""

    cMo: FloatArray
    arm: Arm | None
    last_arm_step: ArmStep | None


class StopRules:
    """The stop rules of one run of ``scenario`` from cMo towards cdMo (4, 4) (see module docstring).

    ``settle``: apply the settle rule (default: ``scenario.settle``); ``steps``: the step budget
    (default ``scenario.max_steps``); ``ends=False``: only the failure rules (diverging,
    unreachable), for a run watched without end (no converged, settled or max steps).
    :meth:`check` gives ``simulate``'s ``stop_reason`` at the step where it stops; :meth:`restart`
    starts the rules again from a later step (the live session after a change, or a run continued
    after a stop).
    """

    def __init__(
        self,
        scenario: Scenario,
        cMo: FloatArray,
        cdMo: FloatArray,
        settle: bool | None = None,
        steps: int | None = None,
        ends: bool = True,
    ) -> None:
        self.tolerance = scenario.stop_tolerance
        self.steps = scenario.max_steps if steps is None else steps
        self.settle_window = settle_window(scenario.control, scenario.dt)
        self.settle = (scenario.settle if settle is None else settle) and ends
        self.ends = ends
        self.watch = DivergenceWatch(distance_scale=distance_scale(cMo, cdMo))
        self.reach = ReachWatch()
        self._settle = SettleWatch(self.settle_window) if self.settle else None
        self._end = self.steps
        self._armed = True

    def restart(
        self,
        k: int,
        cMo: FloatArray,
        cdMo: FloatArray,
        error_norm: float | None = None,
        converge: bool = True,
        settle: bool = True,
    ) -> None:
        """The rules from step ``k`` on, as for a new run from cMo to cdMo (a budget of ``steps`` more
        steps; ``error_norm``: |e| at k if measured). ``converge=False``: |e| already below the
        tolerance does not stop the run again until it has risen above it (a run continued after
        converging); ``settle=False``: no settle rule until the next restart (a run continued after
        settling, to watch its noise floor)."""
        self.watch.set_distance_scale(distance_scale(cMo, cdMo))
        self.watch.reset(error_norm)
        self.reach.reset()
        self._settle = SettleWatch(self.settle_window) if self.settle and settle else None
        self._end = k + self.steps
        self._armed = converge

    def check(self, k: int, error_norm: float, sim: _Stepped) -> str | None:
        """After step ``k`` (0-based) with |e| = ``error_norm``: the stop reason, or None to go on."""
        if error_norm < self.tolerance:
            if self._armed and self.ends:
                return f"converged: |e| < {self.tolerance:g}"
        else:
            self._armed = True
        why = self.watch.update(error_norm, origin_distance(sim.cMo))
        if why is None and sim.last_arm_step is not None and sim.arm is not None:
            why = self.reach.update(sim.last_arm_step, error_norm, sim.arm)
        if why is None and self._settle is not None:
            why = self._settle.update(error_norm)
        if why is not None:
            return f"{why} at step {k}"
        if k + 1 >= self._end and self.ends:
            return budget_reason(self.steps)
        return None


def budget_reason(steps: int) -> str:
    """The stop reason of a run that used its step budget."""
    return f"reached {steps} steps"


def degenerate_reason(k: int, why: object) -> str:
    """The stop reason of a run whose step ``k`` could not be taken (a DegenerateGeometryError)."""
    return f"stopped at step {k}: {why}"


def stop_kind(reason: str) -> str:
    """Which of :data:`STOP_KINDS` a stop reason is."""
    for prefix, kind in (
        ("converged", "converged"),
        ("settled", "settled"),
        ("reached ", "max steps"),
        ("diverging", "diverging"),
        ("target unreachable", "unreachable"),
        ("interrupted", "interrupted"),
    ):
        if reason.startswith(prefix):
            return kind
    return "lost"


def target_problem(L_star: FloatArray, cdMo: FloatArray, scale: float) -> str | None:
    """Why a desired pose cdMo (4, 4) cannot be servoed to, or None: its interaction matrix L* (2N, 6)
    has rank < 6 (the lines seen from there do not fix the camera's 6 dof; e.g. the paper's target
    moved to z = 999 m: rank 3), or it lies beyond the flown-off distance [m] of a run of ``scale``
    [m] (:func:`~paraservo_viz.sim.monitor.runaway_distance`), where a run is stopped as diverging."""
    pinv = pseudo_inverse(L_star[None])
    rank = int(pinv.rank[0])
    if rank < 6:
        return (
            f"target unreachable: rank(L*) = {rank} < 6 at the desired pose (cond {float(pinv.cond[0]):.3g}): "
            "the lines seen from there do not fix the camera"
        )
    far, limit = origin_distance(cdMo), float(runaway_distance(scale))
    if not far <= limit:
        return f"target unreachable: the desired camera is {far:.3g} m from the world origin, over {limit:.3g} m"
    return None
