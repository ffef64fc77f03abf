"""Issue 11: the large omnidirectional image, and the no-GPU hint with its one-click 3D rate.

* "Large image (docked left)" puts the live image in a panel of its own, docked left of the 3D
  view: the <img> the page shows is much wider than the control panel's, keeps updating while
  the servo runs, and the 3D canvas is still on the page, visible between the two panels. The
  image width slider widens it; "Image back into the control panel" restores the small view.
* At a 3D rate above 1 Hz the top of the control panel shows the no-GPU hint; its button sets
  that page's 3D rate to 1 Hz (the servo's viewer then updates its 3D view once a second) and the
  hint goes.
"""

from __future__ import annotations

import math
import time

import viser
from pages import SCENE_HZ, mean_diff, page_url, send_raw, shown_image, type_number

from paraservo_viz.app.display import CONTROL_WIDTH, IMAGE_LAYOUTS, NO_GPU_SCENE_HZ
from paraservo_viz.app.page_display import DEFAULT_KEY

_WIDEST_IMAGE = """() => { let best = null;
  for (const i of document.querySelectorAll("img[src^='blob:']")) {
    const r = i.getBoundingClientRect();
    if (r.width > 0 && (!best || r.width > best.w)) best = {w: r.width, h: r.height, x: r.left, src: i.src};
  } return best; }"""


def wait_widest(ui, test, what: str) -> dict:
    """Wait (15 s) until the page's widest shown image (``_WIDEST_IMAGE``: w, h, x, src) passes
    ``test``; it is returned. While a layout change re-places the image there may be none (null):
    then the wait goes on."""
    return ui.wait(lambda: (r := ui.page.evaluate(_WIDEST_IMAGE)) and test(r) and r, 15, what)


_CANVAS_AT = "([x, y]) => { const e = document.elementFromPoint(x, y); return e ? e.tagName : null; }"


def test_the_large_image_is_larger_keeps_updating_and_keeps_the_3d_view(app, ui):
    mine = app.pages.of(ui.client_id)
    small = wait_widest(ui, lambda r: r["w"] < 420, "the image in the control panel (384 px wide)")
    ui.button("Large image (docked left)").click()
    ui.wait(lambda: mine.image.layout == IMAGE_LAYOUTS[1], 10, "the large layout")
    large = wait_widest(ui, lambda r: r["w"] > 1.4 * small["w"], "a wider image")
    assert large["x"] < 100  # docked at the left edge of the window
    # it keeps updating while the servo runs
    app.session.run()
    srcs = {large["src"]}
    wait_widest(ui, lambda r: srcs.add(r["src"]) or len(srcs) >= 5, "new images in the large view")
    app.session.pause()
    # the 3D canvas is still there, between the image panel and the control panel
    canvas = ui.page.locator("canvas").first.bounding_box()
    assert canvas and canvas["width"] > 200
    x = (large["x"] + large["w"] + ui.panel_left()) / 2
    assert ui.page.evaluate(_CANVAS_AT, [x, 400]) == "CANVAS"
    ui.shot("display_large_image")
    # the width slider widens it; the button puts it back
    mine.image_width.value = 900.0
    wait_widest(ui, lambda r: r["w"] > large["w"] + 150, "a still wider image")
    ui.button("Image back into the control panel").click()
    ui.wait(lambda: mine.image.layout == IMAGE_LAYOUTS[0], 10, "the control-panel layout")
    wait_widest(ui, lambda r: r["w"] < 420, "the small image again")


def test_the_no_gpu_hint_lowers_the_3d_rate_in_one_click(app, ui):
    """Each page's own hint and rate (issue 20): its click sets that page's 3D rate to 1 Hz."""
    mine = app.pages.of(ui.client_id)
    hint = ui.button(f"3D view at {NO_GPU_SCENE_HZ:g} Hz (no GPU)")
    assert mine.scene_rate.value == SCENE_HZ and not hint.is_visible()  # a new page: --scene-hz (1 Hz here)
    mine.scene_rate.value = 10.0
    hint.wait_for(state="visible")
    assert ui.page.get_by_text("A browser without a GPU draws no image").is_visible()
    ui.shot("display_no_gpu_hint")
    hint.click()
    ui.wait(lambda: mine.scene_rate.value == NO_GPU_SCENE_HZ, 10, "the 3D rate at 1 Hz")
    hint.wait_for(state="hidden")
    box = ui.row_inputs("3D view updates [Hz]").first  # the slider's value (in the closed Display folder)
    ui.wait(lambda: float(box.input_value()) == NO_GPU_SCENE_HZ, 10, "the slider at 1 Hz")


