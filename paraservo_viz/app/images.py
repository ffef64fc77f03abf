"""What the viewer draws from a session state: the omni and perspective images and the status
texts (no viser here: the app pushes them)."""

from __future__ import annotations

import numpy as np

from ..imaging.curves import feature_scale
from ..imaging.omni import format_status, render_scenario
from ..imaging.perspective import render_perspective
from ..imaging.style import RenderStyle
from ..live.pace import BEHIND_FRACTION
from ..live.session import ServoSession, SessionState
from ..sensors import PerspectiveCamera, PerspectiveLineSensor, feature_normals
from .announce import stop_line, warning_summary

#: The status text lists at most this many of a step's warnings (then how many more).
STATUS_WARNINGS = 3
#: Trail of feature points drawn in the image (last steps, decimated).
TRAIL_STEPS = 4000
TRAIL_POINTS = 400


def omni_image(session: ServoSession, state: SessionState, style: RenderStyle) -> np.ndarray:
    """The omnidirectional image of a session state, with every overlay (the trails drawn from the
    normals of the recorded features, whatever the sensor: ``sensors.feature_normals``)."""
    sc = state.scenario
    trails = None
    if state.recorded > 1:
        features = session.feature_units
        s, kind = session.recent("s", TRAIL_STEPS), session.recent("kind", TRAIL_STEPS)
        idx = np.unique(np.linspace(0, len(s) - 1, min(len(s), TRAIL_POINTS)).astype(int))
        if len(s) == len(kind) and s.shape[1] == features.per_line * len(sc.lines):  # else a load is under way
            trails = feature_normals(features, s[idx], feature_scale(sc.camera), kind[idx])
    measurement = state.last.measurement if state.last is not None else None
    return render_scenario(
        sc, state.cMo, normal_trails=trails, measurement=measurement, style=style, status_text=status_line(state)
    )


def perspective_image(session: ServoSession, state: SessionState, fallback: PerspectiveCamera) -> np.ndarray:
    """What a perspective camera at the same pose sees (lost lines marked): the servo camera when
    it is the perspective one, else ``fallback``."""
    sc = state.scenario
    sensor = session.sensor
    cam = sensor.camera if isinstance(sensor, PerspectiveLineSensor) else fallback
    return render_perspective(
        cam,
        sc.lines.in_camera(state.cMo),
        desired=sc.lines.in_camera(state.cdMo),
        segments_c=sc.lines.segments_in(state.cMo),
        desired_segments_c=sc.lines.segments_in(state.cdMo),
        status_text=status_line(state),
    )


def status_line(state: SessionState) -> str:
    """The image's status line: step, |e|, cond(L), t."""
    last = state.last
    if last is None:
        return f"step {state.k}   {state.message or ''}"
    return format_status(state.k, last.error_norm, last.control.pinv.cond, f"t = {state.t:.2f} s", last.k)


def length_text(metres: float) -> str:
    """A distance for the status: mm below 1 m, m above (a diverging run's 3.4e+04 m, not 34232308.78 mm)."""
    if not np.isfinite(metres):
        return f"{metres} m"
    if metres < 1.0:
        return f"{metres * 1000:.2f} mm"
    return f"{metres:.3f} m" if metres < 1e4 else f"{metres:.3g} m"


def status_markdown(state: SessionState, pose_error: tuple[float, float]) -> str:
    """The panel's status text (markdown): run state, |e|, rank, cond, lambda, pose error, warnings."""
    te, re = pose_error
    last = state.last
    run = "running" if state.running else "paused"
    lines = [f"**{run}** (x{state.speed:g}) - step {state.k}, t = {state.t:.2f} s, {state.recorded} recorded"]
    achieved = state.achieved_speed
    if state.running and achieved is not None and achieved < BEHIND_FRACTION * state.speed:
        lines.append(f"behind real time: x{achieved:.2g} of x{state.speed:g} (a step takes longer than dt / speed)")
    if last is not None:  # the last measurement (step k-1, before its motion), the pose now (step k)
        lines.append(
            f"|e| = {last.error_norm:.3e} (step {last.k}), rank(L) = {last.control.pinv.rank}, "
            f"cond(L) = {last.control.pinv.cond:.3g}, lambda = {last.control.gain:.3g}; "
            f"pose error {length_text(te)}, {np.degrees(re):.3f} deg"
        )
    stop = stop_line(state)
    if stop is not None:
        lines.append(stop)
    elif state.message:
        lines.append(f"**{state.message}**")
    shown = state.warnings[:STATUS_WARNINGS]
    lines.extend(f"warning: {w}" for w in shown)
    if len(state.warnings) > len(shown):  # e.g. many lines near the axis: the status stays short
        lines.append(f"... and {len(state.warnings) - len(shown)} more warnings at this step")
    count = warning_summary(state)
    if count is not None:
        lines.append(count)
    return "  \n".join(lines)
