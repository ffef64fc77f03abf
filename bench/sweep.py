"""Sweep throughput (issues 14, 22): one basin-like sweep (the paper's scenario, omni camera,
current L, noise-free, every run taking every step) with the default chunking on 1 and 2 local
worker processes and on a Dask LocalCluster of 1 and 2 workers, each measured ``--repeat`` times
(interleaved, so that a change of the machine's load hits every executor alike). Prints the
ratios with their range (targets: 2 local workers >= 1.8x of 1; Dask with 2 workers >= 1.7x of 1
local worker), the load average (``uptime``), the per-chunk overhead of Dask (many tiny chunks on
a 1-worker LocalCluster against the same chunks in this process), and the estimate for a 1M-run,
2000-step basin on N cores from the measured per-core rate.
``--basin``: the runs of issue 22's ``basin --scenario paper --samples 12000 --camera omni --mode
current`` instead (the scenario's stop tolerance, ``--steps`` default 3000: each run stops when it
converges, ~2200-2500 steps here), so that the per-chunk fixed costs weigh what they weigh there.
In each repeat, beside the sweeps: the machine's own ceiling for 2 workers, a CPU-only Python loop
(no numpy, no memory traffic) in 1 and then 2 processes of a pool (best of 3 turns of each), with the CPU time the hypervisor
took from the 2 vCPUs meanwhile (``steal`` in /proc/stat): where that loop does not reach 2x, no
sweep can, and the sweep's ratio is printed beside the ceiling of its repeat.
Run: python bench/sweep.py [--runs 12000] [--steps 400] [--repeat 3] [--no-dask] [--basin]
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import time

from paraservo_viz import Scenario
from paraservo_viz.studies.executors import DaskExecutor, InlineExecutor, LocalExecutor, available_cores
from paraservo_viz.studies.sweep import SweepDesign, run_sweep


def load() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


STEPS_TAKEN: list[int] = []  # iterations of all runs of the last sweep timed


def timed(sc: Scenario, design: SweepDesign, ex) -> float:
    run_sweep(sc, SweepDesign(samples=256 * ex.workers, steps=5), ex)  # warm the workers
    t0 = time.perf_counter()
    result = run_sweep(sc, design, ex)
    seconds = time.perf_counter() - t0
    STEPS_TAKEN[:] = [int(result.table["steps"].sum())]
    return seconds


SPIN = 10**7  # Python additions of the ceiling's loop: ~0.5 s here when the machine is fast


def spin(n: int) -> float:
    """CPU-only work, a Python loop of n additions (a few hundred bytes of memory): its wall seconds."""
    t0 = time.perf_counter()
    x = 0
    for i in range(n):
        x += i
    return time.perf_counter() - t0


def steal_seconds() -> float | None:
    """CPU seconds the hypervisor has taken from this machine's vCPUs since boot (None off Linux)."""
    try:
        with open("/proc/stat") as f:
            fields = f.readline().split()
        return int(fields[8]) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return None


class Ceiling:
    """What 2 processes reach on this machine for work that shares nothing: the loop once in one
    process, then twice at once in two (a pool kept warm, as the sweep's workers)."""

    def __init__(self) -> None:
        self.pool = multiprocessing.get_context("spawn").Pool(2)
        self.pool.map(spin, [1000, 1000], chunksize=1)

    def measure(self, turns: int = 3) -> tuple[float, float | None]:
        """(2 x t(1 loop) / t(2 loops at once), the best of ``turns`` alternations of each, and the
        seconds stolen during the pairs)."""
        one, two, stolen = [], [], []
        for _ in range(turns):
            t0 = time.perf_counter()
            self.pool.map(spin, [SPIN], chunksize=1)
            t1 = time.perf_counter()
            s0 = steal_seconds()
            self.pool.map(spin, [SPIN, SPIN], chunksize=1)
            t2, s1 = time.perf_counter(), steal_seconds()
            one.append(t1 - t0)
            two.append(t2 - t1)
            if s0 is not None and s1 is not None:
                stolen.append(s1 - s0)
        return 2 * min(one) / min(two), (sum(stolen) / len(stolen) if stolen else None)

    def close(self) -> None:
        self.pool.close()
        self.pool.join()


