"""The oracle of the batched simulator's tests: each run of a batch result is simulate() of its
start, bit for bit (steps, final pose and, where a step was taken, the last |e|)."""

from __future__ import annotations

import numpy as np

from paraservo_viz import simulate


def assert_runs_are_simulate(res, scenario, poses, sensor=None, seeds=None) -> list:
    """Compare run i of ``res`` (a BatchResult) with ``simulate(scenario from poses[i])`` (with the
    noise seed ``seeds[i]`` if given); returns the trajectories, for the caller's status checks."""
    trajectories = []
    for i in range(len(poses)):
        sc = scenario.replace(initial_pose=poses[i])
        if seeds is not None:
            sc = sc.replace(seed=int(seeds[i]))
        tr = simulate(sc, sensor=sensor)
        assert res.steps[i] == len(tr), (i, tr.stop_reason)
        assert np.array_equal(res.final_pose[i], tr.final_pose), (i, tr.stop_reason)
        if len(tr):
            assert res.error_norm[i] == tr.error_norm[-1], (i, tr.stop_reason)
        trajectories.append(tr)
    return trajectories
