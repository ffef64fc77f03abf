"""A scenario with a scene (issue 21's "scene" key) in a real page: its quads in the 3D view, and
a run whose steps cost more than dt / speed says on the page's status line that it is behind;
a page that connects late, while the run is behind, shows both.
(Both found using the corridor scene as a user: the walls and floor were in the camera image
only, and a tracked run at x0.3 showed "running (x1)".)"""

from __future__ import annotations

import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from pages import app_config, connect, wait_for

from paraservo_viz.app import ServoApp
from paraservo_viz.imaging.mesh import scene_quad_meshes
from paraservo_viz.scenario.scenario_file import load_scenario
from paraservo_viz.scenario.scene_config import scene_of
from paraservo_viz.sim.simulator import Simulator

CORRIDOR = Path(__file__).resolve().parents[2] / "assets" / "scenes" / "paper_corridor.json"

#: the page's scene nodes under /scene_quads: [name, vertex count, opacity] of each mesh
_QUAD_MESHES = """() => { const m = window.__viserMutable, out = [];
  for (const [name, o] of Object.entries(m.nodeRefFromName))
    if (o && name.startsWith('/scene_quads/')) o.traverse(c => { if (c.isMesh)
      out.push([name, c.geometry.attributes.position.count, c.material.opacity]); });
  return out; }"""


@pytest.fixture(scope="module")
def corridor_app() -> Iterator[ServoApp]:
    a = ServoApp(app_config(run_ends=False), scenario=load_scenario(CORRIDOR)).start()
    yield a
    a.stop()


def test_the_scene_is_drawn_in_3d_and_a_slow_run_says_it_is_behind(browser, corridor_app, monkeypatch, page_pool):
    app = corridor_app
    ui, _ = connect(browser, app, "scene", page=page_pool.take())
    try:
        groups = scene_quad_meshes(scene_of(app.session.scenario))
        assert_quads_drawn(ui, groups)
        ui.shot("scene_corridor_3d")

        step = Simulator.step

        def slow_step(self, *args, **kw):  # 10 ms a step: at x10 (2 ms asked) at most x2
            time.sleep(0.01)
            return step(self, *args, **kw)

        monkeypatch.setattr(Simulator, "step", slow_step)
        app.session.set_speed(10.0)
        app.speed.value = 10.0
        app.session.run()
        wait_for(lambda: ui.status_text().count("behind real time: x") == 1, 60, "the page to say the run is behind")
        text = ui.status_text()
        achieved = float(text.split("behind real time: x")[1].split(" ")[0])
        assert 0 < achieved <= 2.0 and "of x10 " in text, text
        ui.shot("scene_behind_real_time")
        # a page that connects late, while the run is behind: the quads and the same line
        late, _ = connect(browser, app, "scene-late", page=page_pool.take())
        try:
            assert_quads_drawn(late, groups)
            wait_for(lambda: "behind real time: x" in late.status_text(), 60, "the late page to say it is behind")
            late.shot("scene_late_page")
        finally:
            page_pool.give_back(late.page)
        app.session.pause()
        wait_for(lambda: "behind real time" not in ui.status_text(), 30, "no 'behind' line once paused")
    finally:
        app.session.pause()
        page_pool.give_back(ui.page)


def assert_quads_drawn(ui, groups) -> None:
    """The page's /scene_quads meshes are the scene's groups: one each, every quad's corners, translucent."""
    meshes = wait_for(
        lambda: len(m := ui.page.evaluate(_QUAD_MESHES)) == len(groups) and m, 30, "the scene's quads in the page"
    )
    assert sorted(n for n, _, _ in meshes) == [f"/scene_quads/grey_{i}" for i in range(len(groups))]
    # every quad's 4 corners reach the page (viser may index or not: 4 or 6 vertices a quad)
    quads = [len(v) // 4 for _, v, _ in groups]
    assert all(count in (4 * q, 6 * q) for (_, count, _), q in zip(sorted(meshes), quads, strict=True)), meshes
    assert all(0 < opacity < 1 for _, _, opacity in meshes)  # translucent: lines and camera show through
