import numpy as np
import pytest

from paraservo_viz import (
    AdaptiveGain,
    ControlLaw,
    DegenerateGeometryError,
    Lines,
    ParaservoError,
    Simulator,
    make_sensor,
    simulate,
)
from paraservo_viz.scenario.scenario import PAPER_INITIAL_POSE
from paraservo_viz.sensors import OmniLineSensor


def test_paper_scenario_is_section_4(paper):
    assert np.allclose(paper.initial_pose, PAPER_INITIAL_POSE) and np.allclose(paper.initial_pose, [0, 0, 1, 0, 0, 0])
    assert np.allclose(paper.desired_pose, [0.1, 0.1, 1.1, np.pi / 8, np.pi / 8, np.pi / 8])
    assert paper.noise_px == 1.0 and len(paper.lines) == 3
    assert np.allclose(paper.lines.u[0], [0, 1, 0]) and np.allclose(paper.lines.n[0], [0, 0, -1])
    assert np.allclose(paper.lines.u[2], [0.9623, 0.1925, 0.1925], atol=1e-4)
    # the rounded line 3 was re-orthogonalised, and that was reported
    assert np.allclose(np.sum(paper.lines.u * paper.lines.n, axis=1), 0, atol=1e-15)
    assert np.allclose(np.linalg.norm(paper.lines.u, axis=1), 1, atol=1e-15)
    assert any("lines[2]" in c and "5.85e-05" in c for c in paper.lines.corrections)


@pytest.mark.parametrize("mode", ["current", "desired", "mean"])
def test_paper_converges_noise_free(paper, mode):
    sc = paper.replace(noise_px=0.0, control=ControlLaw(interaction=mode))
    tr = simulate(sc)
    te, re = tr.final_pose_error
    assert tr.stop_reason.startswith("converged")
    assert te < 1e-6 and re < 1e-6
    assert tr.error_norm[0] > 1e8 * tr.error_norm[-1]
    assert tr.rank.min() == 6


def test_paper_with_one_pixel_noise(paper):
    sc = paper.replace(max_steps=2000)
    tr = simulate(sc)
    te, re = tr.final_pose_error
    assert te < 2e-3 and np.degrees(re) < 0.1
    assert te > 1e-7  # the noise is really there
    # and reproducible: same seed, same run; other seed, other run
    assert np.array_equal(simulate(sc).pose, tr.pose)
    assert not np.array_equal(simulate(sc.replace(seed=1)).pose, tr.pose)


def test_exponential_decrease_of_error(paper):
    # with L = L* the linearised closed loop is e(t) = e(0) exp(-lambda t) (eq. 16)
    sc = paper.replace(noise_px=0.0, control=ControlLaw(gain=1.0, interaction="desired"), max_steps=2000)
    tr = simulate(sc)
    late = slice(1000, 1500)
    rate = np.polyfit(tr.t[late], np.log(tr.error_norm[late]), 1)[0]
    assert rate == pytest.approx(-np.log(1 - sc.dt) / sc.dt * -1, rel=2e-2)


def test_steps_record_shapes(paper):
    tr = simulate(paper.replace(noise_px=0.0), steps=10)
    assert len(tr) == 10
    assert tr.pose.shape == (10, 6) and tr.twist.shape == (10, 6) and tr.s.shape == (10, 6)
    assert np.allclose(tr.error, tr.s - tr.s_star)
    assert np.allclose(tr.t, np.arange(10) * paper.dt)
    assert np.allclose(tr.pose[0], paper.initial_pose)


def test_adaptive_gain_converges_faster(paper):
    from paraservo_viz import AdaptiveGain

    base = paper.replace(noise_px=0.0)
    slow = simulate(base)
    fast = simulate(base.replace(control=ControlLaw(gain=AdaptiveGain(4.0, 0.4, 30.0))))
    assert fast.stop_reason.startswith("converged")
    assert len(fast) < len(slow)


