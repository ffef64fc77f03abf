"""What every browser is told about the run (no viser here: the app passes its notifier):
where the servo stopped itself (converged, settled, max steps, diverging, ...) and each kind of
warning, once per run (a run lasts from a load, Reset or Restart to the next)."""

from __future__ import annotations

from collections.abc import Callable

from ..live.session import SessionState
from ..sim.monitor import warning_kind

#: (title, colour) of the notification of each kind of stop (``stop_rules.STOP_KINDS``)
STOP_NOTICES = {
    "converged": ("Servo converged", "green"),
    "settled": ("Servo settled", "green"),
    "max steps": ("Servo stopped", "yellow"),
}
PAUSED = ("Servo paused", "red")

Notify = Callable[[str, str, str], None]  # (title, body, colour), to every browser


class Announcer:
    """Notifies (``notify(title, body, colour)``) a new pause or stop once, and each kind of warning
    (:func:`~paraservo_viz.sim.monitor.warning_kind`: the same warning with other figures, or of
    another line, is the same kind) once per run."""

    def __init__(self, notify: Notify) -> None:
        self._notify = notify
        self._run: int | None = None
        self._kinds: set[str] = set()
        self._message: str | None = None

    def announce(self, state: SessionState) -> None:
        if state.run != self._run:
            self._run, self._kinds = state.run, set()
        for w in state.warnings:
            kind = warning_kind(w, per_line=False)
            if kind not in self._kinds:
                self._kinds.add(kind)
                self._notify("Warning", w, "yellow")
        if state.message and state.message != self._message:
            title, colour = STOP_NOTICES.get(state.stop_kind or "", PAUSED)
            self._notify(title, state.message, colour)
        self._message = state.message


def markdown_literal(text: str) -> str:
    """``text`` shown as typed inside markdown: ``*``, ``_``, backquotes and brackets escaped (a
    preset named "desired L*" broke the bold around it)."""
    return "".join("\\" + c if c in "\\*_`[]<>#" else c for c in text)


def warning_summary(state: SessionState) -> str | None:
    """The status line's count of this run's step warnings (not the settings' warnings shown
    beside them, e.g. lambda dt): ``step warnings this run: 5 (2 kinds; ...)``."""
    if not state.warning_counts:
        return None
    n = sum(c for _, c in state.warning_counts)
    kinds = len(state.warning_counts)
    return f"step warnings this run: {n} ({kinds} kind{'s' if kinds > 1 else ''}; each notified once)"


def stop_line(state: SessionState) -> str | None:
    """The status line of a stop: which state, the reason as ``simulate`` gives it (``at step k``,
    0-based: the step whose measurement stopped the run), and that Run continues."""
    kind, reason = state.stop_kind, state.stop_reason
    if kind is None or reason is None:
        return None
    text = f"**{kind}**{reason[len(kind) :]}" if reason.startswith(kind) else f"**{kind}**: {reason}"
    if "at step" not in reason and state.last is not None:
        text += f" at step {state.last.k}"
    return f"{text} - the servo paused there; Run continues"
