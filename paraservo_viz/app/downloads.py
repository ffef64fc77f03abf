"""The app's downloads: the scenario (JSON), the trajectory (each export format, or the CSV with
its units side-car in one zip, as the CLI writes them), the figures (PDF) and the image (PNG).
No viser here beyond the event's client: each handler sends the bytes to the page that asked."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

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


def download_figures(event: Any, session: ServoSession, notify: Callable[..., None]) -> None:
    n = session.state().recorded
    if n and event.client is not None:  # a few seconds for a long recording: say it is under way
        notify(event.client, "Figures", f"building the PDF of {n} recorded steps...", color="blue")
    event.client.send_file_download("figures.pdf", figures_pdf(session), save_immediately=True)


def download_image(event: Any, image: Any) -> None:
    """``image``: the (H, W, 3) uint8 image shown (the app's render of the present state)."""
    event.client.send_file_download("omni_image.png", encode_png(image), save_immediately=True)
