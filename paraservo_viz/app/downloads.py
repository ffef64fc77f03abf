"""The app's downloads: the scenario (JSON), the trajectory (each export format, or the CSV with
its units side-car in one zip, as the CLI writes them), the figures (PDF) and the image (PNG).
No viser here beyond the event's client: each handler sends the bytes to the page that asked."""

from __future__ import annotations

import threading
import time
from typing import Any

from ..errors import ParaservoError
from ..export import EXPORT_FORMATS, csv_zip, export_bytes
from ..imaging.draw import encode_png
from ..live.session import ServoSession
from .figures_download import figures_pdf

#: the trajectory download of a CSV with its side-car (units, stop reason, scenario) in one zip
CSV_ZIP = "csv + meta.json (zip)"
#: the choices of the "trajectory format" dropdown
TRAJECTORY_FORMATS = (*EXPORT_FORMATS, CSV_ZIP)


def download_scenario(event: Any, session: ServoSession) -> None:
    sc = session.scenario
    event.client.send_file_download(f"{sc.name}.json", (sc.to_json() + "\n").encode(), save_immediately=True)


def download_trajectory(event: Any, session: ServoSession, fmt: str) -> None:
    tr, sc = session.trajectory(), session.scenario
    if fmt == CSV_ZIP:  # the CSV with its units side-car, as the CLI writes them
        event.client.send_file_download("trajectory.zip", csv_zip(tr, sc), save_immediately=True)
        return
    event.client.send_file_download(f"trajectory.{fmt}", export_bytes(tr, fmt, sc), save_immediately=True)


#: one figures PDF drawn at a time (it takes seconds for a long recording; a second click waits for none)
_FIGURES_BUSY = threading.Lock()


def download_figures(event: Any, session: ServoSession) -> None:
    """The figures PDF of the recording, with a note in the asking page while it is drawn (a
    spinner and the stage: page 1 of 2, page 2 of 2, writing), then "ready" with its size and time."""
    if not _FIGURES_BUSY.acquire(blocking=False):
        raise ParaservoError("figures: a PDF is being drawn already (its note says how far it is)")
    try:
        _send_figures(event.client, session)
    finally:
        _FIGURES_BUSY.release()


def _send_figures(client: Any, session: ServoSession) -> None:
    n = session.state().recorded
    note = None
    if n and client is not None:
        note = client.add_notification(
            "Figures (PDF)", f"drawing the figures of {n} recorded steps...", loading=True,
            with_close_button=False, color="blue",
        )  # fmt: skip
    t0 = time.perf_counter()
    try:
        data = figures_pdf(session, lambda line: setattr(note, "body", line) if note is not None else None)
    except Exception:
        if note is not None:
            note.remove()
        raise
    client.send_file_download("figures.pdf", data, save_immediately=True)
    if note is not None:
        note.title = "Figures (PDF) ready"
        note.body = f"figures.pdf: {len(data) / 1024:.0f} kB, {n} steps, drawn in {time.perf_counter() - t0:.1f} s"
        note.loading, note.with_close_button, note.auto_close_seconds = False, True, 6.0


def download_image(event: Any, image: Any) -> None:
    """``image``: the (H, W, 3) uint8 image shown (the app's render of the present state)."""
    event.client.send_file_download("omni_image.png", encode_png(image), save_immediately=True)
