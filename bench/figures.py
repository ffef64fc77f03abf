"""Figure benchmark (issue 13): seconds to draw the run figure of a 2000-step run (Fig. 4, Fig. 5,
|e|, pose error) and write it as PNG, PDF and SVG; the basin figures; the omni figure; and (issue
22) the app's "figures PDF" of a 10 000-step recording (the run figure and the omni figure with
its trail, two pages, as ``app/figures_download.py`` builds it), in wall and CPU time.
Targets: the run figure under 2 s; the 10 000-step figures PDF <= 3 s. Prints a table; run
``python bench/figures.py``."""

from __future__ import annotations

import argparse
import os
import time

from paraservo_viz import Scenario, pose_to_matrix, simulate
from paraservo_viz.imaging.basin_figures import heatmaps, rate_curves
from paraservo_viz.imaging.figures import RunData, RunInfo, figure_bytes, pdf_pages, run_figure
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
    long_sc = sc.replace(max_steps=10_000, stop_tolerance=0.0, noise_px=0.5)  # noisy: |e| never settles to 0
    long_tr = simulate(long_sc)

    def figures_pdf() -> bytes:
        run = run_figure(RunData.from_trajectory(long_tr), RunInfo.from_scenario(long_sc, long_tr.stop_reason))
        image = omni_figure(long_sc, pose_to_matrix(long_tr.pose[-1]), trajectory=long_tr, step=len(long_tr) - 1)
        return pdf_pages([run, image])

    cpu = []
    rows.append(
        (
            f"figures PDF, {len(long_tr)}-step recording (2 pages)",
            best(lambda: cpu.append(_cpu(figures_pdf)), args.repeats),
        )
    )
    print(f"{'figure':46} {'seconds (best of ' + str(args.repeats) + ')':>22}")
    for name, s in rows:
        print(f"{name:46} {s:22.3f}")
    print(
        f"figures PDF of the 10 000-step recording: {min(cpu):.3f} s CPU (target <= 3 s); load {os.getloadavg()[0]:.1f}"
    )


def _cpu(fn) -> float:
    t0 = time.process_time()
    fn()
    return time.process_time() - t0


if __name__ == "__main__":
    main()