_PANEL_WIDTH = """() => { const e = [...document.querySelectorAll('*')].find(n => n.textContent === 'Connected');
  let n = e; while (n && n.getBoundingClientRect().width < 250) n = n.parentElement;
  return n ? n.getBoundingClientRect().width : null; }"""


def _gain_box(ui):
    return ui.row_inputs("gain lambda [1/s]").first


def test_display_settings_are_per_browser_and_the_servo_is_shared(app, open_ui):
    """Issue 20: a display choice made in one page (layout, panel width, image view, overlays)
    leaves another page as it was; the servo and its controls are the same in both."""
    a, b = open_ui("display_a"), open_ui("display_b")
    pa, pb = app.pages.of(a.client_id), app.pages.of(b.client_id)
    assert pa is not None and pb is not None and pa is not pb
    width_b = b.page.evaluate(_PANEL_WIDTH)
    small_b = wait_widest(b, lambda r: True, "page B's image")
    # page A: the large image, a wider control panel, the camera view, no grid
    a.button("Large image (docked left)").click()
    a.wait(lambda: pa.image.layout == IMAGE_LAYOUTS[1], 10, "page A's large layout")
    wait_widest(a, lambda r: r["w"] > 1.4 * small_b["w"], "page A's large image")
    if not a.page.get_by_text("control panel width [px]", exact=True).is_visible():
        a.page.get_by_text("Display", exact=True).click()
    a.page.get_by_text("control panel width [px]", exact=True).wait_for(state="visible")
    a.select("image view", "camera")
    a.wait(lambda: pa.key.view == "camera", 10, "page A's camera view")
    type_number(a, "control panel width [px]", "600")
    a.wait(lambda: pa.control_width.value == 600.0, 10, "page A's control width")
    a.wait(lambda: (w := a.page.evaluate(_PANEL_WIDTH)) and w > width_b + 150, 15, "page A's wider panel")
    a.page.get_by_label("elevation grid", exact=True).uncheck()
    a.wait(lambda: not pa.key.grid, 10, "page A's grid off")
    a.shot("display_per_browser_a")
    # page B as it was: small image in the panel, same width, schematic with the grid
    assert pb.image.layout == IMAGE_LAYOUTS[0] and pb.key == DEFAULT_KEY and pb.control_width.value == CONTROL_WIDTH
    assert b.page.evaluate(_WIDEST_IMAGE)["w"] < 420
    assert abs(b.page.evaluate(_PANEL_WIDTH) - width_b) < 2
    assert b.page.get_by_role("combobox", name="image view", exact=True).input_value() == "schematic"
    b.shot("display_per_browser_b")
    # B shows the schematic image with its grid (the default), A got the camera image
    schematic = app.render(app.session.state())
    b.wait(lambda: mean_diff(shown_image(b, "omnidirectional image")[1], schematic) < 3, 15, "B's schematic image")
    # (the viewer draws A's new choices at its next pass: the camera renderer's first image takes a
    # while on a loaded machine, so waited for, not read at once)
    a.wait(lambda: mean_diff(pa.image.image, schematic) > 10, 30, "A's camera image, not the schematic one")
    # the servo is shared: a run started in A steps in B's status; a gain typed in B shows in A
    a.button("Run").click()
    b.wait(lambda: (b.status_step() or 0) >= 20, 30, "page B to show the steps of A's run")
    a.button("Pause").click()
    a.wait(lambda: not app.session.state().running, 10, "the pause")
    type_number(b, "gain lambda [1/s]", "0.8")
    a.wait(lambda: float(_gain_box(a).input_value()) == 0.8, 15, "page A to show B's gain")
    assert float(app.session.scenario.control.gain) == 0.8


