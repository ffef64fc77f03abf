"""Sweep throughput (issue 14): runs/s and scenario-iterations/s of one basin-like sweep (the paper's
scenario, omni camera, current L, noise-free, every run taking every step) on 1 and 2 local worker
processes and on a 2-worker Dask LocalCluster, the 1 -> 2 worker ratio (target >= 1.7x on an idle
machine: print the load average beside it), and the estimate for a 1M-run, 2000-step basin on N
cores from the measured per-core rate.
Run: python bench/sweep.py [--runs 8192] [--steps 500] [--chunk 2048]
"""

from __future__ import annotations

import argparse
import os
import time

from paraservo_viz import Scenario
from paraservo_viz.studies.executors import DaskExecutor, InlineExecutor, LocalExecutor, available_cores
from paraservo_viz.studies.sweep import SweepDesign, run_sweep


def timed(sc: Scenario, design: SweepDesign, make) -> float:
    ex = make()
    try:
        run_sweep(sc, SweepDesign(**{**design.to_dict(), "samples": 2 * design.chunk}), ex)  # warm the workers
        t0 = time.perf_counter()
        run_sweep(sc, design, ex)
        return time.perf_counter() - t0
    finally:
        ex.close()


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=8192)
    ap.add_argument("--steps", type=int, default=500)
    ap.add_argument("--chunk", type=int, default=2048)
    a = ap.parse_args()
    sc = Scenario.paper().replace(stop_tolerance=0.0)  # nobody stops: every run takes every step
    design = SweepDesign(samples=a.runs, steps=a.steps, chunk=a.chunk)
    print(f"{a.runs} runs x {a.steps} steps, chunks of {a.chunk}; {available_cores()} cores")
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}\n")
    print(f"{'executor':34} {'s':>7} {'runs/s':>9} {'scenario-it/s':>14} {'us/it/worker':>13}")
    rates = {}
    for label, workers, make in (
        ("1 process (inline)", 1, InlineExecutor),
        ("1 local worker process", 1, lambda: LocalExecutor(1)),
        ("2 local worker processes", 2, lambda: LocalExecutor(2)),
        ("Dask LocalCluster, 2 workers", 2, lambda: DaskExecutor("local", 2)),
    ):
        try:
            dt = timed(sc, design, make)
        except Exception as exc:  # dask missing: say so and go on
            print(f"{label:34} skipped: {exc}")
            continue
        it = a.runs * a.steps / dt
        rates[label] = it
        print(f"{label:34} {dt:7.2f} {a.runs / dt:9.0f} {it:14.3g} {workers / it * 1e6:13.3f}")
    one, two = rates.get("1 local worker process"), rates.get("2 local worker processes")
    load = " ".join(f"{x:.2f}" for x in os.getloadavg())
    if one and two:
        print(f"\n1 -> 2 local workers: {two / one:.2f}x (target >= 1.7x on an idle machine; load average {load})")
    if one:
        per_core = one  # scenario-iterations per second of one worker
        total = 1_000_000 * 2000
        print("\n1M-run basin of 2000 steps (every run taking every step; converged runs stop earlier):")
        for n in (1, 2, 8, 32, 128):
            print(f"  {n:4d} cores: {total / (per_core * n) / 60:8.1f} min")


if __name__ == "__main__":
    main()
