"""Issue 20 (the last item): the 3D view's update rate is per browser.

Each page has its own "3D view updates [Hz]" (Display folder) and its own moving 3D nodes (viser's
per-client scene: app/page_scene.py); the static scene, the ghost and the gizmo are shared. Checked
on the server (each page's updates are counted and timed there) and in the page (the node the page
draws for /camera is its own, at its own last pose, with the shared mirror hanging from it).
"""

from __future__ import annotations

import gc
import logging
import math
import weakref

import numpy as np
from pages import page_url, send_raw, type_number, wait_for

from paraservo_viz.app.display import NO_GPU_SCENE_HZ
from paraservo_viz.app.scene import world_pose

#: the page's /camera node: its position (in its parent, the scene root: the world frame) and the
#: world position of the shared mirror under it, in the same frame
_CAMERA_IN_PAGE = """() => { const m = window.__viserMutable, c = m.nodeRefFromName['/camera'],
  mirror = m.nodeRefFromName['/camera/mirror'];
  if (!c || !mirror) return null;
  mirror.updateWorldMatrix(true, false);
  const v = new m.camera.position.constructor(); mirror.getWorldPosition(v); c.parent.worldToLocal(v);
  return [c.position.toArray(), [v.x, v.y, v.z]]; }"""
_DESIRED_IN_PAGE = "() => window.__viserMutable.nodeRefFromName['/desired'].position.toArray()"


def _open_display(ui) -> None:
    if not ui.page.get_by_text("3D view updates [Hz]", exact=True).is_visible():
        ui.page.get_by_text("Display", exact=True).click()
    ui.page.get_by_text("3D view updates [Hz]", exact=True).wait_for(state="visible")


def _camera_in_page(ui):
    got = ui.page.evaluate(_CAMERA_IN_PAGE)
    return None if got is None else (np.array(got[0]), np.array(got[1]))


def _shows_own_camera(ui, page) -> bool:
    """The page draws its /camera at its own node's pose, the shared mirror on it."""
    got = _camera_in_page(ui)
    own = page.scene.nodes.camera.position if page.scene is not None and page.scene.nodes is not None else None
    return (
        got is not None
        and own is not None
        and np.allclose(got[0], own, atol=1e-6)
        and np.allclose(got[1], own, atol=1e-6)
    )


def _view_settled(ui) -> bool:
    """The page's view has stopped moving (it animates to a pose set by the server)."""
    a = ui.page.evaluate("() => window.__viserMutable.camera.position.toArray()")
    b = ui.page.evaluate(
        "() => new Promise(r => setTimeout(() => r(window.__viserMutable.camera.position.toArray()), 150))"
    )
    return np.allclose(a, b, atol=1e-5)


def test_each_page_updates_its_3d_view_at_its_own_rate(app, open_ui):
    slow, fast = open_ui("rate_1hz"), open_ui("rate_10hz")
    ps, pf = app.pages.of(slow.client_id), app.pages.of(fast.client_id)
    assert ps.scene_rate.value == pf.scene_rate.value == app.config.scene_hz  # a new page: --scene-hz
    _open_display(fast)
    type_number(fast, "3D view updates [Hz]", "10")  # as a user does, in that page only
    fast.wait(lambda: pf.scene_rate.value == 10.0, 10, "the fast page at 10 Hz")
    assert ps.scene_rate.value == 1.0
    # the no-GPU hint is per page too: shown in the 10 Hz page only
    hint = f"3D view at {NO_GPU_SCENE_HZ:g} Hz (no GPU)"
    fast.button(hint).wait_for(state="visible")
    assert not slow.button(hint).is_visible()
    _, start = world_pose(app.session.state().cMo)
    app.session.run()
    fast.wait(lambda: ps.scene is not None and pf.scene is not None, 30, "both pages' own 3D nodes")
    n_slow, n_fast = ps.scene.updates, pf.scene.updates
    fast.wait(lambda: pf.scene.updates >= n_fast + 30, 60, "30 3D updates of the fast page")
    got_slow, got_fast = ps.scene.updates - n_slow, pf.scene.updates - n_fast
    times_slow = np.array(ps.scene.times)[-max(got_slow, 1) :]
    times_fast = np.array(pf.scene.times)[-30:]
    app.session.pause()
    # the 1 Hz page: never two updates less than 1 s apart (by the server's clock); the 10 Hz one
    # is updated at most passes meanwhile (its intervals: the viewer's passes, ~0.1 s)
    assert got_slow >= 1 and (len(times_slow) < 2 or np.diff(times_slow).min() >= 1.0 - 1e-9), np.diff(times_slow)
    assert np.median(np.diff(times_fast)) < 0.5, np.diff(times_fast)
    assert got_fast > 2 * got_slow, (got_slow, got_fast)
    # each page draws its own camera node (with the shared mirror on it), at the present once paused
    cMo = app.session.state().cMo
    _, present = world_pose(cMo)
    for ui, page in ((slow, ps), (fast, pf)):
        ui.wait(
            lambda p=page: np.allclose(p.scene.nodes.camera.position, present, atol=1e-9), 10, "its node at the present"
        )
        ui.wait(lambda u=ui, p=page: _shows_own_camera(u, p), 15, f"{ui.name} to draw its own camera")
    assert np.linalg.norm(np.subtract(present, start)) > 1e-3  # the camera moved, and both pages show it
    for ui, name in ((slow, "page_scene_1hz"), (fast, "page_scene_10hz")):  # close to the sensor and its path
        cam = app.server.get_clients()[ui.client_id].camera
        cam.look_at, cam.position = tuple(present), tuple(np.add(present, (0.45, -0.55, -0.45)))
        ui.wait(lambda u=ui: _view_settled(u), 20, "the view to settle close to the sensor")
        ui.rendered()
        ui.shot(name)
    # a display change (the planes) reaches both at once, whatever their rates
    before = ps.scene.updates
    app.show_planes.value = True
    try:
        slow.wait(
            lambda: ps.scene.updates > before and ps.scene.nodes.planes.visible, 10, "the planes in the 1 Hz page"
        )
    finally:
        app.show_planes.value = False


