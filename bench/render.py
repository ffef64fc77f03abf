"""Renderer benchmark (issue 3): ms per frame to render and to JPEG-encode, median of repeated runs.

Cases: the paper scenario's 3 lines, and 10 lines, at 800x800 and 1600x1600 (K scaled so the
mirror fills the image alike), with every overlay on (full conics, desired conics, fitted conics
and 50 noisy points per line, a 500-step feature trail with ghost conics, legend, status text).
The static background is cached, as in the app; the first (uncached) frame is reported apart.
"figure" is :data:`FIGURE_STYLE` (8 ghost conics per line along the run, for still figures).
"image feats" is one :func:`measure_features_from_image` call (render lines-only + extract + fit).
OpenCV runs on one thread (``cv2.setNumThreads(1)``): the target is <= 10 ms render + encode at
800x800 with 3 lines on one core. Prints figures only.

``--memory``: instead, the peak RSS of ``python -m paraservo_viz render`` (a subprocess, its own
``ru_maxrss`` through ``os.wait4``) of a camera of 2048, 4096 and 8192 (the largest image size a
scenario may have) pixels square, with the static background and the omni image; the target is
~1 GB at 8192 x 8192 (before banded shading: 4.4 GB). Memory does not depend on the machine's load.

Run: ``python bench/render.py [--repeats 200] [--memory]``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

from paraservo_viz import ParaCatadioptricCamera, Scenario, simulate
from paraservo_viz.core.camera import HORIZON_RADIUS_PX
from paraservo_viz.core.lines import Lines, normalize_pluecker
from paraservo_viz.core.se3 import pose_to_matrix
from paraservo_viz.imaging.draw import encode_jpeg
from paraservo_viz.imaging.image_features import measure_features_from_image
from paraservo_viz.imaging.omni import format_status, render_image
from paraservo_viz.imaging.style import FIGURE_STYLE, RenderStyle
from paraservo_viz.sensors.noise import measure_features


def camera_for(size: int, p: float = 0.025) -> ParaCatadioptricCamera:
    """The default camera with K scaled to an image of ``size`` x ``size`` pixels."""
    f = HORIZON_RADIUS_PX * size / 800.0 / (2.0 * p)
    c = (size - 1) / 2.0
    return ParaCatadioptricCamera(p=p, K=np.array([[f, 0.0, c], [0.0, f, c], [0.0, 0.0, 1.0]]), image_size=(size, size))


def ten_lines(base: Scenario) -> Lines:
    """The paper's 3 lines plus 7 more around them (seeded)."""
    rng = np.random.default_rng(3)
    u = rng.normal(size=(7, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    P = rng.uniform(-0.6, 0.6, size=(7, 3)) * np.array([1.0, 1.0, 0.3])
    n, u, _ = normalize_pluecker(np.concatenate([base.lines.n, np.cross(P, u)]), np.concatenate([base.lines.u, u]))
    return Lines(n=n, u=u)


def median_ms(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)


def bench_case(
    n_lines: int, size: int, repeats: int, style: RenderStyle = RenderStyle()
) -> tuple[float, float, float, float]:
    paper = Scenario.paper()
    lines = paper.lines if n_lines == 3 else ten_lines(paper)
    sc = paper.replace(lines=lines, camera=camera_for(size))
    cam = sc.camera
    traj = simulate(sc, steps=500)
    cMo = pose_to_matrix(traj.pose[120])
    n_c, u_c = lines.in_camera(cMo)
    desired = lines.in_camera(pose_to_matrix(sc.desired_pose))
    meas = measure_features(cam, n_c, u_c, 1.0, np.random.default_rng(0), 50)
    trails = traj.s.reshape(len(traj), len(lines), 2)
    status = format_status(120, float(traj.error_norm[120]), float(traj.cond[120]))

    def render() -> np.ndarray:
        return render_image(
            cam, (n_c, u_c), style=style, desired=desired, measurement=meas, feature_trails=trails, status_text=status
        )

    t0 = time.perf_counter()
    img = render()
    first = 1e3 * (time.perf_counter() - t0)
    r = median_ms(render, repeats)
    e = median_ms(lambda: encode_jpeg(img, 80), repeats)
    m = median_ms(
        lambda: measure_features_from_image(cam, n_c, u_c, np.random.default_rng(1), noise_px=1.0), max(repeats // 4, 5)
    )
    return first, r, e, m


def render_memory(sizes: tuple[int, ...] = (2048, 4096, 8192)) -> None:
    """Peak RSS of the ``render`` command per image size (a scenario file with that camera)."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    from peak_rss import peak_rss_mb

    from paraservo_viz.scenario.scenario_file import save_scenario

    print(f"{'image':>9} | {'peak RSS':>9} {'RGB image':>9} | wall")
    with tempfile.TemporaryDirectory() as folder:
        for size in sizes:
            scenario = Path(folder) / f"s{size}.json"
            save_scenario(Scenario.paper().replace(camera=camera_for(size), name=f"{size}px"), scenario)
            cmd = [sys.executable, "-m", "paraservo_viz", "render", "--scenario", str(scenario)]
            t0 = time.perf_counter()
            code, peak, err = peak_rss_mb([*cmd, "--out", str(Path(folder) / "omni.png")])
            wall = time.perf_counter() - t0
            status = "" if code == 0 else f"  exit {code}: {err.strip()[-200:]}"
            rgb = 3 * size * size / 2**20
            print(f"{size:>4}x{size:<4} | {peak:>5.0f} MiB {rgb:>5.0f} MiB | {wall:.1f} s{status}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=200)
    ap.add_argument("--memory", action="store_true", help="peak RSS of the render command up to 8192x8192")
    args = ap.parse_args()
    if args.memory:
        render_memory()
        return
    cv2.setNumThreads(1)
    print(f"OpenCV {cv2.__version__}, 1 thread, median of {args.repeats} runs")
    print(
        f"{'lines':>5} {'image':>9} {'style':>7} | {'1st frame':>9} {'render':>8} {'jpeg q80':>8} {'render+jpeg':>11} | {'image feats':>11}"
    )
    cases = [(3, 800, "default"), (10, 800, "default"), (3, 1600, "default"), (10, 1600, "default"), (3, 800, "figure")]
    for n_lines, size, name in cases:
        style = FIGURE_STYLE if name == "figure" else RenderStyle()
        first, r, e, m = bench_case(n_lines, size, args.repeats, style)
        print(
            f"{n_lines:>5} {size:>4}x{size:<4} {name:>7} | {first:8.2f}  {r:7.2f}  {e:7.2f}  {r + e:10.2f}  | {m:10.2f}   (ms)"
        )


if __name__ == "__main__":
    main()