def test_saturation_bounds_velocity(paper):
    sc = paper.replace(noise_px=0.0, control=ControlLaw(gain=2.0, max_linear_speed=0.05, max_angular_speed=0.1))
    tr = simulate(sc, steps=200)
    assert np.linalg.norm(tr.twist[:, :3], axis=1).max() <= 0.05 + 1e-12
    assert np.linalg.norm(tr.twist[:, 3:], axis=1).max() <= 0.1 + 1e-12


def test_degenerate_plane_through_axis_is_refused(paper):
    # at t = (1, 0, 1) line 0 (points (-1, y, 0) of the world) lies in the plane x_c = 0, which
    # contains the mirror axis: n_z = 0 and s is undefined
    sc = paper.replace(noise_px=0.0, initial_pose=np.array([1.0, 0, 1, 0, 0, 0]))
    sim = Simulator(sc)
    n_c, _ = sim.lines_in_camera()
    assert abs(n_c[0, 2]) < 1e-15
    with pytest.raises(DegenerateGeometryError, match="line 1: interpretation plane contains the mirror axis"):
        sim.step()
    tr = simulate(sc)
    assert len(tr) == 0 and "mirror axis" in tr.stop_reason
    # close to it: a warning, not a failure
    near = Simulator(sc.replace(initial_pose=np.array([0.98, 0, 1, 0, 0, 0]))).step()
    assert any("near the mirror axis" in w for w in near.warnings)


def _paper_segments(paper, half_length=0.7):
    from paraservo_viz.core.lines import closest_point

    P0 = closest_point(paper.lines.n, paper.lines.u)
    return np.stack([P0 - half_length * paper.lines.u, P0 + half_length * paper.lines.u], axis=1)


def test_segment_leaving_the_field_stops_the_run(paper):
    from paraservo_viz import lines_from_points

    seg = _paper_segments(paper)
    n, u = lines_from_points(seg[:, 0], seg[:, 1])
    sc = paper.replace(lines=Lines(n=n, u=u, segments=seg), noise_px=1.0)
    sim = Simulator(sc)
    first = sim.step()
    assert first.measurement is not None and first.measurement.mask.all()
    sim.reset(pose=np.array([0, 0, 30.0, 0, 0, 0]))  # 30 m away: every segment in the blind centre
    with pytest.raises(DegenerateGeometryError, match="no visible image"):
        sim.step()
    # and the whole finite-segment scenario still converges
    tr = simulate(sc.replace(noise_px=0.0))
    assert tr.stop_reason.startswith("converged")


def test_fewer_than_three_lines(paper):
    from paraservo_viz import ScenarioError

    with pytest.raises(ScenarioError, match="at least 3 lines"):
        paper.replace(lines=Lines(n=paper.lines.n[:2], u=paper.lines.u[:2]))


def test_reconfigure_keeps_pose(paper):
    sim = Simulator(paper.replace(noise_px=0.0))
    for _ in range(5):
        sim.step()
    pose = sim.pose.copy()
    sim.reconfigure(sim.scenario.replace(desired_pose=np.array([0, 0, 1.2, 0, 0, 0])))
    assert np.allclose(sim.pose, pose) and sim.k == 5
    assert not np.allclose(sim.s_star, Simulator(paper).s_star)


def test_paper_converges_from_image_features(paper):
    # features extracted from the rendered image (issue 3), 1 px noise on the drawn arcs
    sc = paper.replace(feature_source="image", control=ControlLaw(gain=1.0), max_steps=700)
    tr = simulate(sc, sensor=make_sensor(sc))
    te, re = tr.final_pose_error
    assert te < 2e-3 and np.degrees(re) < 0.2
    assert tr.error_norm[-1] < tr.error_norm[0] / 100


def test_image_features_need_the_omni_camera(paper):
    from paraservo_viz.sensors.perspective import PerspectiveCamera, PerspectiveLineSensor

    sc = paper.replace(feature_source="image")
    with pytest.raises(ParaservoError, match="omni camera"):
        make_sensor(sc, "perspective", 120.0)
    # a sensor that does not measure the scenario's features is refused, never silently used
    for sensor in (PerspectiveLineSensor(PerspectiveCamera(fov_deg=120)), OmniLineSensor(sc.camera)):
        with pytest.raises(ParaservoError, match="make_sensor"):
            Simulator(sc, sensor)
    with pytest.raises(ParaservoError, match="make_sensor"):
        simulate(sc)
    assert make_sensor(sc).feature_source == "image" and Simulator(sc, make_sensor(sc)).step().measurement is not None


