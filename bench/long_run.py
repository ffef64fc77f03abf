"""Long run (issue 5): 100k simulation steps, accelerated, recording on: memory bounded, no slowdown.

A :class:`ServoSession` on the paper scenario (1 px noise, so the servo never stops) is stepped
as fast as possible with :meth:`ServoSession.step`: under the session lock it runs
``_step_locked``, the very code the app's real-time loop runs (simulator step, recorder
append, divergence watch), only without the loop's sleeps (the loop's speed is capped at x10 =
500 steps/s: 200 s for 100k steps). Recording is always on in a session; its capacity is the
app's (:data:`DEFAULT_CAPACITY`, 100k rows, so 100k steps just fill it) and, by default, also
20k rows (full at step 20k, then decimated every 5k steps). ``--capacity`` chooses.

Per block of ``--block`` steps the table gives:

* **steps/s**: wall-clock rate of the long session over the block;
* **CPU steps/s**: the same per second of this process' CPU time (``time.process_time``; a
  single-threaded run, so time spent descheduled by other processes' load is left out);
* **x ref**: the long session's CPU rate over a *reference* CPU rate measured interleaved with
  it (the block is run in 10 chunks, each followed by ``block/100`` steps of a second session
  that is reset first, so it always steps from the initial pose with an empty recording):
  what machine load still does to CPU time (caches, shared cores) hits both alike, so this is
  the most load-robust "slowdown" figure;
* **RSS MB**: VmRSS of /proc/self/status at the block's end; **recorded**: samples the
  recording holds; **dropped**: samples decimation has dropped so far;
* **positions() ms**: one ``camera_positions()`` call (the app's viewer reads the whole
  recording's camera centres under the session lock for the 3D trajectory).

Then: last block over first block for each rate, the RSS growth, and the steps at which the
recording decimated.

Run: ``python bench/long_run.py [--steps 100000] [--block 10000] [--capacity 100000 20000]``.
Prints figures only.
"""

from __future__ import annotations

import argparse
import gc
import time

from paraservo_viz import Scenario
from paraservo_viz.live.recording import DEFAULT_CAPACITY, rss_mb
from paraservo_viz.live.session import ServoSession

CHUNKS = 10  # chunks per block, each followed by a reference chunk


def dropped_per_decimation(capacity: int) -> int:
    """Rows a full recording drops: every second one of its older half (``Recorder._decimate``)."""
    return (capacity // 2) // 2


def row_bytes(s: ServoSession) -> int:
    """Bytes per recorded row (the recorder's preallocated columns; bench only, private)."""
    r = s._recorder
    return sum(col.nbytes for col in r._columns()) // r.capacity


def timed_steps(s: ServoSession, n: int) -> tuple[float, float]:
    """(wall s, CPU s) of ``n`` back-to-back ``s.step()``."""
    step = s.step
    w0, c0 = time.perf_counter(), time.process_time()
    for _ in range(n):
        step()
    return time.perf_counter() - w0, time.process_time() - c0


def run(steps: int, block: int, capacity: int) -> None:
    gc.collect()
    rss0 = rss_mb()
    s = ServoSession(Scenario.paper(), capacity=capacity)
    ref = ServoSession(Scenario.paper(), capacity=1000)
    rss_session = rss_mb()
    print(
        f"capacity {capacity} rows ({capacity * row_bytes(s) / 2**20:.0f} MB of arrays, allocated lazily); "
        f"RSS {rss0:.0f} MB before the sessions, {rss_session:.0f} MB after creating them"
    )
    print(
        f"{'steps':>8} {'steps/s':>8} {'CPU steps/s':>12} {'x ref':>6} {'RSS MB':>7} {'recorded':>9} {'dropped':>8} {'positions() ms':>15}"
    )
    rows: list[tuple[float, float, float]] = []
    decimations: list[int] = []
    done = 0
    rec = 0  # the recording's size as the Recorder's rule predicts it (checked against the session)
    ref_n = max(1, block // (10 * CHUNKS))
    while done < steps:
        n = min(block, steps - done)
        wall = cpu = ref_cpu = 0.0
        sizes = [n // CHUNKS + (1 if i < n % CHUNKS else 0) for i in range(CHUNKS)]
        for m in sizes:
            w, c = timed_steps(s, m)
            wall, cpu = wall + w, cpu + c
            ref.reset()
            ref_cpu += timed_steps(ref, ref_n)[1]
        rate, cpu_rate = n / wall, n / cpu if cpu > 0 else float("nan")
        norm = cpu_rate * ref_cpu / (ref_n * CHUNKS) if ref_cpu > 0 else float("nan")
        rows.append((rate, cpu_rate, norm))
        for k in range(done + 1, done + n + 1):  # when full, an append first drops a quarter
            if rec == capacity:
                rec -= dropped_per_decimation(capacity)
                decimations.append(k)
            rec += 1
        done += n
        st = s.state()
        assert st.k == done and st.message is None, (st.k, st.message)
        assert st.recorded == rec, (st.recorded, rec)
        t1 = time.perf_counter()
        s.camera_positions()
        pos_ms = 1e3 * (time.perf_counter() - t1)
        print(
            f"{done:>8} {rate:>8.0f} {cpu_rate:>12.0f} {norm:>6.3f} {rss_mb():>7.0f} {st.recorded:>9} {done - st.recorded:>8} {pos_ms:>15.2f}",
            flush=True,
        )
    first, last = rows[0], rows[-1]
    print(
        f"last block / first block: steps/s {last[0] / first[0]:.3f}, CPU steps/s {last[1] / first[1]:.3f}, "
        f"x ref {last[2] / first[2]:.3f} (x ref min/max over blocks {min(r[2] for r in rows) / max(r[2] for r in rows):.3f})"
    )
    print(f"RSS growth over the run: {rss_mb() - rss_session:+.0f} MB")
    if decimations:
        print(
            f"decimation at steps: {', '.join(str(k) for k in decimations)} (full at {capacity} rows; "
            f"each drops {dropped_per_decimation(capacity)} older samples)"
        )
    else:
        print(f"decimation: none ({done} steps do not exceed the {capacity}-row capacity)")
    warnings = [w for w in s.state().warnings if "dropped" in w]
    if warnings:
        print(f"the session tells the user: {warnings[0]!r}")
    print()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=100_000, help="servo steps per run (default 100000)")
    ap.add_argument("--block", type=int, default=10_000, help="steps per table row (default 10000)")
    ap.add_argument(
        "--capacity",
        type=int,
        nargs="+",
        default=[DEFAULT_CAPACITY, 20_000],
        help=f"recording capacities, one run each (default: the app's {DEFAULT_CAPACITY}, then 20000)",
    )
    a = ap.parse_args()
    if a.steps < 1 or a.block < CHUNKS or min(a.capacity) < 4:
        ap.error(f"--steps must be >= 1, --block >= {CHUNKS}, --capacity >= 4")
    print(f"paper scenario (1 px noise), {a.steps} steps per run, ServoSession.step() back to back\n")
    for c in a.capacity:
        run(a.steps, a.block, c)


if __name__ == "__main__":
    main()
