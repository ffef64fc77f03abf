"""The sweep engine (issue 14): the same bits on every executor and chunk size, resume, a dead
worker's chunk run again, and the one-line refusals of the sweep and basin commands."""

import json
import os
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from child_signals import signal_state

from paraservo_viz.errors import ParaservoError
from paraservo_viz.studies.executors import DaskExecutor, LocalExecutor
from paraservo_viz.studies.sweep import MANIFEST, SweepDesign, run_sweep

DESIGN = SweepDesign(samples=9, cameras=("omni", "perspective"), noises=(0.0, 1.0), steps=40, chunk=4)


def _same(a, b):
    assert a.table.keys() == b.table.keys()
    for k in a.table:
        assert np.array_equal(a.table[k], b.table[k], equal_nan=a.table[k].dtype.kind == "f"), k


@pytest.fixture(scope="module")
def reference(paper):
    return run_sweep(paper, DESIGN)


@pytest.fixture(scope="module")
def paper():
    from paraservo_viz import Scenario

    return Scenario.paper()


def test_runs_are_independent_of_the_chunk_size(paper, reference):
    for chunk in (1, 5, 1000):
        _same(reference, run_sweep(paper, SweepDesign(**{**DESIGN.to_dict(), "chunk": chunk})))
    t = reference.table
    assert len(t["run"]) == DESIGN.runs == 36
    assert set(t["camera"]) == {"omni", "perspective"} and set(t["noise_px"]) == {0.0, 1.0}
    # the same starts for every point; noisy and noise-free runs differ
    assert np.array_equal(t["translation_m"][:9], t["translation_m"][27:])
    assert not np.array_equal(t["final_error_norm"][:9], t["final_error_norm"][9:18])


def test_chunks_above_and_below_the_fast_step_agree(paper):
    """40 runs in one chunk take the batch's fast step (>= FAST_MIN running), in chunks of 3 the
    composed path: the same bits."""
    from paraservo_viz.studies.batch import FAST_MIN

    assert 3 < FAST_MIN <= 40
    one = SweepDesign(samples=40, modes=("current", "mean"), steps=30, chunk=40)
    _same(run_sweep(paper, one), run_sweep(paper, SweepDesign(**{**one.to_dict(), "chunk": 3})))


def test_a_run_is_the_single_batch_run_of_its_start(paper, reference):
    """Row i: simulate_batch from the start drawn for (seed, sample), with its noise seed."""
    from paraservo_viz.sensors import camera_sensor
    from paraservo_viz.studies.batch import displaced_poses, simulate_batch
    from paraservo_viz.studies.sweep import point_scenario, sample_draws

    t = reference.table
    i = 9 + 4  # point 1 (omni, 1 px noise), sample 4
    d = sample_draws(0, 4, 5)
    sc = point_scenario(paper, DESIGN.points[1], DESIGN.steps)
    pose = displaced_poses(sc.desired_pose, d["dir_t"] * t["translation_m"][i], d["dir_r"] * t["rotation_rad"][i])
    res = simulate_batch(sc, pose, camera_sensor("omni", sc.camera), seeds=d["noise_seed"])
    assert res.error_norm[0] == t["final_error_norm"][i] and res.steps[0] == t["steps"][i]


def test_two_local_workers_give_the_same_bits(paper, reference):
    ex = LocalExecutor(2)
    try:
        _same(reference, run_sweep(paper, SweepDesign(**{**DESIGN.to_dict(), "chunk": 3}), ex))
    finally:
        ex.close()


def test_dask_local_cluster_gives_the_same_bits(paper, reference):
    pytest.importorskip("distributed")
    ex = DaskExecutor("local", 2)
    try:
        _same(reference, run_sweep(paper, DESIGN, ex))
    finally:
        ex.close()