def _assert_same_step(a, b, where):
    assert a.k == b.k and a.t == b.t, where
    for name in ("cMo", "s", "error", "T"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), (where, name)
    assert a.error_norm == b.error_norm and a.warnings == b.warnings, where
    ca, cb = a.control, b.control
    assert np.array_equal(ca.task, cb.task) and ca.gain == cb.gain and ca.saturation == cb.saturation, where
    assert ca.pinv.rank == cb.pinv.rank and ca.pinv.cond == cb.pinv.cond, where
    assert np.array_equal(ca.pinv.matrix, cb.pinv.matrix), where


@pytest.mark.parametrize("mode", ["current", "desired", "mean"])
def test_fast_path_is_bit_for_bit_the_composed_layers(paper, mode):
    """The fast path (paraservo_viz.sim.fast_path) gives exactly the layers' result at every step, from
    random initial poses, and is really taken (else this test would compare a path with itself)."""
    from paraservo_viz.studies.batch import random_initial_poses

    sc = paper.replace(noise_px=0.0, control=ControlLaw(gain=0.8, interaction=mode))
    poses, _, _ = random_initial_poses(sc.desired_pose, 4, 0.3, 0.5, np.random.default_rng(7))
    for j, pose in enumerate(poses):
        start = sc.replace(initial_pose=pose)
        fast, slow = Simulator(start), Simulator(start, use_fast_path=False)
        assert fast.fast_path is not None and slow.fast_path is None
        taken = 0
        for k in range(300):
            taken += fast.fast_path.evaluate(fast.cMo) is not None
            _assert_same_step(fast.step(), slow.step(), (j, k))
        assert taken >= 250, taken  # a few poses may pass near a warning: the layers take those
        assert np.array_equal(fast.cMo, slow.cMo)


def test_fast_path_hands_over_where_a_word_is_needed(paper):
    """Near a degeneracy (a plane near the mirror axis: a warning) and where cond(L) is not
    certified, the fast path declines and the layers answer, with their warning."""
    u = np.array([0.03, 0.0, 1.0]) / np.hypot(0.03, 1.0)
    P = np.array([0.5, 0.5, 0.0])
    lines = Lines(n=np.vstack([paper.lines.n, np.cross(P, u)]), u=np.vstack([paper.lines.u, u]))
    sc = paper.replace(noise_px=0.0, lines=lines)
    fast, slow = Simulator(sc), Simulator(sc, use_fast_path=False)
    assert fast.fast_path is not None and fast.fast_path.evaluate(fast.cMo) is None
    a, b = fast.step(), slow.step()
    assert any("near the mirror axis" in w for w in a.warnings)
    _assert_same_step(a, b, "near axis")
    # a certificate that never holds: every step goes to the layers, same bits
    fast, slow = Simulator(paper.replace(noise_px=0.0)), Simulator(paper.replace(noise_px=0.0), use_fast_path=False)
    fast.fast_path.limit = 1.0
    for k in range(20):
        _assert_same_step(fast.step(), slow.step(), k)


@pytest.mark.parametrize(
    "change",
    [
        {"noise_px": 1.0},
        {"control": ControlLaw(gain=__import__("paraservo_viz").AdaptiveGain())},
        {"control": ControlLaw(max_linear_speed=0.1)},
        {"feature_source": "image"},
    ],
)
def test_fast_path_is_only_built_where_it_applies(paper, change):
    assert Simulator(paper.replace(noise_px=0.0)).use_fast_path
    sc = paper.replace(**{"noise_px": 0.0, **change})
    assert Simulator(sc, make_sensor(sc)).fast_path is None


