"""What the settled stop rule (scenario key stop.settle, ``--settle``) buys a noisy sweep: the same
noisy basin-like sweep (the paper's scenario, 1 px noise, random starts, 5000 steps at most) run
in this process with and without the rule: wall time, the ratio, mean steps per run, success
rate, median and 95th-percentile final translation error (the rule must not cost accuracy), and
the statuses. The ratio is the figure to compare across machines.
Run: python bench/settle.py [--runs 512] [--steps 5000] [--noise 1]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from paraservo_viz import Scenario
from paraservo_viz.studies.batch import STATUS_NAMES
from paraservo_viz.studies.executors import InlineExecutor
from paraservo_viz.studies.sweep import SweepDesign, run_sweep


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=512)
    ap.add_argument("--steps", type=int, default=5000)
    ap.add_argument("--noise", type=float, default=1.0)
    a = ap.parse_args()
    design = SweepDesign(samples=a.runs, steps=a.steps, noises=(a.noise,), chunk=a.runs)
    print(f"{a.runs} runs, {a.noise:g} px noise, at most {a.steps} steps; load {os.getloadavg()[0]:.2f}\n")
    print(f"{'rule':10} {'s':>7} {'mean steps':>11} {'success':>8} {'median te [m]':>14} {'p95 te [m]':>11}  statuses")
    times = {}
    for label, settle in (("off", False), ("settle", True)):
        sc = Scenario.paper().replace(settle=settle)
        t0 = time.perf_counter()
        t = run_sweep(sc, design, InlineExecutor()).table
        times[label] = time.perf_counter() - t0
        te = t["translation_error_m"]
        statuses = {STATUS_NAMES[int(s)]: int(np.count_nonzero(t["status"] == s)) for s in np.unique(t["status"])}
        print(
            f"{label:10} {times[label]:7.2f} {t['steps'].mean():11.0f} {t['success'].mean():8.1%} "
            f"{np.median(te):14.2e} {np.percentile(te, 95):11.2e}  {statuses}"
        )
    print(f"\nwith the rule: {times['off'] / times['settle']:.2f}x faster")


if __name__ == "__main__":
    main()