def test_resume_skips_the_chunks_done(paper, reference, tmp_path):
    class Interrupt:
        """Runs chunks in this process and raises KeyboardInterrupt after ``after`` of them."""

        workers, name = 1, "test"

        def __init__(self, after):
            self.after, self.calls = after, 0

        def map_unordered(self, fn, tasks, shared):
            for i, task in enumerate(tasks):
                if self.calls == self.after:
                    raise KeyboardInterrupt
                self.calls += 1
                yield i, fn(shared, task)

        def close(self):
            pass

    with pytest.raises(KeyboardInterrupt):
        run_sweep(paper, DESIGN, Interrupt(3), tmp_path)
    meta = json.loads((tmp_path / MANIFEST).read_text())
    assert meta["done"] == [0, 1, 2] and not meta["complete"]
    assert len(list((tmp_path / "chunks").iterdir())) == 3
    again = Interrupt(100)
    _same(reference, run_sweep(paper, DESIGN, again, tmp_path))
    assert again.calls == len(DESIGN.chunks()) - 3
    assert json.loads((tmp_path / MANIFEST).read_text())["complete"]
    with pytest.raises(ParaservoError, match="other options"):
        run_sweep(paper, SweepDesign(**{**DESIGN.to_dict(), "steps": 41}), None, tmp_path)


def die_once(task):
    """os._exit()s the worker the first time it sees task 2 (a marker file remembers)."""
    value, marker = task
    if value == 2 and not os.path.exists(marker):
        Path(marker).write_text("died")
        os._exit(1)
    return value * value


def test_a_dead_workers_chunk_is_run_again(tmp_path):
    marker = str(tmp_path / "marker")
    ex = LocalExecutor(2)
    try:
        got = dict(ex.map_unordered(die_once, [(v, marker) for v in range(6)]))
    finally:
        ex.close()
    assert got == {v: v * v for v in range(6)}
    assert ex.restarts >= 1 and Path(marker).exists()


def sleep_long(task):
    import time

    time.sleep(task)
    return task


def test_closing_a_pool_in_flight_ends_its_processes_and_manager_thread():
    """Ctrl-C's path: the chunk in flight is not waited for, and nothing of the pool is left for
    Python's exit hook (a manager thread still ending raced with it: an OSError traceback)."""
    ex = LocalExecutor(1)
    it = ex.map_unordered(sleep_long, [0.0, 600.0])
    assert next(it) == (0, 0.0)
    pool = ex._pool
    processes = list(pool._processes.values())
    manager = pool._executor_manager_thread
    assert processes and manager.is_alive()
    ex.close()
    it.close()
    assert not any(p.is_alive() for p in processes)
    assert not manager.is_alive()


def _cli(*args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "paraservo_viz", *args], capture_output=True, text=True, cwd=cwd, timeout=120
    )


