"""Batched simulator throughput: microseconds per scenario-iteration for 3 lines at B = 1, 100,
1000, 10000 (omni camera, current L, noise-free), the same as a fraction of one 6x6 SVD on this
machine (robust to load, as in servo_step.py), and the ratio to the single-scenario Simulator's
iteration. Target (issue 6): <= 1 us per scenario-iteration at B >= 1000 (ViSP's C++ loop takes
about 7 us per iteration for 4 lines).
Run: python bench/batch.py
"""

from __future__ import annotations

import time
import timeit

import numpy as np

from paraservo_viz import Scenario, Simulator
from paraservo_viz.sim.batch import random_initial_poses, simulate_batch


def main() -> None:
    svd_us = (
        min(
            timeit.repeat(
                lambda a=np.random.default_rng(0).normal(size=(6, 6)): np.linalg.svd(a, full_matrices=False),
                number=20000,
                repeat=5,
            )
        )
        / 20000
        * 1e6
    )
    sc = Scenario.paper().replace(noise_px=0.0, stop_tolerance=0.0)  # nobody stops: every run takes every step
    sim = Simulator(sc)
    single = min(timeit.repeat(sim.step, number=500, repeat=5)) / 500 * 1e6
    print(f"reference: one 6x6 SVD = {svd_us:.1f} us; single Simulator.step: {single:.1f} us/iteration\n")
    print(f"{'B':>7} {'steps':>6} {'us/scenario-iteration':>22} {'x SVD':>7} {'speed-up vs single':>19}")
    for B in (1, 100, 1000, 10000):
        poses, _, _ = random_initial_poses(sc.desired_pose, B, 0.2, 0.3, np.random.default_rng(0))
        steps = max(5, min(200, 20000 // B))
        best = np.inf
        for _ in range(3):
            t0 = time.perf_counter()
            simulate_batch(sc, poses, steps=steps)
            best = min(best, time.perf_counter() - t0)
        per = best / (B * steps) * 1e6
        print(f"{B:>7} {steps:>6} {per:>22.3f} {per / svd_us:>7.3f} {single / per:>18.1f}x")


if __name__ == "__main__":
    main()