def test_long_run_recording_is_bounded_and_the_summary_counts_every_step(paper):
    """A capped recording (the CLI's --steps may be 10 000 000): the arrays stay within the cap,
    the older half thinned, the newest steps at full rate; steps, time, min rank and max cond
    still cover the whole run."""
    sc = paper.replace(noise_px=0.0, stop_tolerance=0.0)
    full = simulate(sc, steps=3000)
    capped = simulate(sc, steps=3000, capacity=200)
    assert len(full) == 3000 and len(capped) <= 200
    assert capped.summary() == full.summary()
    assert capped.summary()["steps"] == 3000 and capped.summary()["time_s"] == pytest.approx(3000 * sc.dt)
    assert np.array_equal(capped.t[-50:], full.t[-50:]) and np.array_equal(capped.pose[-50:], full.pose[-50:])
    assert capped.t[0] == 0.0 and np.all(np.diff(capped.t) > 0)
    assert any("dropped" in e for e in capped.events)
    rows = {k: np.flatnonzero(full.t == t)[0] for k, t in enumerate(capped.t)}
    for name in ("s", "error", "twist", "cond", "rank", "gain", "error_norm"):
        assert np.array_equal(getattr(capped, name), getattr(full, name)[list(rows.values())]), name


def test_recording_bytes_per_step():
    from paraservo_viz.sim.recording import Recorder, default_capacity, row_bytes

    rec = Recorder(3, capacity=1000)
    held = sum(c.nbytes for c in rec._columns()) / rec.capacity
    assert held == row_bytes(3) == 368
    assert default_capacity(3) == 100_000 and default_capacity(1000) * row_bytes(1000) <= 64 << 20


def test_exploding_run_stops_as_diverging(paper):
    """lambda dt = 1000: the camera flies off at once (|e| of far lines stays bounded); the run
    stops there, with the gain's warning first among a few lines of events."""
    sc = paper.replace(noise_px=0.0, dt=1.0, control=ControlLaw(gain=1000.0))
    tr = simulate(sc)
    assert tr.stop_reason.startswith("diverging (the camera flew"), tr.stop_reason
    assert tr.stop_reason.endswith("at step 1") and len(tr) == 2
    assert np.linalg.norm(tr.final_pose[:3]) > 1000 * np.linalg.norm(sc.desired_pose[:3])
    assert tr.events[0].startswith("lambda dt = 1e+03 (gain 1000 1/s, dt 1 s) >= 2"), tr.events
    assert len(tr.events) <= 12, tr.events


@pytest.mark.parametrize("gain", [100.0, 120.0])
def test_unstable_sampled_loop_is_named_and_stopped(paper, gain):
    """lambda dt >= 2 never converges (e_(k+1) = (1 - lambda dt) e_k near the target): the gain
    warning says so before the run; at 2.4 the camera flies off (which the |e| rules alone miss:
    |e| of far lines stays bounded) and the run stops; at 2.0 it cycles to the step limit."""
    from paraservo_viz.sim.monitor import DivergenceWatch

    sc = paper.replace(noise_px=0.0, control=ControlLaw(gain=gain), max_steps=3000)
    tr = simulate(sc)
    assert tr.events[0].startswith(f"lambda dt = {gain * sc.dt:g} (gain {gain:g} 1/s, dt 0.02 s) >= 2")
    watch = DivergenceWatch()  # the |e| rules only
    assert all(watch.update(e) is None for e in tr.error_norm)
    if gain > 100:
        assert tr.stop_reason.startswith("diverging (the camera flew") and len(tr) < 100, tr.stop_reason
    else:
        assert tr.stop_reason == "reached 3000 steps" and tr.error_norm[-1] > 1e-3


