"""The app's "Download figures (PDF)" button, in a real browser: the PDF of the recording so far."""

from __future__ import annotations

from pathlib import Path

from paraservo_viz.app.figures_download import figures_pdf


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
    assert dl.value.suggested_filename == "figures.pdf"
    path = tmp_path / "figures.pdf"
    dl.value.save_as(path)
    data = path.read_bytes()
    assert data.startswith(b"%PDF")
    assert data.count(b"/Type /Pages") == 1 and data.count(b"/Type /Page") == 3  # two pages
    assert data == figures_pdf(app.session)  # the paused session's figures, byte for byte