def _holds(handle, value) -> bool:
    """Whether the widget itself can hold ``value`` (the oracle, not the app's declarations)."""
    if isinstance(handle, viser.GuiButtonHandle):
        return value is True
    if isinstance(handle, viser.GuiCheckboxHandle):
        return isinstance(value, bool)
    if isinstance(handle, viser.GuiDropdownHandle):
        return value in handle.options
    num = isinstance(value, (int, float)) and not isinstance(value, bool)
    return num and math.isfinite(value) and handle.min <= value <= handle.max


def test_per_browser_controls_are_checked_on_the_server(app, ui):
    """A page's own display controls are checked like the shared ones: a raw value the widget
    cannot hold changes nothing (the handle, the page's image choices), and the page is told."""
    mine = app.pages.of(ui.client_id)
    key, layout = mine.key, mine.image.layout
    checked = 0
    for handle in mine.handles():
        for value in (math.nan, "abc", 1e308, -5, "../../etc/passwd", [1, 2, 3], None, "large"):
            if _holds(handle, value):
                continue
            shown = handle.value
            send_raw(app, ui.client_id, handle, value)
            assert handle.value == shown, (handle.label, value)
            checked += 1
    assert checked >= 50
    assert mine.key == key and mine.image.layout == layout
    ui.notification("Refused").first.wait_for(state="visible")


_FIRST_IMAGE = """() => { window.__firstImg = null;
  new MutationObserver(() => { if (window.__firstImg) return;
    const i = document.querySelector("img[src^='blob:']");
    if (i) window.__firstImg = {label: (i.parentElement.parentElement.innerText || '').trim(), src: i.src}; })
  .observe(document, {subtree: true, childList: true, attributes: true}); }"""


def test_a_new_tab_shows_the_shared_preview_until_its_own_image_comes(app, ui):
    """Issue 20 (a second tab's first image): a page's own image exists only once it has connected
    (its first camera message, after the replay); until then it shows the shared preview, which
    comes with the replay. The preview is then hidden for that page alone: the first page keeps
    its own image and shows no preview."""
    app.session.step()  # a state the preview shows (paused: it stays)
    ui.wait(lambda: app.pages.preview.image is not None and app.pages.preview._data, 10, "the preview")
    tab = ui.page.context.new_page()  # a second tab of the same browser
    tab.add_init_script("(" + _FIRST_IMAGE + ")()")
    before = set(app.server.get_clients())
    attach = app.pages.attach

    def late_attach(client):  # the page's own display comes late, as on a loaded machine (on an
        time.sleep(2.0)  # idle one it may come before the preview is drawn: then it is the first)
        return attach(client)

    app.pages.attach = late_attach
    try:
        tab.goto(page_url(app))
        first = ui.wait(lambda: tab.evaluate("() => window.__firstImg"), 60, "the tab's first image")
    finally:
        app.pages.attach = attach
    assert first["label"] == "", first  # the preview (no label), not the page's own image
    new = ui.wait(lambda: set(app.server.get_clients()) - before, 60, "the tab's viser client")
    (client_id,) = new
    ui.wait(lambda: app.pages.of(client_id), 30, "the tab's own display")
    own = tab.locator("xpath=//img[starts-with(@src, 'blob:')][normalize-space(../..)='omnidirectional image']")
    own.wait_for(state="visible", timeout=30_000)
    ui.wait(lambda: tab.locator("img[src^='blob:']").count() == 1, 30, "the preview hidden in the tab")
    assert ui.page.locator("img[src^='blob:']").count() == 1  # the first page: its own image only
    mine = app.pages.of(client_id)
    assert all(h._impl.uuid in app.controls._controls for h in mine.handles()[:8])  # declared
    tab.close()
    ui.wait(lambda: app.pages.of(client_id) is None, 30, "the closed tab's display dropped")
    assert not any(h._impl.uuid in app.controls._controls for h in mine.handles())  # and its controls
