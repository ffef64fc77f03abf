"""Issue 11: the large omnidirectional image, and the no-GPU hint with its one-click 3D rate.

* "Large image (docked left)" puts the live image in a panel of its own, docked left of the 3D
  view: the <img> the page shows is much wider than the control panel's, keeps updating while
  the servo runs, and the 3D canvas is still on the page, visible between the two panels. The
  image width slider widens it; "Image back into the control panel" restores the small view.
* At a 3D rate above 1 Hz the top of the control panel shows the no-GPU hint; its button sets
  the 3D rate to 1 Hz (the servo's viewer then updates the 3D view once a second) and the hint goes.
"""

from __future__ import annotations

from pages import SCENE_HZ

from paraservo_viz.app.display import IMAGE_LAYOUTS, NO_GPU_SCENE_HZ

_WIDEST_IMAGE = """() => { let best = null;
  for (const i of document.querySelectorAll("img[src^='blob:']")) {
    const r = i.getBoundingClientRect();
    if (r.width > 0 && (!best || r.width > best.w)) best = {w: r.width, h: r.height, x: r.left, src: i.src};
  } return best; }"""
_CANVAS_AT = "([x, y]) => { const e = document.elementFromPoint(x, y); return e ? e.tagName : null; }"


def test_the_large_image_is_larger_keeps_updating_and_keeps_the_3d_view(app, ui):
    small = ui.page.evaluate(_WIDEST_IMAGE)
    assert small and small["w"] < 420  # in the control panel (384 px wide)
    ui.button("Large image (docked left)").click()
    ui.wait(lambda: app.image.layout == IMAGE_LAYOUTS[1], 10, "the large layout")
    large = ui.wait(
        lambda: (b := ui.page.evaluate(_WIDEST_IMAGE)) and b["w"] > 1.4 * small["w"] and b, 15, "a wider image"
    )
    assert large["x"] < 100  # docked at the left edge of the window
    # it keeps updating while the servo runs
    app.session.run()
    srcs = {large["src"]}
    ui.wait(
        lambda: srcs.add(ui.page.evaluate(_WIDEST_IMAGE)["src"]) or len(srcs) >= 5, 15, "new images in the large view"
    )
    app.session.pause()
    # the 3D canvas is still there, between the image panel and the control panel
    canvas = ui.page.locator("canvas").first.bounding_box()
    assert canvas and canvas["width"] > 200
    x = (large["x"] + large["w"] + ui.panel_left()) / 2
    assert ui.page.evaluate(_CANVAS_AT, [x, 400]) == "CANVAS"
    ui.shot("display_large_image")
    # the width slider widens it; the button puts it back
    app.image_width.value = 900.0
    ui.wait(lambda: ui.page.evaluate(_WIDEST_IMAGE)["w"] > large["w"] + 150, 15, "a still wider image")
    ui.button("Image back into the control panel").click()
    ui.wait(lambda: app.image.layout == IMAGE_LAYOUTS[0], 10, "the control-panel layout")
    ui.wait(lambda: ui.page.evaluate(_WIDEST_IMAGE)["w"] < 420, 15, "the small image again")
    app.image_width.value = 640.0


def test_the_no_gpu_hint_lowers_the_3d_rate_in_one_click(app, open_ui):
    app.scene_rate.value = 10.0
    try:
        ui = open_ui("no_gpu_hint")
        hint = ui.button(f"3D view at {NO_GPU_SCENE_HZ:g} Hz (no GPU)")
        hint.wait_for(state="visible")
        assert ui.page.get_by_text("A browser without a GPU draws no image").is_visible()
        ui.shot("display_no_gpu_hint")
        hint.click()
        ui.wait(lambda: app.scene_rate.value == NO_GPU_SCENE_HZ, 10, "the 3D rate at 1 Hz")
        hint.wait_for(state="hidden")
        box = ui.row_inputs("3D view updates [Hz]").first  # the slider's value (in the closed Display folder)
        ui.wait(lambda: float(box.input_value()) == NO_GPU_SCENE_HZ, 10, "the slider at 1 Hz")
    finally:
        app.scene_rate.value = SCENE_HZ
