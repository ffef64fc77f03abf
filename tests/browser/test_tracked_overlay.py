"""Tracked features in the app (issue 21 item 4): the page shows the camera image with the
tracker's sites (good / rejected) and fitted conics, and a line's tracker is re-initialised from
two points clicked on its image (the 3D view's board)."""

from __future__ import annotations

import numpy as np
from pages import mean_diff, shown_image
from playwright.sync_api import Error as PlaywrightError

from paraservo_viz.app.tracker_panel import BOARD, board_local
from paraservo_viz.imaging.tracker_overlay import FITTED, GOOD, REJECTED

LABEL = "omnidirectional image"


def colour_count(img: np.ndarray, rgb: tuple[int, int, int], tol: int = 40) -> int:
    """Pixels within ``tol`` of ``rgb`` in every channel (JPEG moves colours a little)."""
    return int(np.count_nonzero(np.all(np.abs(img.astype(int) - rgb) <= tol, axis=-1)))


def tracked(app, ui) -> None:
    """Switch the page's "features from" to tracked and wait for a tracked measurement."""
    ui.select("features from", "tracked")
    ui.wait(lambda: app.session.scenario.feature_source == "tracked", what="tracked features on the server")
    pages = app.pages.pages()
    ui.wait(lambda: pages and all(p.key.view == "camera" for p in pages), what="the page's view turned to camera")

    def measured() -> bool:
        last = app.session.state().last
        return last is not None and last.measurement is not None and last.measurement.good_sites is not None

    ui.wait(measured, timeout=30, what="a tracked measurement")


def test_tracked_source_runs_and_the_page_shows_the_overlay(app, ui):
    tracked(app, ui)
    ui.button("Run").click()
    ui.wait(lambda: app.session.state().k >= 10, timeout=60, what="10 tracked steps")
    ui.button("Pause").click()
    ui.wait(lambda: not app.session.state().running, what="paused")
    st = app.session.state()
    assert st.message is None or "lost" not in st.message, st.message
    m = st.last.measurement
    assert m.good_sites is not None and np.all(m.good_sites >= 10), m.good_sites
    expected = app.camera_view.tracked(st)[0]  # what the viewer draws of the paused state
    seen: list[np.ndarray] = []

    def overlay() -> bool:
        try:
            seen.append(shown_image(ui, LABEL)[1])
        except PlaywrightError:  # the image changed while it was read (its blob: URL revoked)
            return False
        return (
            mean_diff(seen[-1], expected) < 3
            and min(colour_count(seen[-1], c, 60) for c in (FITTED, GOOD, REJECTED)) > 30
        )

    ui.wait(overlay, timeout=30, what="the tracked overlay in the page (fitted conics, good and rejected sites)")
    ui.shot("tracked_overlay")
    img = seen[-1]
    # the good sites are drawn where the tracker found them (the page's image is 800 x 800)
    good = np.round(m.pixels[m.mask]).astype(int)
    near = img[good[:, 1], good[:, 0]]
    assert np.mean(np.all(np.abs(near.astype(int) - GOOD) <= 60, axis=-1)) > 0.6
    assert colour_count(img, REJECTED) > 20


