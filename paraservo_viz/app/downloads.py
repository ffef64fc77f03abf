"""The app's downloads: the scenario (JSON), the trajectory (each export format, or the CSV with
its units side-car in one zip, as the CLI writes them), the figures (PDF) and the image (PNG).
No viser here beyond the event's client: each handler sends the bytes to the page that asked."""

from __future__ import annotations

import json
import re
import threading
import time
from pathlib import Path
from typing import Any

from ..errors import ParaservoError, printable
from ..export import EXPORT_FORMATS, csv_zip, export_bytes
from ..imaging.draw import encode_png
from ..live.session import ServoSession
from ..robot import is_robot_name
from ..scenario import Scenario
from .figures_download import figures_pdf

#: the trajectory download of a CSV with its side-car (units, stop reason, scenario) in one zip
CSV_ZIP = "csv + meta.json (zip)"
#: the choices of the "trajectory format" dropdown
TRAJECTORY_FORMATS = (*EXPORT_FORMATS, CSV_ZIP)


#: Longest scenario-name part of a download's file name (characters).
NAME_CHARS = 60


def download_name(scenario_name: str, what: str, ext: str) -> str:
    """A download's file name: the scenario's name (letters, digits, ``.``, ``-``, ``_``; any other
    run of characters one ``_``; at most :data:`NAME_CHARS`; ``scenario`` when nothing is left),
    then ``what`` (``trajectory``, ``image_step12``, ...), e.g. ``paper_trajectory.csv``: runs of
    several scenarios downloaded into one folder keep their names apart."""
    base = re.sub(r"[^\w.-]+", "_", scenario_name).strip("._")[:NAME_CHARS].strip("._") or "scenario"
    return f"{base}_{what}.{ext}" if what else f"{base}.{ext}"


def for_browser(scenario: Scenario) -> tuple[Scenario, str | None]:
    """``scenario`` as a browser may download it: what a browser downloads names no server path, so
    a URDF file (an uploaded one: in the server's temporary folder) is named by its file name only;
    and the one-line note that says how to load it again (None: nothing is named so)."""
    robot = scenario.robot
    if robot is None or is_robot_name(robot.urdf):
        return scenario, None
    name = Path(robot.urdf_path).name
    note = (
        f"the arm's URDF is named by its file name only, {printable(name)}: to load this scenario again, upload "
        f"{printable(name)} in the Robot folder first (the app), or put it beside the scenario file (the command line)"
    )
    return scenario.replace(robot=robot.replace(saved_as=name)), note


def download_scenario(event: Any, session: ServoSession) -> None:
    """The scenario in force as JSON (its URDF file by its name: :func:`for_browser`, which the page
    is told and the file's ``robot._note`` says)."""
    sc, note = for_browser(session.scenario)
    d = sc.to_dict()
    if note is not None:
        d["robot"]["_note"] = note
    data = (json.dumps(d, indent=2) + "\n").encode()
    event.client.send_file_download(download_name(sc.name, "", "json"), data, save_immediately=True)
    if note is not None:
        event.client.add_notification("Scenario downloaded", note, auto_close_seconds=15.0, color="yellow")


def download_trajectory(event: Any, session: ServoSession, fmt: str) -> None:
    tr, sc = session.trajectory(), for_browser(session.scenario)[0]
    if fmt == CSV_ZIP:  # the CSV with its units side-car, as the CLI writes them
        name, data = (
            download_name(sc.name, "trajectory", "zip"),
            csv_zip(tr, sc, download_name(sc.name, "trajectory", "csv")),
        )
    else:
        name, data = download_name(sc.name, "trajectory", fmt), export_bytes(tr, fmt, sc)
    event.client.send_file_download(name, data, save_immediately=True)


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
    name = download_name(session.scenario.name, "figures", "pdf")
    client.send_file_download(name, data, save_immediately=True)
    if note is not None:
        note.title = "Figures (PDF) ready"
        note.body = f"{name}: {len(data) / 1024:.0f} kB, {n} steps, drawn in {time.perf_counter() - t0:.1f} s"
        note.loading, note.with_close_button, note.auto_close_seconds = False, True, 6.0


def download_image(event: Any, image: Any, scenario_name: str, k: int) -> None:
    """``image``: the (H, W, 3) uint8 image shown (the app's render of the present state, step ``k``)."""
    name = download_name(scenario_name, f"image_step{k}", "png")
    event.client.send_file_download(name, encode_png(image), save_immediately=True)
