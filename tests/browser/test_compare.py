"""Issue 6 in the page: the perspective image, the servo-camera switch, the convergence-basin panel.

Everything is driven from the page and checked twice: against the server's state (the session,
the GUI handles) and against what the page really shows (the status markdown's text, the JPEG/PNG
bytes of the GUI images fetched from their blob: URLs inside the page).
"""

from __future__ import annotations

import functools
import os
import re
import time

import numpy as np
import pytest
from held_job import held_basin_job
from pages import gui_image, mean_diff, shown_image

from paraservo_viz.app import basin_panel
from paraservo_viz.sensors import OmniLineSensor
from paraservo_viz.sensors.perspective import PerspectiveLineSensor, image_segment

#: one page for the module's tests (conftest ``ui``): they check the server's answers to its controls
SHARED_PAGE = True

PERSPECTIVE = "perspective image"
BASIN_IMAGE = "success rate vs initial displacement"
LOST_WHY = "lost: its image left the perspective camera's field of view"
BANNER_RGB = np.array([150, 20, 20])  # render_perspective's "LOST: line ..." banner, rows 32..62


@pytest.fixture(autouse=True)
def omni_again(app):
    """The app fixture is shared by this module and ``restore`` keeps a perspective sensor: put the
    servo camera, the fov and the perspective-image checkbox back to the app's defaults (before and
    after each test). Server-side ``.value`` runs the callbacks with client=None, which the app
    ignores for these controls, so the session is set directly too."""

    def back() -> None:
        app.session.pause()
        app.servo_camera.value = "omni"
        app.fov.value = 100.0
        app.session.set_sensor(OmniLineSensor(app.session.scenario.camera))
        app._display_changed(None)  # each page's perspective image follows (a new page has the box off)
        assert not any(p.perspective.visible for p in app.pages.pages())

    back()
    yield
    back()


# ---- page helpers -----------------------------------------------------------------------------


def blob_images(ui) -> int:
    return ui.page.locator("img[src^='blob:']").count()


def banner(img: np.ndarray) -> float:
    """Fraction of the "LOST" banner rows in the banner's colour (white text covers the rest)."""
    rows = img[36:59]
    return float(np.all(np.abs(rows.astype(int) - BANNER_RGB) <= 25, axis=-1).mean())


def page_matches_server(ui, label: str, server_image, tol: float = 1.5) -> np.ndarray:
    """Wait until the page's image ``label`` is the server's ``server_image()`` (JPEG tolerance)."""
    seen = {}

    def same():
        try:
            _, img = shown_image(ui, label)
        except Exception as exc:  # the blob was replaced between reading src and fetching it
            seen["last"] = repr(exc)
            return None
        want = server_image()
        seen["last"] = mean_diff(img, want)
        return (img,) if seen["last"] < tol else None

    try:
        return ui.wait(same, timeout=10, what=f"the page's {label!r} to show the server's image")[0]
    except AssertionError as exc:
        raise AssertionError(f"{exc}; last mean |page - server| = {seen.get('last')}") from None


def lost_lines(app, camera) -> list[int]:
    """Lines (0-based) whose image is outside ``camera``'s frame at the session's current pose."""
    st = app.session.state()
    sc = st.scenario
    n, u = sc.lines.in_camera(st.cMo)
    _, seen = image_segment(camera, n, u, sc.lines.segments_in(st.cMo))
    return [int(i) for i in np.flatnonzero(~seen)]


def set_fov(ui, deg: int) -> None:
    box = ui.row_inputs("perspective fov [deg]").last
    box.fill(str(deg))
    box.press("Enter")
    ui.wait(lambda: ui.app.fov.value == float(deg), what=f"fov {deg} on the server")


