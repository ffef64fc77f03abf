"""The app's "Download figures (PDF)" button, in a real browser: the PDF of the recording so far."""

from __future__ import annotations

import threading
from pathlib import Path

from paraservo_viz.app.figures_download import figures_pdf

#: one page for the module's tests (conftest ``ui``): they check the server's answers to its controls
SHARED_PAGE = True


def test_download_figures_gives_the_pdf_of_the_recording(app, ui, tmp_path: Path):
    ui.expand_folder("Scenario and export", "Download figures (PDF)")
    ui.button("Download figures (PDF)").click()  # nothing recorded yet: refused with a message
    ui.wait(lambda: app.last_error is not None and "nothing recorded yet" in app.last_error, what="the refusal")
    ui.button("Run").click()
    ui.wait(lambda: app.session.state().k >= 40, what="40 steps")
    ui.button("Pause").click()
    ui.wait(lambda: not app.session.state().running, what="pause")
    with ui.page.expect_download() as dl:
        ui.button("Download figures (PDF)").click()
    assert dl.value.suggested_filename == f"{app.session.scenario.name}_figures.pdf"
    path = tmp_path / "figures.pdf"
    dl.value.save_as(path)
    data = path.read_bytes()
    assert data.startswith(b"%PDF")
    assert data.count(b"/Type /Pages") == 1 and data.count(b"/Type /Page") == 3  # two pages
    assert data == figures_pdf(app.session)  # the paused session's figures, byte for byte


def test_the_page_says_how_far_the_figures_pdf_is_while_it_is_drawn(app, ui, monkeypatch):
    """Issue 20: the PDF of a long recording takes seconds: a note with a spinner says which page
    is being drawn, a second click meanwhile is refused, and the note says "ready" at the end. The
    drawing of page 2 is held (an event, not a sleep) until the page has shown the note."""
    from paraservo_viz.imaging import omni_figure  # figures_download imports it at each download

    shown = threading.Event()
    real = omni_figure.omni_figure

    def held(*args, **kwargs):
        assert shown.wait(60), "the test never saw the note"
        return real(*args, **kwargs)

    monkeypatch.setattr(omni_figure, "omni_figure", held)
    for _ in range(20):
        app.session.step()
    ui.expand_folder("Scenario and export", "Download figures (PDF)")
    try:
        with ui.page.expect_download(timeout=60_000) as dl:
            ui.button("Download figures (PDF)").click()
            note = ui.notification("Figures (PDF)", "page 2 of 2")
            note.wait_for(state="visible")
            assert note.locator("[class*=oader]").count() >= 1  # Mantine's loader: the spinner
            ui.button("Download figures (PDF)").click()  # while it is drawn
            ui.notification("Refused", "being drawn already").wait_for(state="visible")
            shown.set()
    finally:
        shown.set()
    assert dl.value.suggested_filename == f"{app.session.scenario.name}_figures.pdf"
    done = ui.notification("Figures (PDF) ready", f"{app.session.scenario.name}_figures.pdf")
    done.wait_for(state="visible")
    assert "20 steps" in done.inner_text()
    ui.shot("figures_pdf_ready")
