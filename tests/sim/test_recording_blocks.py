"""The recording writes its rows in blocks (sim/recording.py): every read sees every step appended,
with the step's own values, also across a block boundary and a decimation."""

from __future__ import annotations

import numpy as np

from paraservo_viz import Scenario, Simulator
from paraservo_viz.sim.recording import Recorder


def _steps(n: int):
    sim = Simulator(Scenario.paper().replace(noise_px=0.0))
    return sim, [sim.step() for _ in range(n)]


def test_every_read_sees_the_pending_rows_with_the_steps_values():
    n = 300  # more than a block (256 rows): one block written, 44 rows waiting
    sim, steps = _steps(n)
    rec = Recorder(3, capacity=1000)
    for st in steps[:10]:
        rec.append(st, sim.s_star)
    assert len(rec) == 10 and np.array_equal(rec.series("k"), np.arange(10))  # read before any block
    for st in steps[10:]:
        rec.append(st, sim.s_star)
    assert np.array_equal(rec.series("t"), [st.t for st in steps])
    assert np.array_equal(rec.series("twist"), [st.control.T for st in steps])
    assert np.array_equal(rec.series("error", last=5), [st.error for st in steps[-5:]])
    assert np.array_equal(rec.series("cond"), [float(st.control.pinv.cond) for st in steps])
    centres = [-st.cMo[:3, :3].T @ st.cMo[:3, 3] for st in steps]
    assert np.allclose(rec.positions(), centres, rtol=0, atol=1e-12)
    tr = rec.trajectory(sim.pose, sim.scenario.desired_pose, "x")
    assert len(tr.t) == n and np.array_equal(tr.s, [st.s for st in steps]) and np.array_equal(tr.s_star, sim.s_star)
    assert tr.totals.min_rank == 6 and tr.totals.max_cond == max(float(st.control.pinv.cond) for st in steps)


def test_a_full_recording_thins_its_older_half_with_rows_pending():
    capacity, n = 100, 260
    sim, steps = _steps(n)
    rec = Recorder(3, capacity=capacity)
    expected: list[int] = []  # the rule: when full, every second row of the older half goes
    for st in steps:
        if len(expected) == capacity:
            half = capacity // 2
            expected = expected[:half:2] + expected[half:]
        expected.append(st.k)
        rec.append(st, sim.s_star)
    assert np.array_equal(rec.series("k"), expected) and rec.decimated == n - len(expected)
    by_k = {st.k: st for st in steps}
    assert np.array_equal(rec.series("error_norm"), [by_k[k].error_norm for k in expected])
    assert np.array_equal(rec.series("cond"), [float(by_k[k].control.pinv.cond) for k in expected])
