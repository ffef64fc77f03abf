"""Cost of features measured from the image (issue 11): per measurement, and the paper run.

1. **ms per measurement** (:func:`measure_features_from_image`: render the 800x800 lines-only
   image, find the line pixels, RANSAC + constrained fit, for the paper's 3 lines), noise 0 and
   1 px, best of ``--repeat`` over 11 poses along the paper's approach (median over the poses),
   split into render / pixels / fit.
2. **The paper run** ``python -m paraservo_viz simulate --features image --json`` as a
   subprocess: wall and CPU time (user + system; less sensitive to other processes' load), its
   peak RSS (``resource.getrusage(RUSAGE_CHILDREN).ru_maxrss``, the only child this script
   waits for), steps, stop reason and final pose error.
3. **Memory per step of the image sensor's output**: the bytes of one step's :class:`Measurement`
   (its inlier pixels + mask), and that times the run's steps: what a run that kept every
   :class:`~paraservo_viz.sim.Step` (as ``simulate`` did before its columnar recording) would hold.

Run: ``python bench/image_features.py [--repeat 20] [--no-run]``. Prints figures only.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time
import timeit

import numpy as np

from paraservo_viz import Scenario, simulate
from paraservo_viz.core.se3 import pose_to_matrix
from paraservo_viz.imaging.image_features import ExtractionConfig, measure_features_from_image, measure_image
from paraservo_viz.imaging.omni import render_lines_only


def best_ms(fn, repeat: int) -> float:
    return min(timeit.repeat(fn, number=1, repeat=repeat)) * 1e3


def pose_figures(cam, n, u, noise: float, rng: np.random.Generator, repeat: int) -> tuple[float, float, float, float]:
    """At one pose: ms of a whole measurement, of the render alone, of pixels + fit alone; pixels a line."""
    cfg = ExtractionConfig()
    cfg = ExtractionConfig(inlier_px=cfg.inlier_px + noise, search_band_px=cfg.search_band_px + noise)
    img = render_lines_only(cam, n, u, jitter_px=noise, rng=rng)
    total = best_ms(lambda: measure_features_from_image(cam, n, u, rng, noise_px=noise), repeat)
    render = best_ms(lambda: render_lines_only(cam, n, u, jitter_px=noise, rng=rng), repeat)
    extract = best_ms(lambda: measure_image(cam, img, n, rng, config=cfg), repeat)
    return total, render, extract, float(measure_image(cam, img, n, rng, config=cfg).mask.sum(1).mean())


def per_measurement(repeat: int) -> None:
    paper = Scenario.paper()
    cam = paper.camera
    traj = simulate(paper.replace(noise_px=0.0), steps=400)
    poses = [pose_to_matrix(p) for p in traj.pose[::40]] + [pose_to_matrix(paper.desired_pose)]
    rng = np.random.default_rng(0)
    print(f"{'noise px':>8} {'ms/measurement':>15} {'max':>7} {'render':>7} {'pixels+fit':>11} {'pixels/line':>12}")
    for noise in (0.0, 1.0):
        rows = np.array([pose_figures(cam, *paper.lines.in_camera(cMo), noise, rng, repeat) for cMo in poses])
        total, render, extract, count = rows.T
        print(
            f"{noise:>8.0f} {np.median(total):>15.2f} {np.max(total):>7.2f} {np.median(render):>7.2f}"
            f" {np.median(extract):>11.2f} {np.median(count):>12.0f}"
        )


def paper_run() -> int:
    cmd = [sys.executable, "-m", "paraservo_viz", "simulate", "--features", "image", "--json"]
    t0 = time.perf_counter()
    done = subprocess.run(cmd, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    peak_mb = usage.ru_maxrss / 1024.0  # KiB on Linux
    cpu = usage.ru_utime + usage.ru_stime
    if done.returncode != 0:
        print(f"paper run failed (exit {done.returncode}): {done.stderr.strip()[-300:]}")
        return 0
    s = json.loads(done.stdout.strip().splitlines()[-1])
    print(
        f"paper run, --features image: {wall:.1f} s wall ({cpu:.1f} s CPU), peak RSS {peak_mb:.0f} MB, {s['steps']} steps "
        f"({s['stop_reason']}), final pose error {s['translation_error_m'] * 1e3:.3f} mm / "
        f"{np.degrees(s['rotation_error_rad']):.4f} deg"
    )
    return int(s["steps"])


def held_per_step(steps: int) -> None:
    paper = Scenario.paper()
    n, u = paper.lines.in_camera(pose_to_matrix(paper.initial_pose))
    m = measure_features_from_image(paper.camera, n, u, np.random.default_rng(0), noise_px=paper.noise_px)
    kb = (m.pixels.nbytes + m.mask.nbytes + m.s.nbytes + m.n_hat.nbytes) / 1024.0
    line = f"Measurement of one step: {kb:.1f} KB (pixels {m.pixels.shape} {m.pixels.dtype}: {m.pixels.nbytes / 1024:.1f} KB)"
    if steps:
        line += f"; x {steps} steps = {kb * steps / 1024:.0f} MB if a run keeps every step's Measurement"
    print(line)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=20, help="timings per pose (best kept)")
    ap.add_argument("--no-run", action="store_true", help="skip the paper run (subprocess)")
    args = ap.parse_args()
    per_measurement(max(args.repeat, 1))
    print()
    steps = 0 if args.no_run else paper_run()
    held_per_step(steps)


if __name__ == "__main__":
    main()
