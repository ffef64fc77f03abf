"""Moving-edge tracker cost (paraservo_viz.imaging.tracker): milliseconds per line per frame at
800 x 800, for several line counts, on analytic step-edge images (blur 1 px, noise 2 grey levels)
of the paper's camera and of a distorted unified camera.

Prints the time per frame (best of several repeats), per line, and the per-line figure as a
multiple of one 6x6 SVD on this machine (comparable when the machine is loaded). Target (issue 21):
<= 1 ms per line per frame.

``--accuracy``: tracked vs model features in the renderer's camera images of the paper's scenario
(auto scene, 800 x 800) at imaging noise 0, 2, 5 grey levels and blur 0, 1, 2 px: the RMS pixel
distance of each true arc's points to the tracked line's image, over the three lines at the
initial and desired poses.
``--servo``: the paper's scenario (800 x 800, auto scene, the scenario's camera-like imaging
defaults) servoed from tracked features against analytic features with the paper's 1 px noise,
both with the settled stop rule: steps, final |e| and pose errors, wall time.
Run: python bench/tracker.py [--accuracy] [--servo]
"""

from __future__ import annotations

import argparse
import time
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


def svd_reference() -> float:
    """One 6x6 SVD [us], best of 5 x 2000."""
    a = np.random.default_rng(0).normal(size=(6, 6))
    return min(timeit.repeat(lambda: np.linalg.svd(a), number=2000, repeat=5)) / 2000 * 1e6


def main() -> None:
    svd_us = svd_reference()
    print(f"reference: one 6x6 SVD = {svd_us:.1f} us (x SVD: against the SVD re-measured after each row)\n")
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
            svd_us = svd_reference()  # beside each row: the machine's load varies
            print(
                f"{name:>28} {count:>6} {ms:>9.2f} {ms / count:>8.3f} {best / count / (svd_us * 1e-6):>11.0f} "
                f"{np.mean(frame.good):>16.0f}"
            )


def accuracy() -> None:
    from paraservo_viz.core.arcs import sample_visible_arc
    from paraservo_viz.imaging.camera_image import CameraRenderer
    from paraservo_viz.imaging.image_features import conic_distance_px
    from paraservo_viz.scenario.imaging_config import ImagingConfig

    sc = Scenario.paper()
    print("\ntracked vs model features, RMS px over the 3 lines at the initial and desired poses")
    print(f"{'noise':>6} {'blur px':>8} {'RMS px':>8} {'max line px':>12}")
    for noise in (0.0, 2.0, 5.0):
        for blur in (0.0, 1.0, 2.0):
            renderer = CameraRenderer(sc, imaging=ImagingConfig(noise=noise, blur_px=blur, vignetting=0.0, seed=1))
            errors = []
            for pose in (sc.initial_pose, sc.desired_pose):
                cMo = pose_to_matrix(pose)
                n, u = sc.lines.in_camera(cMo[None])
                tracker = LineTracker.from_model(sc.camera, n[0], u[0])
                for k in range(3):  # the first frame learns the polarity and the contrasts
                    frame = tracker.track(renderer.render(cMo, frame=k))
                arc, mask = sample_visible_arc(sc.camera, n[0], u[0], 200)
                errors += [conic_distance_px(sc.camera, frame.n[i], arc[i][mask[i]]) for i in range(3)]
            per_line = [float(np.sqrt(np.mean(e**2))) for e in errors]
            print(
                f"{noise:>6g} {blur:>8g} {np.sqrt(np.mean(np.concatenate(errors) ** 2)):>8.3f} {max(per_line):>12.3f}"
            )


def servo() -> None:
    from paraservo_viz import make_sensor, simulate

    paper = Scenario.paper().replace(settle=True)
    print("\nthe paper's scenario, settled stop rule")
    for label, sc in (
        ("analytic, 1 px noise", paper),
        ("tracked (camera images)", paper.replace(feature_source="tracked")),
    ):
        t0 = time.perf_counter()
        tr = simulate(sc, sensor=make_sensor(sc))
        wall = time.perf_counter() - t0
        s = tr.summary()
        print(
            f"{label:>24}: {s['steps']} steps, {s['stop_reason']}, final |e| = {s['final_error_norm']:.3g} 1/m, "
            f"{s['translation_error_m'] * 1e3:.2f} mm, {np.degrees(s['rotation_error_rad']):.3f} deg, {wall:.1f} s"
        )


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--accuracy", action="store_true")
    parser.add_argument("--servo", action="store_true")
    args = parser.parse_args()
    if args.accuracy:
        accuracy()
    if args.servo:
        servo()
    if not (args.accuracy or args.servo):
        main()
