"""An arm (and so a robot scenario) crosses process boundaries: pickled as its fields, its derived
values and generated kernel rebuilt on unpickling; a run in a spawned worker is the local run."""

import multiprocessing
import pickle
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from paraservo_viz import simulate
from paraservo_viz.scenario.scenario_file import load_scenario

EXAMPLE = Path(__file__).resolve().parents[2] / "assets" / "robot_scenario.json"


def _final(scenario):
    tr = simulate(scenario)
    return tr.final_pose, tr.q[-1], len(tr)


def test_a_robot_scenario_pickles_and_runs_the_same_in_a_worker():
    sc = load_scenario(EXAMPLE).replace(max_steps=200)
    copy = pickle.loads(pickle.dumps(sc))
    assert copy.robot.arm is not sc.robot.arm and np.array_equal(copy.robot.arm.eMc, sc.robot.arm.eMc)
    local = _final(sc)
    again = _final(copy)
    assert np.array_equal(local[0], again[0]) and np.array_equal(local[1], again[1]) and local[2] == again[2] == 200
    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as pool:
        remote = pool.submit(_final, sc).result(timeout=120)
    assert np.array_equal(local[0], remote[0]) and np.array_equal(local[1], remote[1]) and remote[2] == 200
