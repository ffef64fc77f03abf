"""Moving-edge tracker cost (paraservo_viz.imaging.tracker): milliseconds per line per frame at
800 x 800, for several line counts, on analytic step-edge images (blur 1 px, noise 2 grey levels)
of the paper's camera and of a distorted unified camera.

Prints the time per frame (best of several repeats), per line, and the per-line figure as a
multiple of one 6x6 SVD on this machine (comparable when the machine is loaded). Target (issue 21):
<= 1 ms per line per frame.
Run: python bench/tracker.py
"""

from __future__ import annotations

import timeit

import numpy as np

from paraservo_viz import Scenario
from paraservo_viz.core.se3 import cross, pose_to_matrix
from paraservo_viz.core.unified import UnifiedCamera
from paraservo_viz.imaging.tracker import LineTracker
from paraservo_viz.imaging.tracker_synth import PixelRays, edge_image

LINE_COUNTS = (1, 3, 10, 30)


def random_lines(count: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """``count`` lines 0.3-1 m from the mirror, below it (camera frame), each with a visible image."""
    rng = np.random.default_rng(seed)
    u = rng.normal(size=(count, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    P = rng.normal(size=(count, 3)) * 0.4 + [0.0, 0.0, -0.5]
    return cross(P, u), u


def main() -> None:
    svd_us = (
        min(
            timeit.repeat(
                lambda a=np.random.default_rng(0).normal(size=(6, 6)): np.linalg.svd(a), number=5000, repeat=5
            )
        )
        / 5000
        * 1e6
    )
    print(f"reference: one 6x6 SVD = {svd_us:.1f} us\n")
    paper = Scenario.paper()
    cameras = {
        "paracatadioptric": paper.camera,
        "unified xi 0.9 + distortion": UnifiedCamera(0.9, distortion=(-0.05, 0.01, 0.001, -0.001)),
    }
    print(f"{'camera':>28} {'lines':>6} {'ms/frame':>9} {'ms/line':>8} {'x SVD/line':>11} {'good sites/line':>16}")
    for name, cam in cameras.items():
        rays = PixelRays(cam, 1)
        for count in LINE_COUNTS:
            if count == 3:
                n, u = paper.lines.in_camera(pose_to_matrix(paper.initial_pose)[None])
                n, u = n[0], u[0]
            else:
                n, u = random_lines(count, count)
            contrast = np.where(np.arange(count) % 2 == 0, 40.0, -40.0)
            img = edge_image(rays, n, contrast, base=100, blur_px=1.0, noise=2.0)
            tracker = LineTracker.from_model(cam, n, u)
            frame = tracker.track(img)
            repeats = 30 if count < 10 else 10
            best = min(timeit.repeat(lambda t=tracker, im=img: t.track(im), number=repeats, repeat=3)) / repeats
            ms = best * 1e3
            print(
                f"{name:>28} {count:>6} {ms:>9.2f} {ms / count:>8.3f} {best / count / (svd_us * 1e-6):>11.0f} "
                f"{np.mean(frame.good):>16.0f}"
            )


if __name__ == "__main__":
    main()
