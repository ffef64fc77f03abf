"""The live session ends its runs where simulate() does: the same step, the same stop reason (one
set of stop rules, paraservo_viz.sim.stop_rules), for each end of a run; then Run continues."""

from pathlib import Path

import numpy as np
import pytest

from paraservo_viz import ControlLaw, load_scenario, simulate
from paraservo_viz.live.session import ServoSession

ROBOT = Path(__file__).resolve().parents[2] / "assets" / "robot_scenario.json"


def run_session(sc, limit=20000):
    """Step a session until it stops itself (as the loop does, one step at a time)."""
    s = ServoSession(sc)
    for _ in range(limit):
        s.step()
        if s.state().stop_reason is not None:
            break
    return s


def _paper(paper, **changes):
    return paper.replace(**changes)


CASES = {
    "converged": lambda p: (p.replace(noise_px=0.0), p.replace(noise_px=0.0)),
    # the app settles every noisy run: the CLI's --settle
    "settled": lambda p: (p, p.replace(settle=True)),
    "max steps": lambda p: (p.replace(noise_px=0.0, max_steps=150), p.replace(noise_px=0.0, max_steps=150)),
    "diverging": lambda p: (
        p.replace(noise_px=0.0, control=ControlLaw(gain=120.0)),
        p.replace(noise_px=0.0, control=ControlLaw(gain=120.0)),
    ),
    "robot converged": lambda p: (load_scenario(ROBOT), load_scenario(ROBOT)),
}


@pytest.mark.parametrize("case", list(CASES))
def test_the_session_stops_where_simulate_stops(paper, case):
    live, batch = CASES[case](paper)
    tr = simulate(batch)
    s = run_session(live)
    st = s.state()
    kind = case.split()[-1] if case != "max steps" else "max steps"
    assert st.stop_kind == kind, st.stop_reason
    assert st.stop_reason == tr.stop_reason
    assert not st.running and st.k == len(tr) and st.message == "paused: " + tr.stop_reason.split(" at step ")[0]
    np.testing.assert_array_equal(s.trajectory().error_norm, tr.error_norm)  # the same steps, bit for bit
    np.testing.assert_array_equal(st.cMo, s._sim.cMo)
    assert s.trajectory().stop_reason == tr.stop_reason  # the exports carry it
    if case == "robot converged":
        assert len(tr) < 5000 and tr.error_norm[-1] < 1e-9  # at its tolerance, not on to 17 692 steps
    if case == "settled":
        assert len(tr) < paper.max_steps


def test_run_again_continues_with_a_note(paper):
    s = run_session(paper.replace(noise_px=0.0, max_steps=100))
    k = s.state().k
    assert s.state().stop_kind == "max steps" and k == 100
    s.run()  # the loop is not started: run() only arms it
    st = s.state()
    assert st.running and st.stop_reason is None and st.message is None
    assert f"step {k}: Run: continued after reached 100 steps" in s.trajectory().events
    for _ in range(100):
        s._step_locked()
    assert s.state().stop_kind == "max steps" and s.state().k == 200  # a new budget from there


def test_a_converged_run_continued_goes_on_until_it_converges_again(paper):
    s = run_session(paper.replace(noise_px=0.0))
    k = s.state().k
    assert s.state().stop_kind == "converged"
    s.step()  # on from the stop: |e| is already below the tolerance, that does not stop it again
    assert s.state().k == k + 1 and s.state().stop_reason is None
    s.update(desired_pose=np.array([0.1, 0.1, 1.15, 0.39, 0.39, 0.39]))  # a new target: converges anew
    for _ in range(5000):
        s.step()
        if s.state().stop_reason:
            break
    assert s.state().stop_kind == "converged" and s.state().k > k + 100


def test_a_target_that_cannot_be_reached_pauses_and_a_good_one_recovers(paper):
    """t* z = 999 m (rank(L*) = 3 there) pauses the run before the camera moves, whatever sets it;
    "desired = paper r_d" (any good target) clears the pause and the run goes on."""
    s = ServoSession(paper.replace(noise_px=0.0))
    s.run()
    far = np.array(paper.desired_pose)
    far[2] = 999.0
    s.update(desired_pose=far)
    st = s.state()
    assert not st.running and st.stop_kind == "unreachable"
    assert st.message.startswith("paused: target unreachable: rank(L*) = 3 < 6 at the desired pose")
    assert s.trajectory().stop_reason == st.stop_reason
    s.run()  # still unreachable: paused again at once
    assert not s.state().running and s.state().stop_kind == "unreachable"
    s.update(desired_pose=np.array(paper.desired_pose))
    st = s.state()
    assert st.message is None and st.stop_reason is None and st.running  # Run was asked: it runs
    for _ in range(4000):
        s._step_locked()
        if s.state().stop_reason:
            break
    assert s.state().stop_kind == "converged"


def test_a_gizmo_dragged_through_a_bad_pose_goes_on_running(paper):
    s = ServoSession(paper.replace(noise_px=0.0))
    s.run()
    far = np.array(paper.desired_pose)
    far[2] = 999.0
    s.update(desired_pose=far)
    assert not s.state().running
    s.update(desired_pose=np.array(paper.desired_pose))
    assert s.state().running and s.state().message is None


def test_a_scenario_with_such_a_target_loads_paused(paper):
    far = np.array(paper.desired_pose)
    far[2] = 999.0
    s = ServoSession(paper.replace(noise_px=0.0, desired_pose=far))
    assert s.state().stop_kind == "unreachable" and not s.state().running


def test_a_settled_run_continued_watches_its_noise_floor_and_run_ends_false_never_ends(paper):
    s = run_session(paper)
    k = s.state().k
    assert s.state().stop_kind == "settled"
    s.run()
    for _ in range(2000):  # several settle windows (300 steps): no settle rule after Run
        s._step_locked()
    assert s.state().running and s.state().k == k + 2000
    endless = ServoSession(paper.replace(noise_px=0.0, max_steps=50), run_ends=False)
    for _ in range(3000):  # past its max steps and its convergence
        endless.step()
    st = endless.state()
    assert st.stop_reason is None and st.message is None and st.last.error_norm < 1e-9
