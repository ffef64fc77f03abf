"""A scenario's scene (issue 21's "scene" key) drawn in the 3D view: its quads, translucent,
one mesh per grey level; nothing for a scenario without the key."""

from pathlib import Path

import numpy as np

from paraservo_viz.app import AppConfig, ServoApp
from paraservo_viz.core.scene import Quad, Scene
from paraservo_viz.imaging.mesh import SCENE_GREY_LEVELS, scene_quad_meshes
from paraservo_viz.scenario.scenario import Scenario
from paraservo_viz.scenario.scenario_file import load_scenario
from paraservo_viz.scenario.scene_config import scene_of

CORRIDOR = Path(__file__).resolve().parents[2] / "assets" / "scenes" / "paper_corridor.json"


def test_each_quad_is_two_triangles_of_its_corners_in_the_group_of_its_grey():
    square = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    quads = (Quad(square, 0.5), Quad(square + [0, 0, 1], 0.9), Quad(square + [0, 0, 2], 0.5))
    groups = scene_quad_meshes(Scene(quads))
    greys = [round(255 * round(a * SCENE_GREY_LEVELS) / SCENE_GREY_LEVELS) for a in (0.5, 0.9)]
    assert [g for g, _, _ in groups] == greys
    (_, v05, f05), (_, v09, f09) = groups
    np.testing.assert_array_equal(v05, np.concatenate([quads[0].corners, quads[2].corners]))
    np.testing.assert_array_equal(v09, quads[1].corners)
    assert f05.shape == (4, 3) and f09.shape == (2, 3) and f05.max() == 7
    # the two triangles of each quad cover it: their areas add up to the quad's (1 m^2)
    for v, f in ((v05, f05), (v09, f09)):
        tri = v[f]
        areas = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
        np.testing.assert_allclose(areas.reshape(2, -1).sum(axis=0), 1.0)


def test_the_3d_view_draws_the_scene_of_a_scenario_that_has_one_and_a_load_removes_it():
    corridor = load_scenario(CORRIDOR)
    app = ServoApp(AppConfig(port=0), scenario=corridor).start()
    try:
        node = app.scene.scene_quads
        assert node is not None and node.name == "/scene_quads"
        drawn = sum(len(v) for _, v, _ in scene_quad_meshes(scene_of(corridor)))
        assert drawn == 4 * len(scene_of(corridor).quads) == 20
        app._load(Scenario.paper())  # the paper's scenario has no scene key: nothing drawn
        assert app.scene.scene_quads is None
        app._load(corridor.replace(scene="auto"))  # "auto": the strips and bands of every line
        assert app.scene.scene_quads is not None
    finally:
        app.stop()