def test_the_gizmo_moves_the_target_from_either_page(app, open_ui):
    a, b = open_ui("gizmo_a"), open_ui("gizmo_b")
    app.pages.of(a.client_id).scene_rate.value = 10.0
    for ui, other, dx in ((a, b, 0.05), (b, a, -0.03)):
        wxyz, pos = world_pose(app.session.state().cdMo)
        new_pos = np.array(pos) + np.array([dx, 0.02, 0.0])
        ui.page.evaluate(
            """([wxyz, pos]) => window.__viserMutable.sendMessage({type: 'TransformControlsUpdateMessage',
                 name: '/desired_gizmo', wxyz: wxyz, position: pos, owner: ''})""",
            [list(wxyz), new_pos.tolist()],
        )
        ui.wait(
            lambda p=new_pos: np.allclose(world_pose(app.session.state().cdMo)[1], p, atol=1e-9), 10, "the new target"
        )
        for u in (ui, other):  # the ghost follows in both pages
            u.wait(
                lambda u=u, p=new_pos: np.allclose(u.page.evaluate(_DESIRED_IN_PAGE), p, atol=1e-6),
                15,
                f"the ghost in {u.name}",
            )
    b.rendered()
    b.shot("page_scene_gizmo_from_both")


def test_a_late_page_gets_the_present_in_3d(app, open_ui):
    first = open_ui("late3d_first")
    app.session.set_speed(5.0)
    app.session.run()
    first.wait(lambda: app.session.state().k >= 150, 60, "150 servo steps")
    late = open_ui("late3d_second")  # connects while the servo runs
    # the shared nodes were set to the present when its websocket opened (what its replay showed)
    assert len(app.scene.trajectory.points) > 2
    pl = app.pages.of(late.client_id)
    late.wait(lambda: pl.scene is not None and pl.scene.updates > 0, 30, "the late page's own 3D nodes")
    app.session.pause()
    app.session.set_speed(1.0)
    _, present = world_pose(app.session.state().cMo)
    late.wait(lambda: np.allclose(pl.scene.nodes.camera.position, present, atol=1e-9), 10, "its node at the present")
    late.wait(lambda: _shows_own_camera(late, pl), 15, "the late page to draw the present camera")
    late.rendered()
    late.shot("page_scene_late_page")


def test_hostile_rates_are_refused_on_the_server(app, ui, caplog):
    """3D view updates = 0 used to raise ZeroDivisionError ~40 times a second in the viewer; every
    value the slider cannot hold is refused before viser stores it, the page is told once (the
    notification replaced at each refusal) and its box shows the value in force."""
    page = app.pages.of(ui.client_id)
    _open_display(ui)
    box = ui.row_inputs("3D view updates [Hz]").last
    with caplog.at_level(logging.INFO, logger="paraservo_viz"):
        for v in (0, 0.0, -1, math.nan, math.inf, "0", "abc", 31.0, 1e308, None, [1, 2]):
            send_raw(app, ui.client_id, page.scene_rate, v)
            assert page.scene_rate.value == app.config.scene_hz, v
        app.session.run()
        ui.wait(lambda: page.scene is not None and page.scene.updates >= 2, 30, "its 3D view updating")
        app.session.pause()
    assert not [r for r in caplog.records if r.levelno >= logging.ERROR]
    note = ui.notification("Refused", "3D view updates")
    note.first.wait_for(state="visible")
    assert note.count() == 1
    ui.wait(lambda: float(box.input_value()) == app.config.scene_hz, 10, "the box at the rate in force")
    # a value in range is taken (the same path)
    send_raw(app, ui.client_id, page.scene_rate, 2.5)
    assert page.scene_rate.value == 2.5


def test_a_pages_3d_nodes_are_forgotten_when_it_leaves(app, ui):
    """Pages that connect and leave one after the other leave nothing behind on the server."""
    ctx = ui.page.context
    gone: list[weakref.ref] = []
    for i in range(3):  # three tabs in turn (each a page load: ~3.5 s of Chromium's CPU)
        tab = ctx.new_page()
        before = set(app.server.get_clients())
        tab.goto(page_url(app))
        (cid,) = wait_for(lambda b=before: set(app.server.get_clients()) - b, 60, f"tab {i}'s viser client")
        page = wait_for(lambda c=cid: app.pages.of(c), 60, f"tab {i}'s display")
        wait_for(lambda p=page: p.scene is not None and p.scene.updates > 0, 30, f"tab {i}'s own 3D nodes")
        gone.append(weakref.ref(page.scene))
        del page
        tab.close()
        wait_for(lambda c=cid: app.pages.of(c) is None, 30, f"tab {i} dropped")
    # no page scene kept alive (the viewer's pass or a disconnect callback may hold the last for a moment)
    wait_for(lambda: gc.collect() >= 0 and [r() for r in gone] == [None] * 3, 10, "the page scenes to be freed")
    assert [p.client.client_id for p in app.pages.pages()] == [ui.client_id]