# ---- 1. the perspective image -------------------------------------------------------------------
def test_perspective_image_shows_updates_and_marks_lost_lines(app, ui):
    page = ui.page
    assert blob_images(ui) == 1 and not app.pages.of(ui.client_id).perspective.visible  # only the omni image
    page.get_by_label("show perspective image", exact=True).check()
    ui.wait(lambda: app.pages.of(ui.client_id).perspective.visible, what="the perspective image to be made visible")
    gui_image(ui, PERSPECTIVE).wait_for(state="visible")
    assert blob_images(ui) == 2
    assert isinstance(app.session.sensor, OmniLineSensor)  # only shown: the servo camera is still omni
    # The page shows the server's perspective view of the current pose (100 deg: every line in view).
    assert lost_lines(app, app.perspective_camera()) == []
    img = page_matches_server(ui, PERSPECTIVE, lambda: app.render_perspective(app.session.state()))
    assert img.shape == (800, 800, 3)
    assert banner(img) < 0.05, "a LOST banner although every line is in view"
    gui_image(ui, PERSPECTIVE).scroll_into_view_if_needed()
    ui.shot("compare_01_perspective_shown")

    # A narrower field of view (the slider's box): lines 1 and 3 leave it at the paper's start, and
    # the image says so with the red LOST banner. The omni servo is not affected.
    set_fov(ui, 85)
    lost = lost_lines(app, app.perspective_camera())
    assert lost, "at 85 deg some line should be out of the frame here"
    lost_img = page_matches_server(ui, PERSPECTIVE, lambda: app.render_perspective(app.session.state()))
    assert banner(lost_img) > 0.6, f"no LOST banner in the page's image ({banner(lost_img):.0%} of its rows)"
    st = app.session.state()
    assert isinstance(app.session.sensor, OmniLineSensor) and st.message is None and st.k == 0
    gui_image(ui, PERSPECTIVE).scroll_into_view_if_needed()
    ui.shot("compare_02_perspective_lost_lines")

    set_fov(ui, 100)  # back in view: the banner goes away
    back = page_matches_server(ui, PERSPECTIVE, lambda: app.render_perspective(app.session.state()))
    assert banner(back) < 0.05

    # It updates while the servo runs (a new blob: per frame), with the omni image.
    ui.button("Run").click()
    ui.wait(lambda: app.session.state().k > 10, what="the servo to run")
    srcs, omni = set(), set()

    def changing() -> bool:
        srcs.add(gui_image(ui, PERSPECTIVE).get_attribute("src"))
        omni.add(ui.image_src())
        return len(srcs) >= 8 and len(omni) >= 8

    ui.wait(changing, what="8 distinct perspective and omni images")
    gui_image(ui, PERSPECTIVE).scroll_into_view_if_needed()
    ui.shot("compare_03_perspective_running")
    ui.button("Pause").click()
    ui.wait(lambda: not app.session.state().running, what="pause")
    k = app.session.state().k
    ui.wait(lambda: ui.status_step() == k, what=f"the page to show step {k}")
    moved = page_matches_server(ui, PERSPECTIVE, lambda: app.render_perspective(app.session.state()))
    assert mean_diff(moved, img) > 1.5, "the perspective image did not change with the pose"

    page.get_by_label("show perspective image", exact=True).uncheck()
    ui.wait(lambda: not app.pages.of(ui.client_id).perspective.visible, what="the perspective image to be hidden")
    gui_image(ui, PERSPECTIVE).wait_for(state="detached")
    assert blob_images(ui) == 1


