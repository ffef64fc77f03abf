"""Issue 12 in a real browser: the Sensor folder's camera model (paracatadioptric / hyperbolic /
unified) and xi change the image and the 3D mirror live; a page opened late shows the current model."""

from __future__ import annotations

import numpy as np
from pages import connect, wait_for

from paraservo_viz import UnifiedCamera
from paraservo_viz.imaging.mesh import mirror_mesh

#: (max radius, min z, vertex count) of the geometry under a scene node, in the node's frame.
_MESH = """(name) => { const m = window.__viserMutable; const o = m.nodeRefFromName[name];
  if (!o) return null; let r = 0, zmin = 1e9, count = 0;
  o.traverse(c => { const g = c.geometry; if (g && g.attributes && g.attributes.position) {
    const a = g.attributes.position.array;
    for (let i = 0; i < a.length; i += 3) { r = Math.max(r, Math.hypot(a[i], a[i + 1]));
      zmin = Math.min(zmin, a[i + 2]); count++; } } });
  return count ? [r, zmin, count] : null; }"""


def mirror_geometry(page):
    return page.evaluate(_MESH, "/camera/mirror")


def expected_radius(app) -> float:
    """The largest radius of the mirror (or lens) mesh of the session's camera, as the server built it."""
    v = mirror_mesh(app.session.scenario.camera).vertices
    return float(np.max(np.hypot(v[:, 0], v[:, 1])))


def shows_the_camera(page, app) -> bool:
    g = mirror_geometry(page)
    return g is not None and abs(g[0] - expected_radius(app)) < 1e-6


def test_camera_model_and_xi_change_the_image_and_the_mirror_and_a_late_page_sees_them(app, ui, browser, page_pool):
    page = ui.page
    combo = page.get_by_role("combobox", name="camera model", exact=True)
    combo.wait_for(state="visible")
    wait_for(lambda: shows_the_camera(page, app), timeout=30, what="the paraboloid mesh")
    para = expected_radius(app)
    src0 = ui.image_src()
    img0 = app.render(app.session.state()).astype(int)
    ui.shot("unified_01_paracatadioptric")

    ui.select("camera model", "unified")
    wait_for(lambda: isinstance(app.session.scenario.camera, UnifiedCamera), what="the unified camera")
    assert app.session.scenario.camera.xi == 1.0  # the paper's camera as xi = 1: the same image scale
    box = ui.row_inputs("xi (unified model)").last
    box.wait_for(state="visible")
    box.fill("0.5")
    box.press("Enter")
    wait_for(lambda: app.session.scenario.camera.xi == 0.5, what="xi = 0.5")
    page.mouse.click(5, 5)
    wait_for(lambda: ui.image_src() not in (None, src0), what="a new image")
    wait_for(lambda: shows_the_camera(page, app), what="the lens of a xi = 0.5 camera (no mirror parameters)")
    lens = expected_radius(app)
    assert abs(lens - para) > 1e-3
    # the image sent is another one: the lines' conics and the field of the xi = 0.5 camera
    changed = np.abs(app.render(app.session.state()).astype(int) - img0).max(-1) > 30
    # (4.97 % of the pixels since the panel's legend font grew: it covers the same pixels in both)
    assert changed.mean() > 0.04, changed.mean()
    ui.shot("unified_02_xi_0.5")

    ui.select("camera model", "hyperbolic")
    wait_for(lambda: getattr(app.session.scenario.camera, "mirror", None) is not None, what="the hyperbolic camera")
    cam = app.session.scenario.camera
    wait_for(lambda: shows_the_camera(page, app), what="the hyperboloid")
    hyper = expected_radius(app)
    assert abs(hyper - lens) > 1e-3 and cam.field_deg < cam.mirror_limit_deg
    ui.shot("unified_03_hyperbolic")

    late, _ = connect(browser, app, "unified-late", page=page_pool.take())
    try:
        lp = late.page
        combo = lp.get_by_role("combobox", name="camera model", exact=True)
        wait_for(lambda: combo.input_value() == "hyperbolic", timeout=20, what="the late page's model")
        wait_for(lambda: shows_the_camera(lp, app), timeout=30, what="the late page's hyperboloid")
        late.shot("unified_04_late_page")
    finally:
        page_pool.give_back(late.page)

    # a refused value snaps back and keeps the camera
    ui.select("camera model", "unified")
    wait_for(lambda: model_is(app, "unified"), what="unified again")
    box = ui.row_inputs("xi (unified model)").last
    xi = app.session.scenario.camera.xi
    box.fill("3")
    box.press("Enter")  # beyond the slider's [0, 2]: refused, the camera kept
    wait_for(lambda: ui.notification("Refused: camera unchanged").count() > 0, what="the refusal")
    assert app.session.scenario.camera.xi == xi


def model_is(app, model: str) -> bool:
    from paraservo_viz.app.sensor_panel import model_of

    return model_of(app.session.scenario.camera) == model
