"""Batched simulator throughput: microseconds per scenario-iteration for 3 lines at B = 1, 100,
1000, 10000 (omni camera, current L, noise-free, nobody stopping), the same as a fraction of one
6x6 SVD on this machine (robust to load, as in servo_step.py), and the ratio to the
single-scenario Simulator's iteration. Target (issue 14): <= 0.5 us per scenario-iteration per
core at B >= 1000 (issue 6: 1 us; ViSP's C++ loop takes about 7 us per iteration for 4 lines);
issue 22: <= 0.25 us at B = 10000.
Last, the same for noisy runs (1 px) at B = 1000 against the single noisy step.

Two figures per B: the steady state, ``(t(k2 steps) - t(k1 steps)) / ((k2 - k1) B)`` in CPU time of
this process (best of 5; what a long sweep pays per step, independent of the other processes on a
shared machine), and one whole call of k2 steps in wall time (setup included). The load average
is printed: on a loaded machine the wall figures grow, the CPU figures much less.
Run: python bench/batch.py
"""

from __future__ import annotations

import os
import time
import timeit

import numpy as np

from paraservo_viz import Scenario, Simulator
from paraservo_viz.studies.batch import CHUNK, random_initial_poses, simulate_batch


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
    print(f"reference: one 6x6 SVD = {svd_us:.1f} us; single Simulator.step: {single:.1f} us/iteration")
    print(f"load average: {' '.join(f'{x:.2f}' for x in os.getloadavg())} ({os.cpu_count()} cores); CHUNK = {CHUNK}\n")
    print(
        f"{'B':>7} {'steps':>9} {'steady us/scen-it (CPU)':>24} {'x SVD':>7} {'vs single':>10} {'whole call us/scen-it (wall)':>29}"
    )
    for B in (1, 100, 1000, 10000):
        poses, _, _ = random_initial_poses(sc.desired_pose, B, 0.2, 0.3, np.random.default_rng(0))
        k1, k2 = (10, 60) if B >= 1000 else (20, 220)
        steady, wall = np.inf, np.inf
        for _ in range(5):
            t0 = time.process_time()
            simulate_batch(sc, poses, steps=k1)
            t1, w1 = time.process_time(), time.perf_counter()
            simulate_batch(sc, poses, steps=k2)
            t2, w2 = time.process_time(), time.perf_counter()
            steady = min(steady, ((t2 - t1) - (t1 - t0)) / ((k2 - k1) * B) * 1e6)
            wall = min(wall, (w2 - w1) / (k2 * B) * 1e6)
        print(
            f"{B:>7} {f'{k1}->{k2}':>9} {steady:>24.3f} {steady / svd_us:>7.3f} {single / steady:>9.1f}x {wall:>29.3f}"
            + ("   (target <= 0.25)" if B == 10000 else "")
        )

    # noisy runs (1 px, the batched noise model: points on each arc, noise, constrained fit)
    noisy = sc.replace(noise_px=1.0)
    B, (k1, k2) = 1000, (2, 12)
    poses, _, _ = random_initial_poses(sc.desired_pose, B, 0.2, 0.3, np.random.default_rng(0))
    seeds = np.arange(B)
    steady = np.inf
    for _ in range(3):
        t0 = time.process_time()
        simulate_batch(noisy, poses, steps=k1, seeds=seeds)
        t1 = time.process_time()
        simulate_batch(noisy, poses, steps=k2, seeds=seeds)
        t2 = time.process_time()
        steady = min(steady, ((t2 - t1) - (t1 - t0)) / ((k2 - k1) * B) * 1e6)
    noisy_single = min(timeit.repeat(Simulator(noisy).step, number=200, repeat=3)) / 200 * 1e6
    print(
        f"\n1 px noise, B = {B}: {steady:.1f} us per scenario-iteration (CPU), "
        f"{noisy_single / steady:.1f}x the single noisy Simulator.step ({noisy_single:.0f} us)"
    )


if __name__ == "__main__":
    main()
