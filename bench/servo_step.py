"""Servo-iteration cost: features + L + control law + pose update, for 3, 10 and 100 lines.

Prints microseconds per iteration (best of several repeats) and the same figure as a ratio to
the cost of one 6x6 SVD on this machine (the law's own irreducible kernel), which stays
comparable when the machine is loaded; then the wall time of the paper scenario to convergence.
Targets (issue 2): <= 50 us per iteration for 3 lines; full paper run <= 0.1 s. The xi column
(issue 12): the same scenario with the camera ``UnifiedCamera(xi)`` (the paper's image scale, its
default field; "para" is the paper's ParaCatadioptricCamera); target: no slower than "para".
Issue 22: ``simulate``'s cost per step (recording and monitors included) against ``Simulator.step``
alone, measured in turns (so that the machine's load hits both alike; target <= 1.3x), and the
servo step against ViSP's C++ step (target <= 2x) when a ViSP build is given: ``PARASERVO_VISP_BENCH``
names an executable (e.g. a built ViSP example servoing a free camera from 3 lines with
vpSimulatorCamera) whose last output line ends with its microseconds per step; without it the
project's figure is printed alone.
Run: python bench/servo_step.py [PARASERVO_VISP_BENCH=/path/to/visp_step_bench]
"""

from __future__ import annotations

import os
import re
import subprocess
import time
import timeit

import numpy as np

from paraservo_viz import DegenerateGeometryError, Lines, Scenario, Simulator, simulate
from paraservo_viz.core.se3 import cross
from paraservo_viz.core.unified import unified_like

#: The cameras of the xi column: None = the paper's paracatadioptric camera. xi 0.8 is given a
#: 100 degree field (its default 90 degree rim is the horizon itself) so that the fast path applies.
XIS = (None, 0.3, 0.8, 1.0)


def best_us(fn, number: int, repeat: int = 5) -> float:
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number * 1e6


def scenario_with(n_lines: int) -> Scenario:
    """The paper's poses with n_lines random lines 0.5-2 m in front of the mirror."""
    paper = Scenario.paper()
    if n_lines == 3:
        return paper.replace(noise_px=0.0)
    rng = np.random.default_rng(n_lines)
    u = rng.normal(size=(n_lines, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    P = rng.normal(size=(n_lines, 3)) * 0.5 + [0, 0, -0.2]
    return paper.replace(lines=Lines(n=cross(P, u), u=u), noise_px=0.0)


def _camera(scenario: Scenario, xi: float):
    cam = unified_like(scenario.camera, xi)
    return cam if xi != 0.8 else type(cam)(xi, K=cam.K, image_size=cam.image_size, field_deg=100.0)


def main() -> None:
    svd_us = best_us(
        lambda a=np.random.default_rng(0).normal(size=(6, 6)): np.linalg.svd(a, full_matrices=False), 20000
    )
    print(f"reference: one 6x6 SVD = {svd_us:.1f} us\n")
    print(f"{'lines':>6} {'xi':>5} {'us/iteration':>14} {'x SVD':>8} {'noisy us/it':>12} {'fast path':>10}")
    for n_lines in (3, 10, 100):
        base = scenario_with(n_lines)
        for xi in XIS:
            sc = base if xi is None else base.replace(camera=_camera(base, xi))
            label = "para" if xi is None else f"{xi:g}"
            number = 2000 if n_lines < 100 else 500
            try:
                sim = Simulator(sc)
                clean = best_us(sim.step, number)
                noisy_sim = Simulator(sc.replace(noise_px=1.0))
                noisy = best_us(noisy_sim.step, max(number // 10, 50))
            except DegenerateGeometryError as exc:  # a random line leaves a narrow field
                print(f"{n_lines:>6} {label:>5}   n/a: {exc}")
                continue
            fast = "yes" if sim.fast_path is not None else "no"
            print(f"{n_lines:>6} {label:>5} {clean:>14.1f} {clean / svd_us:>8.1f} {noisy:>12.1f} {fast:>10}")
    print()
    paper = Scenario.paper()
    for label, sc in (("noise-free", paper.replace(noise_px=0.0)), ("1 px noise", paper.replace(max_steps=2000))):
        times = []
        for _ in range(3):
            t0 = time.perf_counter()
            tr = simulate(sc)
            times.append(time.perf_counter() - t0)
        te, re = tr.final_pose_error
        print(
            f"paper scenario, {label}: {len(tr)} steps in {min(times):.3f} s "
            f"({min(times) / len(tr) * 1e6:.1f} us/step incl. recording); final error {te:.2e} m, {re:.2e} rad"
        )
    print()
    simulate_vs_step()


def simulate_vs_step(rounds: int = 5) -> None:
    """CPU us per step of simulate (the noise-free paper run, 2407 steps, recording and monitors)
    and of Simulator.step alone, in turns; the ratio of each turn, and of the best of each. CPU
    time (``time.process_time``): on a shared machine the time this process ran, not the time it waited."""
    sc = Scenario.paper().replace(noise_px=0.0)
    ratios, sims, steps = [], [], []
    for _ in range(rounds):
        t0 = time.process_time()
        n = len(simulate(sc))
        per_sim = (time.process_time() - t0) / n * 1e6
        sim = Simulator(sc)
        t0 = time.process_time()
        for _ in range(n):  # the same steps from the same start
            sim.step()
        per_step = (time.process_time() - t0) / n * 1e6
        sims.append(per_sim)
        steps.append(per_step)
        ratios.append(per_sim / per_step)
    print(
        f"simulate {min(sims):.1f} CPU us/step vs Simulator.step {min(steps):.1f} us: {min(sims) / min(steps):.2f}x "
        f"(turns {min(ratios):.2f}-{max(ratios):.2f}x; target <= 1.3x; load {os.getloadavg()[0]:.1f})"
    )
    visp = os.environ.get("PARASERVO_VISP_BENCH")
    if not visp:
        print(f"servo step {min(steps):.1f} us (no ViSP build given: PARASERVO_VISP_BENCH unset; target <= 2x ViSP's)")
        return
    try:
        out = subprocess.run([visp], capture_output=True, text=True, timeout=300, check=True).stdout
        visp_us = float(re.findall(r"([0-9.]+(?:e-?[0-9]+)?)\s*(?:us)?\s*$", out.strip())[-1])
    except (OSError, subprocess.SubprocessError, IndexError, ValueError) as exc:
        print(f"ViSP bench {visp}: no figure ({type(exc).__name__})")
        return
    print(f"servo step {min(steps):.1f} us vs ViSP {visp_us:.1f} us: {min(steps) / visp_us:.2f}x (target <= 2x)")


if __name__ == "__main__":
    main()
