"""Figure benchmark (issue 13): seconds to draw the run figure of a 2000-step run (Fig. 4, Fig. 5,
|e|, pose error) and write it as PNG, PDF and SVG; the basin figures; the omni figure.
Target: the run figure under 2 s. Prints a table; run ``python bench/figures.py``."""

from __future__ import annotations

import argparse
import time

from paraservo_viz import Scenario, pose_to_matrix, simulate
from paraservo_viz.imaging.basin_figures import heatmaps, rate_curves
from paraservo_viz.imaging.figures import RunData, RunInfo, figure_bytes, run_figure
from paraservo_viz.imaging.omni_figure import omni_figure
from paraservo_viz.studies.basin import BasinConfig, run_basin


def best(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    sc = Scenario.paper().replace(max_steps=2000)
    tr = simulate(sc)
    run, info = RunData.from_trajectory(tr), RunInfo.from_scenario(sc, tr.stop_reason)
    fig = run_figure(run, info)
    rows = [("run figure, build (6 axes, 2000 steps)", best(lambda: run_figure(run, info), args.repeats))]
    for fmt in ("png", "pdf", "svg"):
        rows.append((f"run figure, write {fmt.upper()}", best(lambda f=fmt: figure_bytes(fig, f), args.repeats)))
    rows.append(
        (
            "run figure, build + PNG + PDF + SVG",
            best(
                lambda: [figure_bytes(f, k) for f in [run_figure(run, info)] for k in ("png", "pdf", "svg")],
                args.repeats,
            ),
        )
    )
    res = run_basin(sc.replace(noise_px=0.0), BasinConfig(samples=200, modes=("current", "mean"), steps=1500))
    rows.append(
        ("basin heat maps (4 panels), build + PNG", best(lambda: figure_bytes(heatmaps(res), "png"), args.repeats))
    )
    rows.append(("basin rate curves, build + PNG", best(lambda: figure_bytes(rate_curves(res), "png"), args.repeats)))
    cMo = pose_to_matrix(sc.initial_pose)
    rows.append(
        (
            "omni figure with trail, build + PDF",
            best(lambda: figure_bytes(omni_figure(sc, cMo, trajectory=tr), "pdf"), args.repeats),
        )
    )
    print(f"{'figure':46} {'seconds (best of ' + str(args.repeats) + ')':>22}")
    for name, s in rows:
        print(f"{name:46} {s:22.3f}")


if __name__ == "__main__":
    main()
