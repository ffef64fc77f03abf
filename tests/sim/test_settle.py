"""The settled stop rule (scenario key stop.settle): noisy runs end at their noise floor instead of
the step limit, noise-free ones are never cut short, and the batch stops each run at the same
step with the same bits."""

import math

import numpy as np
import pytest
from batch_oracle import assert_runs_are_simulate

from paraservo_viz import AdaptiveGain, ControlLaw, ScenarioError, simulate
from paraservo_viz.scenario.scenario_file import scenario_from_dict
from paraservo_viz.sim.monitor import MIN_SETTLE_STEPS, SETTLE_RATIO, SettleWatch, settle_window
from paraservo_viz.studies.batch import SETTLED, random_initial_poses, simulate_batch


def test_window_is_three_time_constants():
    assert settle_window(ControlLaw(gain=0.5), 0.02) == 300
    assert settle_window(ControlLaw(gain=2.0), 0.02) == 75
    assert settle_window(ControlLaw(gain=50.0), 0.02) == MIN_SETTLE_STEPS
    assert settle_window(ControlLaw(gain=AdaptiveGain(4.0, 0.4, 30.0)), 0.02) == math.ceil(3 / (0.4 * 0.02))


def test_watch_on_synthetic_sequences():
    """No progress over one window after another -> settled at that window's last step; an
    exponential decay of 3 time constants per window never settles, nor a first window alone."""
    w = SettleWatch(100)
    floor = [w.update(0.05 + 0.01 * math.sin(k)) for k in range(400)]
    k = next(i for i, r in enumerate(floor) if r is not None)
    assert k == 199 and floor[k].startswith("settled (mean |e| ") and "over the last 100 steps" in floor[k]
    w = SettleWatch(100)
    assert all(w.update(math.exp(-0.03 * k)) is None for k in range(3000))
    w = SettleWatch(100)  # falling by exactly SETTLE_RATIO per window: settled at the second window
    means = [w.update(SETTLE_RATIO ** (k // 100)) for k in range(200)]
    assert means[199] is not None and all(m is None for m in means[:199])


def test_noisy_run_settles_noise_free_does_not(paper):
    sc = paper.replace(settle=True)
    tr = simulate(sc)
    assert tr.stop_reason.startswith("settled (mean |e|") and tr.stop_reason.endswith(f"at step {len(tr) - 1}")
    assert len(tr) % 300 == 0 and len(tr) < 2000  # the paper's 5000 steps, cut where |e| sits at ~0.08
    full = simulate(paper)
    assert full.stop_reason == "reached 5000 steps"
    assert np.array_equal(full.error_norm[: len(tr)], tr.error_norm)  # the same run up to there
    late = full.error_norm[len(tr) :]
    assert late.mean() > 0.8 * tr.error_norm[-300:].mean()  # nothing was left to gain
    clean = simulate(paper.replace(noise_px=0.0, settle=True))
    assert clean.stop_reason.startswith("converged") and len(clean) == len(simulate(paper.replace(noise_px=0.0)))


def test_batch_settles_each_run_as_the_single_simulator(paper):
    sc = paper.replace(settle=True, max_steps=3000)
    poses, _, _ = random_initial_poses(sc.desired_pose, 6, 0.2, 0.3, np.random.default_rng(21))
    seeds = np.arange(6) + 100
    res = simulate_batch(sc, poses, seeds=seeds)
    assert np.count_nonzero(res.status == SETTLED) >= 5
    for i, tr in enumerate(assert_runs_are_simulate(res, sc, poses, seeds=seeds)):
        assert (res.status[i] == SETTLED) == tr.stop_reason.startswith("settled"), i
    assert res.success().all()


def test_scenario_key_round_trips_and_refuses_bad_values(paper):
    d = paper.replace(settle=True).to_dict()
    assert d["stop"]["settle"] is True and scenario_from_dict(d).settle is True
    assert paper.to_dict()["stop"].get("settle", False) is False and not scenario_from_dict(paper.to_dict()).settle
    for bad in (1, "yes", None, 0.5):
        d["stop"]["settle"] = bad
        with pytest.raises(ScenarioError, match=r"stop\.settle"):
            scenario_from_dict(d)