def test_two_clicked_points_reinitialise_that_lines_tracker(app, ui):
    tracked(app, ui)
    panel = app.camera_view.tracker
    run = app.session.sensor.run
    calls: list[tuple[int, np.ndarray]] = []
    reinit = run.reinit_line

    def spy(i, points, image):
        calls.append((i, np.array(points)))
        return reinit(i, points, image)

    run.reinit_line = spy
    # two points on line 2's image: its good sites at 1/4 and 3/4 of the arc
    m = app.session.state().last.measurement
    good = m.pixels[1][m.mask[1]]
    targets = good[[len(good) // 4, 3 * len(good) // 4]]
    # line 2 badly off: its normal turned by 3 degrees (its tracker would be lost at the next step)
    t = run.tracker
    R = np.array([[1, 0, 0], [0, np.cos(0.05), -np.sin(0.05)], [0, np.sin(0.05), np.cos(0.05)]])
    t.n[1], t.e1[1] = R @ t.n[1], R @ t.e1[1]
    before = t.n[1].copy()
    ui.select("tracker: line", "line 2")
    ui.wait(lambda: panel.line.value == "line 2", what="line 2 chosen")
    ui.button("Click two points on its image").click()
    ui.wait(lambda: ui.client_id in panel.picks and panel.board.visible, what="the pick board on the server")
    ui.button("Click two points on its image").click()  # pressed again: cancelled
    ui.wait(lambda: ui.client_id not in panel.picks and not panel.board.visible, what="the pick cancelled")
    assert not calls
    ui.button("Click two points on its image").click()
    ui.wait(lambda: ui.client_id in panel.picks and panel.board.visible, what="the pick board again")
    size = (app.session.scenario.camera.image_size[0], app.session.scenario.camera.image_size[1])
    local = board_local(targets, size)

    def on_board() -> list[tuple[float, float]] | None:
        ui.rendered()
        pts = [ui.project(BOARD, tuple(p)) for p in local]
        inside = all(0 < x < ui.page.viewport_size["width"] and 0 < y < ui.page.viewport_size["height"] for x, y in pts)
        return pts if inside and abs(pts[0][0] - pts[1][0]) + abs(pts[0][1] - pts[1][1]) > 50 else None

    pts = ui.wait(on_board, timeout=20, what="the board in the page's view")
    ui.shot("tracker_pick_board")
    shot = ui.canvas_rgb()  # the board reads upright: the good sites' colour is where they are drawn
    for x, y in pts:
        patch = shot[int(y) - 2 : int(y) + 3, int(x) - 2 : int(x) + 3].reshape(-1, 3).astype(int)
        assert np.any((patch[:, 0] > 150) & (patch[:, 1] > 120) & (patch[:, 2] < 110)), patch
    ui.page.mouse.click(*pts[0])
    pick = panel.picks[ui.client_id]
    ui.wait(lambda: len(pick.points) == 1, what="the first point on the server")
    ui.page.mouse.click(*pts[1])
    ui.wait(lambda: calls, timeout=20, what="line 2's tracker re-initialised on the server")
    i, points = calls[0]
    assert i == 1
    assert np.abs(points - targets).max() < 4.0, (points, targets)  # the clicked pixels (page px ~ 0.8 image px)
    ui.wait(lambda: ui.client_id not in panel.picks and not panel.board.visible, what="the board hidden after the pick")
    after = app.session.sensor.run.tracker
    n_true = app.session.scenario.lines.in_camera(app.session.state().cMo)[0][1]
    n_true = n_true / np.linalg.norm(n_true)
    angle = lambda a, b: np.degrees(np.arccos(min(1.0, abs(a @ b) / np.linalg.norm(a) / np.linalg.norm(b))))  # noqa: E731
    assert angle(before, n_true) > 1.5 and angle(after.n[1], n_true) < 0.3, (
        angle(before, n_true),
        angle(after.n[1], n_true),
    )
    assert app.session.state().last.measurement.good_sites[1] >= 50


def test_back_on_analytic_features_the_page_shows_the_view_it_had(app, ui):
    """The app turns a page to the camera view when the features become tracked; back on analytic
    features it turns it back to what it showed (it stayed on the camera view), and a page whose
    user chose the camera view himself keeps it."""
    view = ui.page.get_by_role("combobox", name="image view", exact=True)
    ui.select("features from", "analytic")
    ui.wait(lambda: app.session.scenario.feature_source == "analytic", what="analytic features")
    ui.select("image view", "schematic")
    ui.wait(lambda: all(p.key.view == "schematic" for p in app.pages.pages()), what="the schematic view")
    tracked(app, ui)
    ui.wait(lambda: view.input_value() == "camera", what="the page's dropdown on camera")
    ui.select("features from", "analytic")
    ui.wait(lambda: all(p.key.view == "schematic" for p in app.pages.pages()), what="the page turned back")
    ui.wait(lambda: view.input_value() == "schematic", what="the page's dropdown on schematic")
    ui.select("image view", "camera")  # the user's own choice: kept through tracked and back
    ui.wait(lambda: all(p.key.view == "camera" for p in app.pages.pages()), what="the camera view chosen")
    tracked(app, ui)
    ui.select("features from", "analytic")
    ui.wait(lambda: app.session.scenario.feature_source == "analytic", what="analytic features again")
    app.camera_view.sync()
    ui.rendered()
    assert all(p.key.view == "camera" for p in app.pages.pages())
    assert view.input_value() == "camera"
