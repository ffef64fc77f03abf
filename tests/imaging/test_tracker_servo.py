"""Servoing from the tracker (feature source "tracked"): each step renders the camera image of the
scene (the auto scene: a dark strip along each line, here 10 cm wide so that at this small image
scale it is wider than the tracker's mask) and the law uses the tracker's features."""

from __future__ import annotations

import numpy as np
import pytest

from paraservo_viz import Scenario, make_sensor, simulate
from paraservo_viz.control import ControlLaw
from paraservo_viz.core.camera import ParaCatadioptricCamera
from paraservo_viz.core.unified import UnifiedCamera
from paraservo_viz.errors import ParaservoError
from paraservo_viz.export import read_table, write_trajectory
from paraservo_viz.imaging.tracker_sensor import TrackedLineSensor, TrackedUnifiedLineSensor
from paraservo_viz.scenario import scene_config

#: The paper's camera at 320 x 320 px (the horizon at 120 px): the same geometry, 6x fewer pixels to render.
SMALL = ParaCatadioptricCamera(image_size=(320, 320), K=[[2400.0, 0.0, 159.5], [0.0, 2400.0, 159.5], [0.0, 0.0, 1.0]])


def _scenario(steps: int) -> Scenario:
    sc = Scenario.paper().replace(feature_source="tracked", camera=SMALL, max_steps=steps, control=ControlLaw(gain=2.5))
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(scene_config, "AUTO_STRIP_M", 0.1)
        scene = scene_config.auto_scene(sc.lines, scene_config.camera_centres(sc).mean(axis=0))
    return sc.replace(scene=scene)


STEPS = 150


@pytest.fixture(scope="module")
def run():
    sc = _scenario(STEPS)
    return sc, simulate(sc, sensor=make_sensor(sc))


def test_paper_scenario_converges_from_tracked_features(run):
    sc, tr = run
    assert tr.stop_reason == f"reached {STEPS} steps"
    te, re = tr.final_pose_error
    assert te < 0.02 and re < np.radians(0.3), (te, re)
    assert tr.error_norm[-1] < 0.01 * tr.error_norm[0]
    # the recording keeps each line's good sites and fit residual at every step
    assert tr.good_sites.shape == tr.residual_px.shape == (STEPS, 3)
    assert np.all(tr.good_sites >= 10)
    assert np.all(tr.residual_px < 0.6)


def test_tracked_run_exports_sites_and_residuals(run, tmp_path):
    sc, tr = run
    for ext in ("csv", "json", "npz"):
        path = tmp_path / f"run.{ext}"
        write_trajectory(tr, path, sc)
        table = read_table(path)
        np.testing.assert_array_equal(table["sites2"], tr.good_sites[:, 1])
        np.testing.assert_array_equal(table["residual3_px"], tr.residual_px[:, 2])
    assert (tmp_path / "run.csv").read_text().splitlines()[1].split(",")[-6] == str(tr.good_sites[0, 0])


class _GoesBlank:
    """A renderer that shows the scene until ``frame`` then a uniform image (every edge gone)."""

    def __init__(self, real, frame: int) -> None:
        self.real, self.frame = real, frame

    def render(self, cMo, frame: int = 0):
        img = self.real.render(cMo, frame)
        return img if frame < self.frame else np.full_like(img, 128)


def test_a_lost_line_stops_the_run_and_keeps_the_steps_before(tmp_path):
    sc = _scenario(50)
    sensor = make_sensor(sc)
    from paraservo_viz.imaging.camera_image import CameraRenderer

    sensor.run.renderer = _GoesBlank(CameraRenderer(sc), 7)
    tr = simulate(sc, sensor=sensor)
    assert tr.stop_reason.startswith("stopped at step 7: line 1: lost by the tracker at step 7 (0 good sites < 10)")
    assert len(tr) == 7 and tr.good_sites.shape == (7, 3)
    write_trajectory(tr, tmp_path / "lost.csv", sc)
    assert len(read_table(tmp_path / "lost.csv")["t"]) == 7


def test_tracked_sensor_for_each_camera_model():
    sc = _scenario(10)
    assert type(make_sensor(sc)) is TrackedLineSensor
    K = [[120.0, 0.0, 159.5], [0.0, 120.0, 159.5], [0.0, 0.0, 1.0]]
    hyper = sc.replace(camera=UnifiedCamera(0.8, image_size=(320, 320), K=K))
    sensor = make_sensor(hyper)
    assert type(sensor) is TrackedUnifiedLineSensor and sensor.feature_source == "tracked"
    with pytest.raises(ParaservoError, match="tracked features are measured at a pose"):
        sensor.measure(np.zeros((3, 3)), np.zeros((3, 3)), 0.0, np.random.default_rng(0))
    with pytest.raises(ParaservoError, match="features"):
        make_sensor(sc, "perspective")
