"""Camera-image renderer speed (issue 21: >= 20 images/s at 800 x 800 for up to 50 quads).

Prints, per scene and supersampling (1, the default 2, 4), the time per image (wall and this
process's CPU time, median of N) and images/s, for the full image (``render``: ideal radiance,
vignetting, blur, noise, 8 bits) at poses along the paper's servo run. Scenes: the paper's auto
scene (9 quads), the corridor of assets/scenes (5 quads covering most of the field), and a room of
6 walls with 44 random boxes' faces (50 quads). The machine may be loaded: the last column gives
the time as a multiple of one reference numpy pass (640 000 float multiply-adds), robust to load.

    python bench/camera_render.py [--frames 20]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from paraservo_viz import Scenario, simulate  # noqa: E402
from paraservo_viz.core.scene import Quad, Scene  # noqa: E402
from paraservo_viz.core.se3 import pose_to_matrix  # noqa: E402
from paraservo_viz.imaging.camera_image import CameraRenderer  # noqa: E402
from paraservo_viz.scenario import load_scenario  # noqa: E402
from paraservo_viz.scenario.imaging_config import ImagingConfig  # noqa: E402


def room_with_boxes(seed: int = 0) -> Scene:
    """6 walls of a 6 x 6 x 3 m room around the paper's camera, and 44 faces of random boxes."""
    rng = np.random.default_rng(seed)
    lo, hi = np.array([-3.0, -3.0, -2.0]), np.array([3.0, 3.0, 1.0])
    quads = []
    for axis in range(3):
        for side in (lo, hi):
            a, b = [k for k in range(3) if k != axis]
            c = np.zeros((4, 3))
            c[:, axis] = side[axis]
            for i, (sa, sb) in enumerate(((lo, lo), (hi, lo), (hi, hi), (lo, hi))):
                c[i, a], c[i, b] = sa[a], sb[b]
            quads.append(Quad(c, rng.uniform(0.4, 0.9), "noise", 1.0))
    while len(quads) < 50:
        centre = rng.uniform([-2, -2, -0.8], [2, 2, 0.8])
        half = rng.uniform(0.05, 0.3, 3)
        for axis in range(3):
            if len(quads) >= 50:
                break
            a, b = [k for k in range(3) if k != axis]
            c = np.tile(centre, (4, 1))
            c[:, axis] -= half[axis]
            for i, (sa, sb) in enumerate(((-1, -1), (1, -1), (1, 1), (-1, 1))):
                c[i, a] += sa * half[a]
                c[i, b] += sb * half[b]
            quads.append(Quad(c, rng.uniform(0.1, 0.9), ("checker", "uniform", "wood")[axis], 0.2))
    return Scene(tuple(quads), background=0.2)


def reference_pass() -> float:
    a, b = np.ones(640_000), np.full(640_000, 0.5)
    ts = []
    for _ in range(20):
        t = time.perf_counter()
        _ = a * b + a
        ts.append(time.perf_counter() - t)
    return statistics.median(ts)


def bench(name: str, sc: Scenario, poses: list[np.ndarray], frames: int, ref: float) -> None:
    for s in (1, 2, 4):
        r = CameraRenderer(sc, imaging=ImagingConfig(supersample=s))
        r.render(poses[0])
        wall, cpu = [], []
        for k in range(frames):
            t, c = time.perf_counter(), time.process_time()
            r.render(poses[k % len(poses)], frame=k)
            wall.append(time.perf_counter() - t)
            cpu.append(time.process_time() - c)
        w, c = statistics.median(wall), statistics.median(cpu)
        print(
            f"{name:<26} {len(r.scene.quads):>3} quads  supersample {s}:  {w * 1e3:6.1f} ms wall "
            f"({1 / w:5.1f} images/s), {c * 1e3:6.1f} ms CPU ({1 / c:5.1f}/s)  = {w / ref:6.0f} x reference pass"
        )


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--frames", type=int, default=20)
    args = p.parse_args()
    paper = Scenario.paper()
    traj = simulate(paper, steps=400)
    poses = [pose_to_matrix(traj.pose[k]) for k in range(0, 400, 40)]
    ref = reference_pass()
    print(f"reference pass (640k float multiply-add): {ref * 1e3:.2f} ms")
    bench("paper, auto scene", paper, poses, args.frames, ref)
    bench("paper, corridor", load_scenario(ROOT / "assets" / "scenes" / "paper_corridor.json"), poses, args.frames, ref)
    bench("room + boxes", paper.replace(scene=room_with_boxes()), poses, args.frames, ref)


if __name__ == "__main__":
    main()