def test_divergence_rules_on_synthetic_error_sequences():
    """The watch's rules on |e| sequences: growth for DIVERGENCE_STEPS steps, a runaway that never
    falls below its start, a flown-off camera; a noisy floor and a converging run are neither."""
    from paraservo_viz.sim.monitor import DIVERGENCE_STEPS, RUNAWAY_FACTOR, DivergenceWatch

    def first(values, distances=None, scale=None):
        w = DivergenceWatch(distance_scale=scale)
        for k, e in enumerate(values):
            why = w.update(e, None if distances is None else distances[k])
            if why is not None:
                return k, why
        return None

    k, why = first(1.01 ** np.arange(300.0))
    assert k == DIVERGENCE_STEPS and why.startswith("diverging (|e| grew")
    jumpy = np.where(np.arange(300) % 2 == 0, 2.0, 3.0 * RUNAWAY_FACTOR)  # never below the start, 300x it
    k, why = first(jumpy)
    assert k == DIVERGENCE_STEPS and why.startswith("diverging (|e| never fell below")
    assert first(np.exp(-0.01 * np.arange(3000.0))) is None
    assert first(0.05 + 0.04 * np.random.default_rng(0).random(5000)) is None
    flying = np.full(50, 1.0), np.linspace(1.0, 2000.0, 50)
    k, why = first(*flying, scale=1.0)
    assert why.startswith("diverging (the camera flew") and 1000.0 < flying[1][k] <= flying[1][k - 1] + 41
    assert first(*flying) is None  # no distance scale, no such rule
    assert first(np.full(50, 1.0), np.full(50, 9.9), scale=0.001) is None  # under MIN_RUNAWAY_DISTANCE


def test_converging_noisy_runs_are_not_divergence(paper):
    for sc in (paper, paper.replace(initial_pose=paper.desired_pose), paper.replace(dt=0.05, control=ControlLaw(30))):
        tr = simulate(sc.replace(max_steps=1500))
        assert not tr.stop_reason.startswith("diverging"), tr.stop_reason


def test_repeated_warnings_are_collapsed():
    from paraservo_viz.sim.monitor import LISTED_REPEATS, WarningLog, warning_kind

    assert warning_kind("rank(L) = 3 < 6: some") == warning_kind("rank(L) = 5 < 6: some")
    assert warning_kind("cond(L) = 1.2e+04: L is") == warning_kind("cond(L) = 3e+05: L is")
    assert warning_kind("line 1: plane near (x)") != warning_kind("line 2: plane near (x)")
    log = WarningLog()
    for k in range(1000):  # on, off, on, off ...
        log.update(k, [f"rank(L) = {3 + k % 2} < 6: lost"] if k % 2 == 0 else [])
    out = log.finish()
    assert len(out) == LISTED_REPEATS + 1
    assert out[-1] == f"steps 0-998: rank(L) = # < 6: lost: repeated {500 - LISTED_REPEATS} more times"


def test_should_stop_interrupts_the_run_keeping_the_steps(paper):
    calls = []

    def stop():
        calls.append(1)
        return len(calls) > 40

    tr = simulate(paper, should_stop=stop)
    assert tr.stop_reason == "interrupted at step 40" and len(tr) == 40


def test_control_warnings_follow_the_sampled_loop():
    """e_(k+1) = (1 - lambda dt) e_k: nothing for lambda dt <= 1, overshoot in (1, 2), no
    convergence from 2 (the largest value of an adaptive gain counts)."""
    from paraservo_viz.sim.monitor import control_warnings

    assert control_warnings(ControlLaw(gain=0.5), 0.02) == []
    assert control_warnings(ControlLaw(gain=50.0), 0.02) == []  # lambda dt = 1: deadbeat
    over = control_warnings(ControlLaw(gain=75.0), 0.02)
    assert len(over) == 1 and over[0].startswith("lambda dt = 1.5 (gain 75 1/s, dt 0.02 s) > 1: every step overshoots")
    bad = control_warnings(ControlLaw(gain=100.0), 0.02)
    assert len(bad) == 1 and "lambda dt = 2 (gain 100 1/s" in bad[0] and "cannot converge" in bad[0]
    adaptive = ControlLaw(gain=AdaptiveGain(gain_at_zero=150.0, gain_at_infinity=0.5, slope_at_zero=30.0))
    assert "gain 150 1/s" in control_warnings(adaptive, 0.02)[0]
    assert control_warnings(ControlLaw(gain=AdaptiveGain()), 0.02) == []  # ViSP's defaults: 4 1/s at most
