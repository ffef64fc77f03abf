"""Issue 15 in a real browser: the eye-in-hand arm (viser's ViserUrdf) is drawn, moves with the servo,
carries the camera (the mirror's node stays eMc from the flange), and a late page shows it at the
current q."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from pages import SCENE_HZ, connect, wait_for

from paraservo_viz.app import AppConfig, ServoApp
from paraservo_viz.sim.scenario_file import load_scenario

EXAMPLE = Path(__file__).resolve().parents[2] / "assets" / "robot_scenario.json"

#: position in the world frame (the /world node: the page turns the scene for its -Z up) of the first
#: scene node whose name ends with ``suffix`` (null if none yet)
_WORLD = """(suffix) => { const m = window.__viserMutable;
  const name = Object.keys(m.nodeRefFromName).find(n => n.endsWith(suffix) && m.nodeRefFromName[n]);
  if (!name) return null; const o = m.nodeRefFromName[name]; o.updateWorldMatrix(true, false);
  const v = new m.camera.position.constructor(); o.getWorldPosition(v);
  m.nodeRefFromName['/world'].worldToLocal(v); return [v.x, v.y, v.z]; }"""


@pytest.fixture(scope="module")
def robot_app() -> Iterator[ServoApp]:
    a = ServoApp(AppConfig(port=0, scene_hz=SCENE_HZ), scenario=load_scenario(EXAMPLE)).start()
    yield a
    a.stop()


def world(page, suffix: str):
    p = page.evaluate(_WORLD, suffix)
    return None if p is None else np.array(p)


def flange_to_camera_ok(page) -> bool:
    """The mirror's frame is 0.1 m from the flange (eMc = 10 cm along the flange's z)."""
    tool, cam = world(page, "/tool0"), world(page, "/camera")
    return tool is not None and cam is not None and abs(np.linalg.norm(cam - tool) - 0.1) < 1e-4


def test_the_arm_is_drawn_moves_with_the_servo_and_a_late_page_sees_the_present(browser, robot_app):
    app = robot_app
    ui, ctx = connect(browser, app, "robot")
    try:
        page = ui.page
        wait_for(lambda: world(page, "/wrist_3_link") is not None, timeout=30, what="the arm's nodes")
        wait_for(lambda: flange_to_camera_ok(page), timeout=20, what="the camera on the flange")
        start = world(page, "/wrist_3_link")
        ui.shot("robot_q0")
        app.session.set_speed(10.0)
        app.session.run()
        wait_for(lambda: app.session.state().k > 400, timeout=60, what="400 servo steps")
        app.session.pause()
        q = app.session.state().q
        expected = app.session.scenario.robot.arm.world_camera(q)[:3, 3]
        wait_for(
            lambda: np.linalg.norm(world(page, "/camera") - expected) < 1e-4, timeout=20, what="the camera at FK(q)"
        )
        moved = world(page, "/wrist_3_link")
        assert np.linalg.norm(moved - start) > 5e-3  # the wrist moved with the servo
        assert flange_to_camera_ok(page)
        ui.shot("robot_running")
        late, ctx2 = connect(browser, app, "robot-late")
        try:
            wait_for(
                lambda: (p := world(late.page, "/wrist_3_link")) is not None and np.linalg.norm(p - moved) < 1e-4,
                timeout=30,
                what="the late page's arm at the current q",
            )
            assert np.linalg.norm(world(late.page, "/camera") - expected) < 1e-4
        finally:
            ctx2.close()
    finally:
        ctx.close()
