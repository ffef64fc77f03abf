"""Scenarios mixing infinite (Pluecker) lines and finite two-point segments in one file (issue 11)."""

import copy
import json

import numpy as np
import pytest
from bad_inputs import base
from batch_oracle import assert_runs_are_simulate

from paraservo_viz import simulate
from paraservo_viz.core.lines import closest_point
from paraservo_viz.core.se3 import pose_to_matrix
from paraservo_viz.scenario.scenario_file import load_scenario, save_scenario, scenario_from_dict
from paraservo_viz.sensors.perspective import PerspectiveCamera, PerspectiveLineSensor, image_segment
from paraservo_viz.sim import Simulator
from paraservo_viz.studies.batch import LOST, random_initial_poses, simulate_batch


def mixed_dict(half_length=0.7):
    """The paper's file with its line 2 given as a segment of 2 x ``half_length`` m about its closest point."""
    d = copy.deepcopy(base())
    n, u = np.array(d["lines"][1]["n"]), np.array(d["lines"][1]["u"])
    u = u / np.linalg.norm(u)
    P0 = closest_point(n[None], u[None])[0]
    d["lines"][1] = {"points": [(P0 - half_length * u).tolist(), (P0 + half_length * u).tolist()]}
    return d


def test_a_mixed_file_loads_round_trips_and_simulates(tmp_path):
    f = tmp_path / "mixed.json"
    f.write_text(json.dumps(mixed_dict()))
    sc = load_scenario(f)
    assert sc.lines.finite.tolist() == [False, True, False]
    assert np.isnan(sc.lines.segments[[0, 2]]).all() and np.isfinite(sc.lines.segments[1]).all()
    # each line is written back in the form it was given, and reads back the same
    out = tmp_path / "back.json"
    save_scenario(sc, out)
    written = json.loads(out.read_text())["lines"]
    assert [sorted(line) for line in written] == [["n", "u"], ["points"], ["n", "u"]]
    assert written[1] == mixed_dict()["lines"][1]
    back = load_scenario(out)
    assert back.to_dict() == sc.to_dict()
    # it runs: noise-free to convergence (the layers, not the all-infinite fast path), and with noise
    assert Simulator(sc.replace(noise_px=0.0)).fast_path is None
    assert Simulator(scenario_from_dict(base()).replace(noise_px=0.0)).fast_path is not None
    tr = simulate(sc.replace(noise_px=0.0))
    assert tr.stop_reason.startswith("converged"), tr.stop_reason
    noisy = simulate(sc, steps=30)
    assert len(noisy) == 30 and np.isfinite(noisy.error_norm).all()


def test_the_segment_limits_only_its_own_line():
    """Far from the lines the short segment leaves the field while the infinite lines stay seen."""
    sc = scenario_from_dict(mixed_dict(half_length=0.05))
    sim = Simulator(sc.replace(noise_px=0.0))
    sim.reset(pose=np.array([0.0, 0.0, 12.0, 0.0, 0.0, 0.0]))
    cMo = sim.cMo
    n_c, u_c = sc.lines.in_camera(cMo)
    ok, _ = sim.sensor.usable(n_c, u_c, sc.lines.segments_in(cMo))
    assert ok.tolist() == [True, False, True]


def test_batch_is_bit_for_bit_the_single_simulator_on_a_mixed_scenario():
    sc = scenario_from_dict(mixed_dict(half_length=0.3)).replace(noise_px=0.0, max_steps=1500)
    poses, _, _ = random_initial_poses(sc.desired_pose, 8, 0.5, 1.0, np.random.default_rng(4))
    res = simulate_batch(sc, poses)
    for i, tr in enumerate(assert_runs_are_simulate(res, sc, poses)):
        assert (res.status[i] == LOST) == ("no visible image" in tr.stop_reason), (i, tr.stop_reason)
    assert (res.status == LOST).any() and (res.status != LOST).any()  # the segment decides some runs


def test_perspective_camera_on_a_mixed_scenario():
    """An infinite line among segments is clipped as +-1 km about P0, as when every line is infinite."""
    sc = scenario_from_dict(mixed_dict())
    cam = PerspectiveCamera(fov_deg=100.0)
    cMo = pose_to_matrix(sc.desired_pose)
    n_c, u_c = sc.lines.in_camera(cMo)
    ends = sc.lines.segments_in(cMo)
    seg, seen = image_segment(cam, n_c, u_c, ends)
    inf_seg, inf_seen = image_segment(cam, n_c, u_c, None)
    fin_seg, fin_seen = image_segment(cam, n_c[1:2], u_c[1:2], ends[1:2])
    assert np.array_equal(seg[[0, 2]], inf_seg[[0, 2]]) and np.array_equal(seen[[0, 2]], inf_seen[[0, 2]])
    assert np.array_equal(seg[1], fin_seg[0]) and seen[1] == fin_seen[0]
    sensor = PerspectiveLineSensor(cam)
    tr = simulate(sc.replace(noise_px=0.0), sensor=sensor)
    assert tr.stop_reason.startswith("converged"), tr.stop_reason


def test_the_finite_line_is_drawn_along_its_segment_the_infinite_ones_along_their_whole_arc():
    from paraservo_viz.imaging.curves import line_arc_polylines
    from paraservo_viz.imaging.omni import render_scenario
    from paraservo_viz.imaging.style import line_colors

    sc = scenario_from_dict(mixed_dict(half_length=0.3))
    cMo = pose_to_matrix(sc.initial_pose)
    n_c, u_c = sc.lines.in_camera(cMo)
    mixed = line_arc_polylines(sc.camera, n_c, u_c, sc.lines.segments_in(cMo))
    whole = line_arc_polylines(sc.camera, n_c, u_c)  # every line infinite
    alone = line_arc_polylines(sc.camera, n_c[1:2], u_c[1:2], sc.lines.segments_in(cMo)[1:2])[0]

    def length(runs):
        return sum(np.linalg.norm(np.diff(r, axis=0), axis=1).sum() for r in runs)

    for i in (0, 2):  # the infinite lines: their whole visible arc, to the vanishing points
        assert len(mixed[i]) == len(whole[i]) and len(mixed[i]) > 0
        for a, b in zip(mixed[i], whole[i]):
            assert a.shape == b.shape and np.allclose(a, b, atol=1e-6)
    assert len(mixed[1]) == len(alone) and all(np.array_equal(a, b) for a, b in zip(mixed[1], alone))
    assert 0 < length(mixed[1]) < 0.8 * length(whole[1])
    # and the image shows every line in its colour
    img = render_scenario(sc, cMo)
    for c in line_colors(3):
        assert np.any(np.all(np.abs(img.astype(int) - c.astype(int)) <= 2, axis=-1))


def test_the_3d_view_draws_infinite_lines_about_their_closest_point():
    scene = pytest.importorskip("paraservo_viz.app.scene")
    sc = scenario_from_dict(mixed_dict())
    segs = scene.line_segments_world(sc)
    assert np.array_equal(segs[1], sc.lines.segments[1])
    P0 = closest_point(sc.lines.n, sc.lines.u)
    for i in (0, 2):
        assert np.allclose(segs[i].mean(axis=0), P0[i])
        assert np.linalg.norm(segs[i][1] - segs[i][0]) == pytest.approx(2 * scene.LINE_HALF_LENGTH)
    assert np.isfinite(segs).all()