# ---- 2. the servo camera ------------------------------------------------------------------------
def test_servo_camera_switch_lost_line_pause_and_back(app, ui):
    omni_star = app.session.state().s_star.copy()
    ui.select("servo camera", "perspective")
    ui.wait(
        lambda: isinstance(app.session.sensor, PerspectiveLineSensor), what="the session's sensor to be perspective"
    )
    sensor = app.session.sensor
    assert sensor.camera.fov_deg == 100.0 and sensor.camera.image_size == app.session.scenario.camera.image_size
    st = app.session.state()
    assert not np.allclose(st.s_star, omni_star)  # (rho, theta) features now
    n_d, u_d = st.scenario.lines.in_camera(st.cdMo)
    np.testing.assert_allclose(st.s_star, sensor.features(n_d, u_d).reshape(st.s_star.shape), atol=1e-12)
    # A perspective servo shows its image although the checkbox is off.
    gui_image(ui, PERSPECTIVE).wait_for(state="visible")
    assert app.pages.of(ui.client_id).perspective.visible and not app.pages.of(ui.client_id).show_perspective.value
    page_matches_server(ui, PERSPECTIVE, lambda: app.render_perspective(app.session.state()))
    # ... and it really servos with it.
    ui.button("Step").click()
    ui.wait(lambda: app.session.state().k == 1, what="one perspective step")
    st = app.session.state()
    assert st.message is None and st.recorded == 1
    np.testing.assert_array_equal(
        app.session.recent("s_star", 1)[0], st.s_star
    )  # recorded against the (rho, theta) target
    ui.wait(lambda: ui.status_step() == 1, what="the page to show step 1")
    gui_image(ui, PERSPECTIVE).scroll_into_view_if_needed()
    ui.shot("compare_04_servo_perspective")

    # The paper's start seen through an 85 deg camera: lines leave the frame (the desired image
    # is still inside it, so the switch is accepted). The run pauses itself, with the reason.
    set_fov(ui, 85)
    ui.wait(lambda: app.session.sensor.camera.fov_deg == 85.0, what="the session's camera at 85 deg")
    lost = lost_lines(app, app.session.sensor.camera)
    assert lost, "no line lost at 85 deg from this pose"
    first = app.session.state().message or ""
    m = re.fullmatch(rf"line (\d+): {re.escape(LOST_WHY)}", first)
    assert m, first
    # it names a lost line (errors count lines from 0, the images label them from 1: either way)
    assert int(m[1]) in lost or int(m[1]) - 1 in lost, (first, lost)
    ui.wait(lambda: first in ui.status_text(), what="the page's status to say the line is lost")
    lost_img = page_matches_server(ui, PERSPECTIVE, lambda: app.render_perspective(app.session.state()))
    assert banner(lost_img) > 0.6
    ui.button("Run").click()
    ui.wait(lambda: app.session.state().message == f"paused: {first}", what="the run to pause itself")
    st = app.session.state()
    assert not st.running and st.k == 1 and st.recorded == 1  # no step taken, the recording kept
    assert f"step 1: paused: {first}" in app.session.trajectory().events
    ui.wait(
        lambda: ui.status_text().startswith("paused") and first in ui.status_text(),
        what="the page to show 'paused' and the reason",
    )
    gui_image(ui, PERSPECTIVE).scroll_into_view_if_needed()
    ui.shot("compare_05_lost_line_paused")

    # Back to omni from the page, then Reset (the 1-step recording asks first): a normal run again.
    ui.select("servo camera", "omni")
    ui.wait(lambda: isinstance(app.session.sensor, OmniLineSensor), what="the session's sensor to be omni")
    np.testing.assert_allclose(app.session.state().s_star, omni_star, atol=1e-12)
    gui_image(ui, PERSPECTIVE).wait_for(state="detached")
    assert not app.pages.of(ui.client_id).perspective.visible
    ui.button("Reset").click()
    ui.page.get_by_role("button", name="Reset and clear the recording", exact=True).click()
    ui.wait(lambda: app.session.state().recorded == 0, what="the reset")
    st = app.session.state()
    assert st.k == 0 and st.message is None
    ui.button("Run").click()
    ui.wait(lambda: app.session.state().k >= 60, what="the omni servo to run 60 steps")
    st = app.session.state()
    assert st.running and st.message is None and st.last.error_norm < app.session.trajectory().error_norm[0]
    ui.wait(
        lambda: ui.status_text().startswith("running") and "lost" not in ui.status_text(),
        what="the page to show the run",
    )
    gui_image(ui, "omnidirectional image").scroll_into_view_if_needed()
    ui.shot("compare_06_back_to_omni_running")


def test_self_pause_is_notified(app, ui):
    """The app announces a run that pauses itself ("Servo paused" + the reason, every browser)."""
    ui.select("servo camera", "perspective")
    ui.wait(lambda: isinstance(app.session.sensor, PerspectiveLineSensor), what="the perspective sensor")
    set_fov(ui, 85)
    ui.wait(lambda: app.session.sensor.camera.fov_deg == 85.0, what="the session's camera at 85 deg")
    ui.button("Run").click()
    ui.wait(lambda: (app.session.state().message or "").startswith("paused: line"), what="the run to pause itself")
    note = ui.notification("Servo paused", LOST_WHY)
    try:
        note.first.wait_for(state="visible", timeout=5_000)
    finally:
        ui.shot("compare_07_self_pause_notification")


def test_refused_fov_is_not_left_in_the_page(app, ui):
    """A fov whose camera cannot see the desired image is refused; the page must then show the fov
    (and camera) the servo really uses, not the refused one."""
    ui.select("servo camera", "perspective")
    ui.wait(lambda: isinstance(app.session.sensor, PerspectiveLineSensor), what="the perspective sensor")
    box = ui.row_inputs("perspective fov [deg]").last
    box.fill("60")
    box.press("Enter")
    ui.notification("Refused", "field of view").first.wait_for(state="visible")
    assert app.session.sensor.camera.fov_deg == 100.0  # the servo kept its camera
    try:
        ui.wait(lambda: box.input_value() == "100", timeout=5, what="the fov box to show the camera in use (100)")
    finally:
        ui.shot("compare_08_refused_fov")


