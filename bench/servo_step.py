"""Servo-iteration cost: features + L + control law + pose update, for 3, 10 and 100 lines.

Prints microseconds per iteration (best of several repeats) and the same figure as a ratio to
the cost of one 6x6 SVD on this machine (the law's own irreducible kernel), which stays
comparable when the machine is loaded; then the wall time of the paper scenario to convergence.
Targets (issue 2): <= 50 us per iteration for 3 lines; full paper run <= 0.1 s. The xi column
(issue 12): the same scenario with the camera ``UnifiedCamera(xi)`` (the paper's image scale, its
default field; "para" is the paper's ParaCatadioptricCamera); target: no slower than "para".
Run: python bench/servo_step.py
"""

from __future__ import annotations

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


if __name__ == "__main__":
    main()
