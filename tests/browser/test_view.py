"""What the page shows: connection, the 3D scene (pixels), the live omni image, several browsers."""

from __future__ import annotations

import time

import numpy as np

from paraservo_viz.app.scene import world_pose
from paraservo_viz.imaging.style import line_colors

BACKGROUND = np.array([20, 20, 20])  # viser's dark-theme canvas background


def color_mask(img: np.ndarray, rgb: np.ndarray, tol: int = 10) -> np.ndarray:
    return np.all(np.abs(img.astype(int) - np.asarray(rgb, dtype=int)) <= tol, axis=-1)


def test_page_connects_and_3d_view_renders_lines_and_sensor(app, ui):
    page = ui.page
    assert ui.client_id in app.server.get_clients()
    page.get_by_text("Connected", exact=True).wait_for()
    assert page.evaluate("() => !!window.__viserMutable.canvas.getContext")  # a WebGL canvas exists
    ui.wait(lambda: ui.status_step() == 0, what="the status markdown")

    # 1. The three lines, in their colours (as viser's tone-mapped view shows a colour).
    ui.rendered()
    img = ui.canvas_rgb()
    ui.shot("view_01_default")
    left = int(ui.panel_left())
    scene = img[:, :left]
    colours = line_colors(len(app.session.scenario.lines))
    counts = [int(color_mask(scene, ui.displayed_rgb(c)).sum()) for c in colours]
    # Each line is a 4 px wide, >= 150 px long stroke in the default view. (Before the colour
    # fix in app/scene.py the lines came out pastel and none of these colours was found.)
    assert all(n >= 400 for n in counts), (
        f"pixels per line colour {counts} (expected {[tuple(ui.displayed_rgb(c)) for c in colours]})"
    )
    # ... and nowhere else than on the strokes: the colours are not spread over the view.
    assert sum(counts) < 0.05 * scene.shape[0] * scene.shape[1]

    # 2. The sensor mesh (mirror + camera body) where the camera frame is: look at it from close.
    _, pos = world_pose(app.session.state().cMo)
    pos = np.array(pos)
    cam = app.server.get_clients()[ui.client_id].camera
    cam.look_at = tuple(pos)
    cam.position = tuple(pos + np.array([0.12, -0.15, -0.10]))
    # the camera animates to the new pose: wait until it stops moving
    last: list = []

    def settled() -> bool:
        p = page.evaluate("() => window.__viserMutable.camera.position.toArray()")
        ok = bool(last) and np.allclose(p, last[-1], atol=1e-4) and np.linalg.norm(np.subtract(p, last[0])) > 1e-3
        last.append(p)
        time.sleep(0.1)
        return ok

    ui.wait(settled, timeout=10, what="the camera to settle")
    ui.rendered()
    cx, cy = ui.project("/camera")
    assert 0 < cx < left and 0 < cy < page.viewport_size["height"], (cx, cy)
    with_mesh = ui.canvas_rgb()
    ui.shot("view_02_sensor_close")
    x0, x1, y0, y1 = int(cx) - 150, int(cx) + 150, int(cy) - 120, int(cy) + 200
    box = with_mesh[max(y0, 0) : y1, max(x0, 0) : min(x1, left)]
    non_bg = np.any(np.abs(box.astype(int) - BACKGROUND) > 25, axis=-1)
    assert non_bg.mean() > 0.3, f"only {non_bg.mean():.0%} of the sensor box differs from the background"

    # Hide the mirror and the body (server side): those pixels must change, so they were the mesh.
    app.scene.mirror.visible = False
    app.scene.body.visible = False
    try:
        ui.wait(
            lambda: not page.evaluate("() => window.__viserMutable.nodeRefFromName['/camera/mirror'].visible"),
            what="mirror hidden",
        )
        ui.rendered()
        without = ui.canvas_rgb()
        ui.shot("view_03_sensor_hidden")
    finally:
        app.scene.mirror.visible = True
        app.scene.body.visible = True
    changed = np.any(np.abs(with_mesh.astype(int) - without.astype(int)) > 30, axis=-1)[
        max(y0, 0) : y1, max(x0, 0) : min(x1, left)
    ]
    assert changed.sum() > 5000, f"hiding the sensor mesh changed only {changed.sum()} pixels"


def test_omni_image_streams_while_running(app, ui):
    """The omni image streams to the page while the servo runs (3D view at 1 Hz): the page takes
    20 distinct images one after the other and the server keeps sending. How many per second
    reach it is a figure of ``bench/app_stream.py`` (issue 24: no rates asserted in tests; the
    2 cores are shared by the server, Chromium and other jobs)."""
    ui.button("Run").click()
    ui.wait(lambda: app.session.state().k > 50, what="the servo to run for a second")
    src0 = ui.image_src()
    frames0 = app.frames_sent
    ui.start_counting_images()
    ui.wait(lambda: ui.images_so_far() >= 20, timeout=60, what="20 new images in the page")
    n, dt = ui.counted_images()
    ui.shot("view_04_running")
    print(f"\n[image stream] {n} images in {dt:.1f} s (server sent {app.frames_sent - frames0})")
    assert app.session.state().running
    assert ui.image_src() != src0
    assert n >= 20 and app.frames_sent - frames0 >= n


def test_two_browsers_share_one_simulation(app, open_ui):
    a = open_ui("browser_a")
    b = open_ui("browser_b")
    assert {a.client_id, b.client_id} <= set(app.server.get_clients())
    a.button("Run").click()  # a command from one browser drives the shared simulation
    a.wait(lambda: app.session.state().k > 20, what="the servo to run")
    for u in (a, b):
        u.start_counting_images()
    for u in (a, b):  # both take the stream (how fast: bench/app_stream.py)
        a.wait(lambda u=u: u.images_so_far() >= 10, timeout=60, what=f"10 new images in {u.name}")
    counts = [u.counted_images()[0] for u in (a, b)]
    assert min(counts) >= 10, f"distinct images: {counts}"

    b.button("Pause").click()  # ... and from the other
    a.wait(lambda: not app.session.state().running, what="pause")
    k = app.session.state().k
    for u in (a, b):
        a.wait(lambda u=u: u.status_step() == k, what=f"{u.name} to show step {k}")
    a.shot("view_05_two_browsers_a")
    b.shot("view_06_two_browsers_b")

    a.page.context.close()
    a.wait(lambda: a.client_id not in app.server.get_clients(), what="browser A to disconnect")
    assert b.client_id in app.server.get_clients()
    b.button("Run").click()
    a.wait(lambda: app.session.state().k > k + 25, what="the servo to go on running")
    src = b.image_src()
    a.wait(lambda: b.image_src() != src, what="browser B's image to update")
    a.wait(lambda: (b.status_step() or 0) > k, what="browser B's status to advance")
    b.shot("view_07_one_browser_left")