@pytest.mark.parametrize(
    "args, says",
    [
        (["sweep", "--workers", "0"], "--workers"),
        (["sweep", "--dask", "nowhere"], "--dask 'nowhere'"),
        (["sweep", "--gain", "1,x"], "--gain"),
        (["sweep", "--camera", "fisheye"], "--camera"),
        (["sweep", "--chunk", "0"], "--chunk"),
        (["basin", "--workers", "-2"], "--workers"),
        (["basin", "--dask", "http://x:1"], "--dask"),
        (["sweep", "--dask", "tcp://localhost:99999"], "--dask 'tcp://localhost:99999': the port must be in 1..65535"),
        (["sweep", "--dask", "tcp://[::1]:0"], "--dask 'tcp://[::1]:0': the port must be in 1..65535"),
        (["sweep", "--noise", "99"], "--noise: values must be in [0, 50] px"),  # the scenario's range
        (["sweep", "--gain", "0.5,,1"], "--gain: item 2 of 3 is empty"),
        (["sweep", "--gain", "0.5,0.5"], "--gain: the value 0.5 is given twice"),
        (["sweep", "--camera", "omni,omni"], "--camera: the value is given twice"),
        (["sweep", "--seed", "1,x"], "--seed: item 2 of 2 is not an integer"),
        (["sweep", "--translation", "0.1", "--max-translation", "0.2"], "--max-translation with --translation"),
        (["sweep", "--rotation", "0.1", "--max-rotation", "0.2"], "--max-rotation with --rotation"),
        (["sweep", "--fov", "80", "--camera", "omni"], "--fov: only the perspective camera"),
        (["basin", "--fov", "80", "--camera", "omni"], "--fov: only the perspective camera"),
    ],
)
def test_bad_sweep_options_exit_2_with_one_line(args, says, tmp_path):
    r = _cli(*args, "--out", str(tmp_path / "o"), cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    lines = [ln for ln in r.stderr.splitlines() if not ln.startswith("note:")]
    assert len(lines) == 1 and says in lines[0], r.stderr
    assert not (tmp_path / "o").exists()


def test_more_workers_than_the_machine_runs_and_a_basin_over_the_run_limit_are_refused(tmp_path):
    """In this process (cli_run): the caps are the machine's (WORKERS_PER_CORE per core) and a
    sweep's (MAX_RUNS, which a basin of 100 xi values x 3 modes once passed, starting 303M runs)."""
    from cli_run import run_cli

    from paraservo_viz.studies.executors import WORKERS_PER_CORE, available_cores
    from paraservo_viz.studies.sweep import MAX_RUNS

    cap = WORKERS_PER_CORE * available_cores()
    xis = ",".join(f"{i / 100:g}" for i in range(100))
    for args, says in [
        (["basin", "--workers", str(cap + 1)], f"--workers: must be in 1..{cap} (local processes:"),
        (["sweep", "--workers", str(cap + 1), "--dask", "local"], f"--workers: must be in 1..{cap}"),
        (["basin", "--samples", "1000000", "--mode", "all", "--xi", xis], f"303000000 runs, more than {MAX_RUNS}"),
        (["sweep", "--camera", "perspective", "--fov", "0"], "--fov: must be in [1, 170] degrees"),  # not the key
        (["sweep", "--seed", "9" * 400], "--seed: item 1 of 1: must be an integer of at most 40 digits"),
    ]:
        r = run_cli(*args, "--out", tmp_path / "o", cwd=tmp_path)
        lines = [ln for ln in r.stderr.splitlines() if not ln.startswith("note:")]
        assert r.returncode == 2 and len(lines) == 1 and says in lines[0], (args, r.stderr)
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    "address, words",
    [
        ("tcp://127.0.0.1:9", "nothing listens there (connection refused)"),  # at once (distributed retried 5 s)
        ("tcp://nonexistent.invalid:8786", "the host cannot be resolved"),
    ],
)
def test_unreachable_scheduler_is_one_line(tmp_path, address, words):
    pytest.importorskip("distributed")
    r = _cli("sweep", "--dask", address, "--out", str(tmp_path / "o"), cwd=tmp_path)
    assert r.returncode == 2 and r.stderr == f"error: --dask {address}: {words}\n", r.stderr
    assert not (tmp_path / "o").exists()