# ---- 3. the convergence-basin panel ---------------------------------------------------------------
def test_basin_map_runs_beside_the_live_servo(app, ui, monkeypatch, tmp_path):
    page = ui.page
    # The job waits in its worker process for the go file (tests/browser/held_job.py): 20 samples
    # take well under a second on a fast machine, and what the app does while a job runs must be
    # checked while it surely runs.
    go = tmp_path / "go"
    monkeypatch.setattr(basin_panel, "basin_job", functools.partial(held_basin_job, str(go)))
    assert not app.basin.busy and not app.basin.image.visible
    ui.expand_folder("Convergence basin", "Run basin map")
    thumb = ui.slider_thumb("samples")
    thumb.focus()
    thumb.press("Home")
    ui.wait(lambda: app.basin.samples.value == 20, what="20 samples")
    assert thumb.get_attribute("aria-valuenow") == "20"
    assert app.basin.cameras.value == "both"
    assert gui_image(ui, BASIN_IMAGE).count() == 0  # no chart before a run

    ui.button("Run").click()
    ui.wait(lambda: app.session.state().k > 10, what="the servo to run")
    ui.button("Run basin map").click()
    ui.wait(lambda: app.basin.busy, what="the basin job to start")
    job = app.basin._future
    ui.wait(
        lambda: "running 20 samples x 2 camera(s) in the background" in page.inner_text("body"),
        what="the page to show the job",
    )

    # A second click while the job runs: "Busy", and no second job.
    ui.button("Run basin map").click()
    ui.notification("Busy", "a basin map is already running").first.wait_for(state="visible")
    assert app.basin._future is job
    ui.shot("compare_09_basin_running")

    # The live servo keeps stepping meanwhile (the job is in another process): while it is held,
    # then while it computes. Its steps/s and the longest pause between observed steps are printed,
    # not asserted (issue 24: a rate under other jobs' load is a figure, not a check; real time is
    # 50 steps/s).
    k_held = app.session.state().k
    ui.wait(lambda: app.session.state().k > k_held + 5, what="the servo to step while the job is held")
    assert app.basin.busy
    go.touch()
    samples = []  # (monotonic time, k) while the job runs

    def done() -> bool:
        samples.append((time.monotonic(), app.session.state().k))
        return not app.basin.busy

    ui.wait(done, timeout=60, what="the basin job to finish")
    (t0, k0), (t1, k1) = samples[0], samples[-1]
    rate = (k1 - k0) / max(t1 - t0, 1e-9)
    step_seen = [t for (t, k), (_, k_next) in zip(samples, samples[1:]) if k_next > k]
    longest = max(np.diff(step_seen), default=0.0)
    print(
        f"\n[basin] job ran {t1 - t0:.1f} s after its go; servo {rate:.1f} steps/s; longest wait between observed steps {longest:.2f} s"
    )
    assert app.session.state().running
    workers = list((app.basin._pool._processes or {}).values())
    assert workers and all(w.pid != os.getpid() for w in workers)  # the job ran in a worker process

    # The chart appears in the page (the server's PNG, pixel for pixel), the status gives the rates.
    chart = gui_image(ui, BASIN_IMAGE)
    chart.wait_for(state="visible")
    assert app.basin.image.visible
    ui.wait(
        lambda: np.array_equal(shown_image(ui, BASIN_IMAGE)[1], app.basin.image.image),
        what="the page's chart to be the server's",
    )
    want = app.basin.status.content
    m = re.fullmatch(r"success rate: omni / current (\d+)%, perspective / current (\d+)%", want)
    assert m, want
    ui.wait(lambda: want in page.inner_text("body"), what=f"the page to show {want!r}")
    assert "in the background" not in page.inner_text("body")
    assert int(m[1]) >= int(m[2]), "omni should not do worse than perspective on the same starts"
    chart.scroll_into_view_if_needed()
    ui.shot("compare_10_basin_done")
    ui.button("Pause").click()
    ui.wait(lambda: not app.session.state().running, what="pause")
