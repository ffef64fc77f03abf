"""The app's "Download figures (PDF)": the same figures as ``plot`` and ``render --style figure``,
from the recording so far (no viser here: the app sends the bytes)."""

from __future__ import annotations

from collections.abc import Callable

from ..errors import ParaservoError
from ..live.session import ServoSession


def figures_pdf(session: ServoSession, progress: Callable[[str], None] = lambda line: None) -> bytes:
    """A two-page PDF: the run figure of the recording (Fig. 4, Fig. 5, |e|, pose error) and the
    omnidirectional image at the current pose with the trail of the run. Refused (one line) when
    nothing is recorded yet. ``progress(line)`` is told each stage as it starts (the page's note).
    matplotlib is imported at the first download, not when the app starts."""
    from ..imaging.figures import RunData, RunInfo, pdf_pages, run_figure
    from ..imaging.omni_figure import omni_figure

    tr = session.trajectory()
    if not len(tr):
        raise ParaservoError("figures: nothing recorded yet (run or step the servo first)")
    state = session.state()
    sc = state.scenario
    progress(f"page 1 of 2: the run figure of {len(tr)} steps...")
    run = run_figure(RunData.from_trajectory(tr), RunInfo.from_scenario(sc, tr.stop_reason, tr.changed))
    last = state.last
    progress("page 2 of 2: the omnidirectional image with the run's trail...")
    image = omni_figure(
        sc, state.cMo, trajectory=tr, measurement=None if last is None else last.measurement, step=state.k
    )
    progress("writing the PDF...")
    return pdf_pages([run, image])