def chunk_overhead(sc: Scenario, chunks: int = 64) -> tuple[float, float]:
    """(seconds per chunk inline, extra seconds per chunk on a 1-worker Dask LocalCluster) for
    ``chunks`` chunks of 8 runs x 1 step."""
    design = SweepDesign(samples=8 * chunks, steps=1, chunk=8)
    inline = InlineExecutor()
    dask = DaskExecutor("local", 1)
    try:
        run_sweep(sc, design, dask)  # warm
        run_sweep(sc, design, inline)
        t0 = time.perf_counter()
        run_sweep(sc, design, inline)
        t1 = time.perf_counter()
        run_sweep(sc, design, dask)
        t2 = time.perf_counter()
    finally:
        dask.close()
    return (t1 - t0) / chunks, ((t2 - t1) - (t1 - t0)) / chunks


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=12000)
    ap.add_argument("--steps", type=int, default=None, help="default 400 (--basin: 3000)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--no-dask", action="store_true")
    ap.add_argument("--basin", action="store_true", help="the basin's runs: converged runs stop")
    a = ap.parse_args()
    a.steps = a.steps or (3000 if a.basin else 400)
    sc = Scenario.paper()
    if not a.basin:
        sc = sc.replace(stop_tolerance=0.0)  # nobody stops: every run takes every step
    design = SweepDesign(samples=a.runs, steps=a.steps)  # chunk 0: the default chunking
    kind = "basin runs (converged runs stop)" if a.basin else "every run taking every step"
    print(f"{a.runs} runs x {a.steps} steps ({kind}), default chunks; {available_cores()} cores; load {load()}")
    for w in (1, 2):
        c = design.with_chunk(w)
        print(f"  {w} worker{'s' if w > 1 else ''}: {len(c.chunks())} chunks of {c.chunk} runs")
    makers = {"local 1": lambda: LocalExecutor(1), "local 2": lambda: LocalExecutor(2)}
    if not a.no_dask:
        makers |= {"dask 1": lambda: DaskExecutor("local", 1), "dask 2": lambda: DaskExecutor("local", 2)}
    executors = {}
    for label, make in makers.items():
        try:
            executors[label] = make()
        except Exception as exc:  # dask missing: say so and go on
            print(f"{label}: skipped ({exc})")
    times: dict[str, list[float]] = {k: [] for k in executors}
    ceiling, ceilings = Ceiling(), []
    try:
        for r in range(a.repeat):
            for label, ex in executors.items():
                times[label].append(timed(sc, design, ex))
            ceilings.append(ceiling.measure())
            stolen = "" if ceilings[-1][1] is None else f", {ceilings[-1][1]:.2f} s stolen"
            print(
                f"repeat {r + 1}: "
                + ", ".join(f"{k} {v[-1]:.2f} s" for k, v in times.items())
                + f"; ceiling {ceilings[-1][0]:.2f}x{stolen}; load {load()}"
            )
    finally:
        ceiling.close()
        for ex in executors.values():
            ex.close()
    print(f"\n{'executor':10} {'best s':>8} {'runs/s':>9} {'scenario-it/s':>14} {'us/it/worker':>13}")
    for label, ts in times.items():
        it = STEPS_TAKEN[0] / min(ts)
        print(f"{label:10} {min(ts):8.2f} {a.runs / min(ts):9.0f} {it:14.3g} {int(label[-1]) / it * 1e6:13.3f}")

    def ratio(base: str, other: str, target: float) -> None:
        if base in times and other in times:
            rs = [b / o for b, o in zip(times[base], times[other])]
            print(
                f"{base} -> {other}: {min(rs):.2f}-{max(rs):.2f}x (best times {min(times[base]) / min(times[other]):.2f}x;"
                f" target >= {target}x)"
            )

    print()
    cs = [c for c, _ in ceilings]
    stolen = [x for _, x in ceilings if x is not None]
    print(
        f"machine ceiling (a CPU-only loop, 1 -> 2 processes): {min(cs):.2f}-{max(cs):.2f}x"
        + (f", {min(stolen):.2f}-{max(stolen):.2f} s stolen by the hypervisor per pair" if stolen else "")
    )
    for other in ("local 2", "dask 2"):
        if "local 1" in times and other in times:
            of = [b / o / c for b, o, c in zip(times["local 1"], times[other], cs)]
            print(f"  local 1 -> {other} as a fraction of its repeat's ceiling: {min(of):.2f}-{max(of):.2f}")
    ratio("local 1", "local 2", 1.8)
    ratio("local 1", "dask 2", 1.7)
    ratio("dask 1", "dask 2", 1.7)
    print(f"load average after: {load()} (the machine is shared: ratios are what noise leaves)")
    if not a.no_dask:
        per, extra = chunk_overhead(sc)
        print(f"\nper-chunk cost (8 runs x 1 step): {per * 1e3:.2f} ms inline, +{extra * 1e3:.2f} ms on Dask")
    print(f"iterations per sweep: {STEPS_TAKEN[0]} ({STEPS_TAKEN[0] / a.runs:.0f} per run)")
    per_core = STEPS_TAKEN[0] / min(times["local 1"])
    total = 1_000_000 * 2000
    print("\n1M-run basin of 2000 steps (every run taking every step; converged runs stop earlier):")
    for n in (1, 2, 8, 32, 128):
        print(f"  {n:4d} cores: {total / (per_core * n) / 60:8.1f} min")


if __name__ == "__main__":
    main()