def test_sweep_command_resumes_and_refuses_other_options(tmp_path):
    out = tmp_path / "s"
    args = ("sweep", "--samples", "4", "--steps", "30", "--chunk", "2", "--workers", "1", "--out", str(out))
    r = _cli(*args, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    for name in ("sweep_runs.csv", "sweep_runs.npz", "sweep.meta.json", "basin_heatmap.png", MANIFEST):
        assert (out / name).exists(), name
    r = _cli(*args, cwd=tmp_path)
    assert r.returncode == 0 and "resuming: 2 of 2 chunks" in r.stderr
    r = _cli(*args[:-2], "--noise", "1", "--out", str(out), cwd=tmp_path)
    assert r.returncode == 2 and "other options" in r.stderr and r.stderr.count("\n") == 1


def test_ctrl_c_keeps_the_finished_chunks_and_resumes(tmp_path):
    import signal
    import time

    out = tmp_path / "s"
    # 8 chunks of 400 runs x 1200 steps (~0.2 s of CPU each here): the first is done well before
    # the last on any machine (400 runs x 400 steps in chunks of 40 all finished before the Ctrl-C
    # reached the process on an idle machine: exit 0)
    args = ["sweep", "--samples", "3200", "--steps", "1200", "--chunk", "400", "--workers", "2", "--out", str(out)]
    p = subprocess.Popen(  # its own process group: Ctrl-C in a terminal signals the whole group, workers too
        [sys.executable, "-m", "paraservo_viz", *args],
        stderr=subprocess.PIPE,
        text=True,
        cwd=tmp_path,
        start_new_session=True,
    )
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        try:
            if json.loads((out / MANIFEST).read_text())["done"]:
                break
        except (OSError, ValueError, KeyError):
            pass
        time.sleep(0.05)
    state = signal_state(p.pid)  # said if it does not end as a Ctrl-C'd sweep
    os.killpg(p.pid, signal.SIGINT)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 130, (state, err)
    assert err.count("interrupted") == 1 and err.splitlines()[-1].startswith("interrupted: kept "), err  # one line
    meta = json.loads((out / MANIFEST).read_text())
    assert 1 <= len(meta["done"]) < 8 and not meta["complete"]
    for i in meta["done"]:  # every chunk listed is there and complete
        with np.load(out / "chunks" / f"c{i:06d}.npz") as z:
            assert len(z["steps"]) == 400
    r = _cli(*args[:-4], "--workers", "1", "--out", str(out), cwd=tmp_path)  # resume on another executor
    assert r.returncode == 0 and f"resuming: {len(meta['done'])} of 8 chunks" in r.stderr, r.stderr


def test_missing_dask_is_one_clear_line(monkeypatch):
    from paraservo_viz.studies.executors import make_executor

    monkeypatch.setitem(sys.modules, "distributed", None)  # as if the [cluster] extra were not installed
    with pytest.raises(ParaservoError, match=r"pip install 'paraservo-viz\[cluster\]'"):
        make_executor(dask="local")


@pytest.mark.parametrize(
    "samples, series, workers",
    [(12000, 1, 2), (12000, 1, 1), (100_000, 1, 2), (600, 1, 2), (600, 4, 2), (12000, 1, 8), (100, 1, 8), (9, 3, 2)],
)
def test_the_default_chunking_keeps_every_worker_busy(samples, series, workers):
    """Equal pieces (no lone tail) of at most 4096 runs; a single series in a multiple of the
    workers (each the same work); up to 4 chunks per worker while pieces keep 2048 runs, at least
    one chunk per worker when there are runs enough."""
    from paraservo_viz.studies.chunk_store import auto_chunk, chunk_bounds

    chunk = auto_chunk(samples, series, workers)
    sizes = [b - a for a, b in chunk_bounds(samples, chunk)]
    assert sum(sizes) == samples and max(sizes) - min(sizes) <= 1 and max(sizes) <= min(chunk, 4096)
    assert series * len(sizes) >= min(workers, series * samples)
    if series == 1 and samples >= 2048 * workers * 4:
        assert len(sizes) >= 4 * workers
    expected = {
        (12000, 2): [3000] * 4,  # 2 each: 8 of 1500 would cost ~20 % more per run
        (12000, 1): [3000] * 4,  # the same batch size on 1 and 2 workers
        (600, 2): [300, 300],  # a small basin: one chunk per worker rather than tiny batches
        (12000, 8): [1500] * 8,
    }.get((samples, workers) if series == 1 else None)
    if expected is not None:
        assert sizes == expected


def test_a_resumed_sweep_keeps_the_chunking_of_its_manifest(paper, tmp_path):
    class Stop:
        """Claims ``workers``; runs ``after`` chunks in this process, then KeyboardInterrupt."""

        name = "test"

        def __init__(self, workers, after):
            self.workers, self.after, self.tasks = workers, after, []

        def map_unordered(self, fn, tasks, shared):
            for i, task in enumerate(tasks):
                if len(self.tasks) == self.after:
                    raise KeyboardInterrupt
                self.tasks.append(task)
                yield i, fn(shared, task)

        def close(self):
            pass

    design = SweepDesign(samples=600, steps=5)  # chunk 0: automatic
    with pytest.raises(KeyboardInterrupt):
        run_sweep(paper, design, Stop(2, 1), tmp_path)  # 2 workers: 2 chunks of 300
    meta = json.loads((tmp_path / MANIFEST).read_text())
    assert meta["design"]["chunk"] == 300 and meta["chunks"] == [[0, 0, 0, 300], [0, 0, 300, 600]]
    again = Stop(8, 100)  # 8 workers would cut 600 runs in 8 pieces: the manifest's chunks win
    res = run_sweep(paper, design, again, tmp_path)
    assert again.tasks == [(0, 0, 300, 600)] and res.design.chunk == 300
    _same(res, run_sweep(paper, SweepDesign(samples=600, steps=5, chunk=75)))


SMALL = SweepDesign(samples=8, steps=5, chunk=2)  # 4 chunks of 2 runs


class Counting:
    """This process; records the tasks it ran."""

    workers, name = 1, "test"

    def __init__(self):
        self.tasks = []

    def map_unordered(self, fn, tasks, shared):
        for i, task in enumerate(tasks):
            self.tasks.append(task)
            yield i, fn(shared, task)

    def close(self):
        pass


def _swap(chunks, other):
    a, b = chunks / "c000000.npz", chunks / "c000001.npz"
    data = a.read_bytes()
    a.write_bytes(b.read_bytes())
    b.write_bytes(data)
    return {0, 1}


def _copy(chunks, other):
    (chunks / "c000003.npz").write_bytes((chunks / "c000002.npz").read_bytes())
    return {3}


def _foreign(chunks, other):  # the same chunk of a sweep of another seed
    (chunks / "c000001.npz").write_bytes((other / "chunks" / "c000001.npz").read_bytes())
    return {1}


def _truncate(chunks, other):
    path = chunks / "c000002.npz"
    path.write_bytes(path.read_bytes()[:100])
    return {2}


def _pickled(chunks, other):
    with open(chunks / "c000000.npz", "wb") as f:
        np.savez(f, sample=np.array([object(), 1], dtype=object))
    return {0}


def _fifo(chunks, other):
    (chunks / "c000003.npz").unlink()
    os.mkfifo(chunks / "c000003.npz")  # would block an open() forever
    return {3}


def _zero_device(folder: Path) -> Path:
    """A character device that reads zeros: a private node (as root), else the machine's /dev/zero."""
    node = folder / "zero"
    try:
        os.mknod(node, stat.S_IFCHR | 0o666, os.makedev(1, 5))
        return node
    except OSError:
        return Path("/dev/zero")


def _dev_zero(chunks, other):
    (chunks / "c000001.npz").unlink()
    (chunks / "c000001.npz").symlink_to(_zero_device(other))
    return {1}


@pytest.mark.parametrize("tamper", [_swap, _copy, _foreign, _truncate, _pickled, _fifo, _dev_zero])
def test_a_chunk_that_is_not_its_manifest_entry_is_run_again(paper, tmp_path, tamper):
    """Each chunk's SHA-256 is in the manifest: a swapped, copied, foreign, truncated or pickled
    chunk file, a FIFO or a device in its place is run again (said in one note), never loaded."""
    from paraservo_viz.studies.sweep import ChunkStore

    out, other = tmp_path / "s", tmp_path / "other"
    first = run_sweep(paper, SMALL, None, out)
    run_sweep(paper, SweepDesign(**{**SMALL.to_dict(), "seeds": (7,)}), None, other)
    bad = tamper(out / "chunks", other)
    store = ChunkStore(out, paper, SMALL)
    assert store.open() == {0, 1, 2, 3} - bad
    assert len(store.notes) == 1 and "run again" in store.notes[0] and "chunk" in store.notes[0]
    again = Counting()
    _same(first, run_sweep(paper, SMALL, again, out))
    assert sorted(again.tasks) == sorted(SMALL.chunks()[i] for i in bad)
    # the re-run chunk replaced the entry in the store's folder, never what a link pointed to
    assert all(p.is_file() and not p.is_symlink() for p in (out / "chunks").iterdir())
    for device in (other / "zero", Path("/dev/zero")):
        assert not device.exists() or stat.S_ISCHR(os.stat(device).st_mode), device


def test_a_manifest_on_a_device_or_not_json_is_refused_at_once(paper, tmp_path):
    out = tmp_path / "s"
    out.mkdir()
    (out / MANIFEST).symlink_to("/dev/zero")
    with pytest.raises(ParaservoError, match="manifest.json: is a symbolic link to a character device, not a sweep"):
        run_sweep(paper, SMALL, None, out)
    (out / MANIFEST).unlink()
    (out / MANIFEST).write_text("[1, 2")
    with pytest.raises(ParaservoError, match="manifest.json: is not JSON") as e:
        run_sweep(paper, SMALL, None, out)
    assert "[1" not in str(e.value)  # nothing read is quoted


def test_manifest_to_dev_zero_is_one_line_from_the_cli(tmp_path):
    out = tmp_path / "s"
    out.mkdir()
    (out / MANIFEST).symlink_to("/dev/zero")
    r = _cli("sweep", "--samples", "4", "--steps", "5", "--out", str(out), cwd=tmp_path)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "character device" in r.stderr, r.stderr
    assert sorted(p.name for p in out.iterdir()) == [MANIFEST]


def _serve(handler):
    """A TCP server on 127.0.0.1 calling ``handler(connection)`` in a thread per client; its port."""
    import socket
    import threading

    listener = socket.socket()
    listener.bind(("127.0.0.1", 0))
    listener.listen()

    def accept():
        while True:
            try:
                conn, _ = listener.accept()
            except OSError:
                return
            threading.Thread(target=handler, args=(conn,), daemon=True).start()

    threading.Thread(target=accept, daemon=True).start()
    return listener


def _http(conn):
    conn.recv(65536)
    conn.sendall(b"HTTP/1.0 400 Bad Request\r\nContent-Length: 0\r\n\r\n")
    conn.close()


def _junk(conn):
    conn.sendall(b"\xff" * 64 + os.urandom(4096))  # "frame lengths" of 2^64 - 1 bytes


def _silent(conn):
    conn.recv(65536)  # reads, never answers (as an address that routes nowhere)


@pytest.mark.parametrize("handler", [_http, _junk, _silent])
def test_an_address_that_does_not_speak_dask_is_refused_in_time(handler):
    pytest.importorskip("distributed")
    import time

    from paraservo_viz.studies.executors import probe_scheduler

    listener = _serve(handler)
    address = f"tcp://127.0.0.1:{listener.getsockname()[1]}"
    try:
        t0 = time.monotonic()
        with pytest.raises(
            ParaservoError, match=r"^--dask tcp://127\.0\.0\.1:\d+: no Dask scheduler answered within 1 s$"
        ):
            probe_scheduler(address, timeout=1.0)
        assert time.monotonic() - t0 < 30.0  # a hang guard (the probe is bounded by its timeout), not a speed figure
    finally:
        listener.close()


def test_a_host_that_never_answers_is_waited_for_once(monkeypatch):
    """A silent host (its TCP connect times out): the probe's one timeout is spent by the TCP check
    and distributed is not asked to wait for it again (that doubled the wait)."""
    distributed_comm = pytest.importorskip("distributed.comm")
    from paraservo_viz.studies import executors

    class SilentSocket:
        def __init__(self, *args):
            self.timeouts = []

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return False

        def settimeout(self, t):
            self.timeouts.append(t)

        def connect(self, where):
            raise TimeoutError

    asked = []
    import socket
    import types

    fake = types.SimpleNamespace(getaddrinfo=socket.getaddrinfo, SOCK_STREAM=socket.SOCK_STREAM, socket=SilentSocket)
    monkeypatch.setattr(executors, "socket", fake)  # this module's socket only: asyncio keeps the real one
    monkeypatch.setattr(distributed_comm, "connect", lambda *a, **k: asked.append(a))
    with pytest.raises(
        ParaservoError, match=r"^--dask tcp://192\.0\.2\.1:8786: no Dask scheduler answered within 2 s$"
    ):
        executors.probe_scheduler("tcp://192.0.2.1:8786", timeout=2.0)
    assert asked == []


def test_a_real_scheduler_passes_the_probe():
    distributed = pytest.importorskip("distributed")
    from paraservo_viz.studies.executors import probe_scheduler

    with distributed.LocalCluster(n_workers=0, processes=False, protocol="tcp", dashboard_address=None) as cluster:
        probe_scheduler(cluster.scheduler_address, timeout=5.0)


def test_resuming_with_another_chunk_size_is_refused(paper, tmp_path):
    run_sweep(paper, SMALL, None, tmp_path)  # chunks of 2
    with pytest.raises(ParaservoError, match=r"^--chunk 3: the sweep in --out .* is cut in chunks of 2 runs"):
        run_sweep(paper, SweepDesign(**{**SMALL.to_dict(), "chunk": 3}), None, tmp_path)
    again = Counting()
    run_sweep(paper, SweepDesign(**{**SMALL.to_dict(), "chunk": 0}), again, tmp_path)  # automatic: the manifest's
    assert again.tasks == []


def test_a_small_sweep_without_workers_runs_in_this_process():
    import argparse

    from paraservo_viz.cli.sweep import make_executor_from_args
    from paraservo_viz.studies.executors import InlineExecutor, LocalExecutor

    args = argparse.Namespace(workers=None, dask=None)
    assert isinstance(make_executor_from_args(args, 511), InlineExecutor)
    big = make_executor_from_args(args, 512)
    try:
        assert isinstance(big, (LocalExecutor, InlineExecutor))  # every core (1 core: this process)
    finally:
        big.close()
    args.workers = 2
    two = make_executor_from_args(args, 10)
    try:
        assert isinstance(two, LocalExecutor) and two.workers == 2  # asked for: kept
    finally:
        two.close()
