"""Where the chunks of a sweep run: one thin interface, :class:`Executor` (a map over chunks whose
results come back as they finish), and three engines behind it.

* :class:`InlineExecutor`: this process (1 worker, nothing started).
* :class:`LocalExecutor`: N local processes (``concurrent.futures.ProcessPoolExecutor``, forkserver
  context, spawn where there is none; embedded, no setup). A worker that dies (killed, out of
  memory, ``os._exit``) breaks the pool: it is started again and the chunks that were in flight are
  submitted again, each at most :data:`RETRIES` times.
* :class:`DaskExecutor`: a Dask cluster (the optional extra ``[cluster]``: ``dask`` and
  ``distributed``), a ``LocalCluster`` started here or an existing scheduler at ``tcp://HOST:PORT``.
  Dask re-runs the chunks of a worker that died (its nanny starts a new one) and retries a failed
  chunk :data:`RETRIES` times.

Another engine (e.g. Ray) needs only ``map_unordered`` and ``close``. The results do not depend on
the engine: a chunk's runs are seeded from the sweep seed and their indices (:mod:`.sweep`).
Workers ignore SIGINT: Ctrl-C reaches the parent only, which stops the engine (:meth:`close`).
"""

from __future__ import annotations

import hashlib
import logging
import multiprocessing
import os
import pickle
import re
import signal
import socket
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any, Protocol

from ..errors import ParaservoError

log = logging.getLogger("paraservo_viz")
#: Times a chunk is run again after its worker died (local pool) or it failed (Dask).
RETRIES = 3
#: ``tcp://HOST:PORT`` (or tls://) of a Dask scheduler.
DASK_ADDRESS = re.compile(r"^(tcp|tls)://[A-Za-z0-9_.\-]+:\d{1,5}$|^(tcp|tls)://\[[0-9A-Fa-f:]+\]:\d{1,5}$")
#: One BLAS thread per worker process, as Dask's workers: a worker is one core's share, and the
#: batch's many tiny matrix products only lose when BLAS threads compete with the other workers
#: (2 workers on 2 cores: 1.04x the speed of one with OpenBLAS's default threads, 1.96x with one).
SINGLE_THREADED = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
#: Seconds to wait for a Dask scheduler before giving up.
CONNECT_TIMEOUT_S = 5.0


def available_cores() -> int:
    """Cores this process may run on (its CPU affinity), at least 1."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


class Executor(Protocol):
    """A map over chunks: ``map_unordered(fn, tasks, shared)`` yields ``(position in tasks,
    fn(shared, task))`` (``fn(task)`` when ``shared`` is None) as each finishes; ``shared`` (what
    every task needs: the scenario and the design) is sent once, not with every task.
    ``close()`` stops what is still running (also after Ctrl-C)."""

    workers: int
    name: str

    def map_unordered(
        self, fn: Callable[..., Any], tasks: Sequence[Any], shared: Any = None
    ) -> Iterator[tuple[int, Any]]: ...

    def close(self) -> None: ...


class InlineExecutor:
    """Every chunk in this process, in order."""

    workers = 1
    name = "1 process (inline)"

    def map_unordered(
        self, fn: Callable[..., Any], tasks: Sequence[Any], shared: Any = None
    ) -> Iterator[tuple[int, Any]]:
        for i, task in enumerate(tasks):
            yield i, fn(task) if shared is None else fn(shared, task)

    def close(self) -> None:
        pass


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)


_SHARED: dict[str, Any] = {}  # in a worker process: the last ``shared`` object, by its token


def _call_shared(fn: Callable[..., Any], token: str, blob: bytes, task: Any) -> Any:
    """In a worker: ``fn(shared, task)``, ``shared`` unpickled from ``blob`` once per map (token)."""
    if token not in _SHARED:
        _SHARED.clear()
        _SHARED[token] = pickle.loads(blob)
    return fn(_SHARED[token], task)


def _context() -> Any:
    methods = multiprocessing.get_all_start_methods()
    return multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")


def stop_pool(pool: ProcessPoolExecutor, timeout_s: float = 5.0, grace_s: float = 0.0) -> None:
    """Stop ``pool`` now: its processes terminated rather than after their current task, and its
    manager thread waited for (each wait at most ``timeout_s`` s). Left running, that thread closes
    its wake-up pipe while Python 3.11's exit hook (``concurrent.futures.process._python_exit``)
    writes to it without a lock: a Ctrl-C'd sweep then printed an ``OSError: [Errno 9]`` traceback
    after "interrupted" (seen once in CI). ``grace_s``: the processes are first given that long to
    end on their own (an idle one does, through Python's exit, which runs multiprocessing's exit
    hooks: a terminated process leaves its forkserver's ``/tmp/pymp-*`` folder behind)."""
    # private to concurrent.futures, and dropped by shutdown(): read first
    processes = list((getattr(pool, "_processes", None) or {}).values())
    manager = getattr(pool, "_executor_manager_thread", None)
    pool.shutdown(wait=False, cancel_futures=True)
    deadline = time.monotonic() + grace_s
    for p in processes:
        p.join(timeout=max(0.0, deadline - time.monotonic()))
    for p in processes:
        if p.is_alive():
            p.terminate()
    for p in processes:
        p.join(timeout=timeout_s)
    if manager is not None and manager is not threading.current_thread():
        manager.join(timeout=timeout_s)


class LocalExecutor:
    """``workers`` local processes; at most 2 chunks per worker in flight (bounded memory)."""

    def __init__(self, workers: int, retries: int = RETRIES) -> None:
        if workers < 1:
            raise ParaservoError(f"--workers must be >= 1, got {workers}")
        self.workers = workers
        self.retries = retries
        self.name = f"{workers} local process{'es' if workers > 1 else ''}"
        self.restarts = 0
        self._pool: ProcessPoolExecutor | None = None

    def _new_pool(self) -> ProcessPoolExecutor:
        for name in SINGLE_THREADED:  # read by the workers' BLAS when numpy loads (the user's value wins)
            os.environ.setdefault(name, "1")
        return ProcessPoolExecutor(max_workers=self.workers, mp_context=_context(), initializer=_ignore_sigint)

    def map_unordered(
        self, fn: Callable[..., Any], tasks: Sequence[Any], shared: Any = None
    ) -> Iterator[tuple[int, Any]]:
        if shared is not None:  # pickled once here, unpickled once per worker
            blob = pickle.dumps(shared, protocol=pickle.HIGHEST_PROTOCOL)
            token = hashlib.sha256(blob).hexdigest()

            def submit(task: Any) -> Future:
                return self._pool.submit(_call_shared, fn, token, blob, task)  # type: ignore[union-attr]

        else:

            def submit(task: Any) -> Future:
                return self._pool.submit(fn, task)  # type: ignore[union-attr]

        queue = list(range(len(tasks)))[::-1]  # next task at the end
        attempts = [0] * len(tasks)
        running: dict[Future, int] = {}
        self._pool = self._pool or self._new_pool()
        while queue or running:
            while queue and len(running) < 2 * self.workers:
                i = queue.pop()
                running[submit(tasks[i])] = i
            done, _ = wait(running, return_when=FIRST_COMPLETED)
            broken = []
            for f in done:
                i = running.pop(f)
                try:
                    result = f.result()
                except BrokenProcessPool:
                    broken.append(i)
                    continue
                yield i, result
            if broken:  # a worker died: every chunk in flight is lost with the pool
                lost = broken + list(running.values())
                running.clear()
                self._kill()
                self.restarts += 1
                for i in lost:
                    attempts[i] += 1
                    if attempts[i] > self.retries:
                        raise ParaservoError(f"chunk {i}: its worker died {attempts[i]} times; giving up")
                log.warning("a worker died: chunks %s run again", sorted(lost))
                queue.extend(sorted(lost, reverse=True))
                self._pool = self._new_pool()

    def _kill(self) -> None:
        pool, self._pool = self._pool, None
        if pool is not None:
            stop_pool(pool)

    def close(self) -> None:
        self._kill()


def dask_modules() -> Any:
    """``distributed``, or :class:`ParaservoError` (one line) when the optional extra is missing."""
    try:
        import dask  # noqa: F401
        import distributed
    except ImportError:
        raise ParaservoError(
            "--dask: needs the optional packages dask and distributed: pip install 'paraservo-viz[cluster]'"
        ) from None
    return distributed


def check_dask_address(address: str) -> None:
    """``local`` or ``tcp://HOST:PORT``, else :class:`ParaservoError` naming what was typed."""
    if address == "local":
        return
    if not DASK_ADDRESS.match(address):
        raise ParaservoError(f"--dask {address!r}: expected 'local' or a scheduler address tcp://HOST:8786")
    if not 1 <= _host_port(address)[1] <= 65535:
        raise ParaservoError(f"--dask {address!r}: the port must be in 1..65535")


def _host_port(address: str) -> tuple[str, int]:
    """(host, port) of a scheduler address that matches :data:`DASK_ADDRESS` (an IPv6 host without
    its brackets)."""
    host, _, port = address.split("://", 1)[1].rpartition(":")
    return host.strip("[]"), int(port)


def probe_scheduler(address: str, timeout: float = CONNECT_TIMEOUT_S) -> None:
    """:class:`ParaservoError` (one line) unless a Dask scheduler at ``address`` answers Dask's
    ``identity`` request within ``timeout`` seconds in all: a silent or unroutable address, an HTTP
    server (which waits for a request and never sends a Dask handshake) and a server of other bytes
    (whose "frame lengths" distributed would try to allocate) are all refused, with nothing but the
    address in the message. Its own event loop, distributed's logs silenced meanwhile. A port where
    nothing listens (connection refused: distributed would retry until the timeout) and a host name
    that does not resolve are said at once."""
    import asyncio

    from distributed.comm import connect

    deadline = time.monotonic() + timeout
    _check_reachable(address, timeout)
    left = deadline - time.monotonic()  # the TCP check's time counts against the same deadline

    async def identity() -> Any:
        comm = await connect(address, timeout=left)
        try:
            await comm.write({"op": "identity", "reply": True})
            return await comm.read()
        finally:
            comm.abort()

    answer: list[Any] = []

    def ask() -> None:
        try:
            answer.append(asyncio.run(asyncio.wait_for(identity(), left)))
        except Exception:  # OSError, TimeoutError, MemoryError or ValueError from junk bytes: no scheduler
            pass

    quiet = logging.getLogger("distributed")
    level = quiet.level
    quiet.setLevel(logging.CRITICAL + 1)
    try:  # a thread of its own: distributed's retries and clean-up cannot stretch the deadline
        thread = threading.Thread(target=ask, name="dask-probe", daemon=True)
        thread.start()
        thread.join(left)
    finally:
        quiet.setLevel(level)
    reply = answer[0] if answer else None
    if not isinstance(reply, dict) or reply.get("type") != "Scheduler":
        raise _no_answer(address, timeout)


def _no_answer(address: str, timeout: float) -> ParaservoError:
    return ParaservoError(f"--dask {address}: no Dask scheduler answered within {timeout:g} s")


def _check_reachable(address: str, timeout: float) -> None:
    """:class:`ParaservoError` at once when ``address``'s host does not resolve, cannot be reached
    or its port refuses a TCP connection, and after ``timeout`` s when it does not answer (then no
    Dask handshake could come within the probe's deadline either: it is not waited for again)."""
    host, port = _host_port(address)
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)
    except (OSError, UnicodeError):
        raise ParaservoError(f"--dask {address}: the host cannot be resolved") from None
    family, kind, proto, _, where = infos[0]
    with socket.socket(family, kind, proto) as s:
        s.settimeout(timeout)
        try:
            s.connect(where)
        except ConnectionRefusedError:
            raise ParaservoError(f"--dask {address}: nothing listens there (connection refused)") from None
        except TimeoutError:
            raise _no_answer(address, timeout) from None
        except OSError as exc:  # e.g. no route to the host
            raise ParaservoError(f"--dask {address}: cannot be reached ({exc.strerror or exc})") from None


class DaskExecutor:
    """Chunks on a Dask cluster: ``address`` ``local`` (a ``LocalCluster`` of ``workers`` processes,
    one thread each, stopped by :meth:`close`) or a scheduler's ``tcp://HOST:PORT``."""

    def __init__(self, address: str = "local", workers: int | None = None, retries: int = RETRIES) -> None:
        check_dask_address(address)
        distributed = dask_modules()
        self.retries = retries
        self._cluster = None
        if address == "local":
            n = workers or available_cores()
            self._cluster = distributed.LocalCluster(
                n_workers=n,
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
                silence_logs=logging.ERROR,
            )
            self._client = distributed.Client(self._cluster)
            self.name = f"Dask LocalCluster of {n} workers"
        else:
            probe_scheduler(address)
            try:
                self._client = distributed.Client(address, timeout=CONNECT_TIMEOUT_S)
            except (OSError, TimeoutError) as exc:
                raise ParaservoError(
                    f"--dask {address}: no Dask scheduler answered within {CONNECT_TIMEOUT_S:g} s ({exc})"
                ) from None
            self.name = f"Dask cluster at {address}"
        self._as_completed = distributed.as_completed
        self.workers = max(1, sum(w.get("nthreads", 1) for w in self._client.scheduler_info()["workers"].values()))

    def map_unordered(
        self, fn: Callable[..., Any], tasks: Sequence[Any], shared: Any = None
    ) -> Iterator[tuple[int, Any]]:
        """Every task submitted at once as a future (a task is small: ``shared`` is scattered to
        every worker once and passed by reference), results taken as they finish."""
        if shared is None:
            futures = self._client.map(fn, list(tasks), retries=self.retries, pure=False)
        else:
            ref = self._client.scatter(shared, broadcast=True, hash=False)
            futures = self._client.map(fn, [ref] * len(tasks), list(tasks), retries=self.retries, pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        try:
            for f in self._as_completed(futures):
                result = f.result()
                i = index[f.key]
                f.release()
                yield i, result
        finally:
            for f in futures:
                if not f.done():
                    f.cancel()

    def close(self) -> None:
        self._client.close()
        if self._cluster is not None:
            self._cluster.close()


#: Most local worker processes per core ``--workers`` may ask for (the runs are CPU-bound: more
#: processes than cores only share them, and each costs its start-up and memory).
WORKERS_PER_CORE = 4


def check_workers(workers: int | None, dask: str | None = None) -> None:
    """ParaservoError (one line) for a ``--workers`` out of range: local processes (no ``dask``, or
    ``local``) at most :data:`WORKERS_PER_CORE` per core of this machine, a cluster's at most 1024."""
    if workers is None:
        return
    local = dask is None or dask == "local"
    cap = WORKERS_PER_CORE * available_cores() if local else 1024
    if not 1 <= workers <= cap:
        why = f" (local processes: {WORKERS_PER_CORE} per core of this machine's {available_cores()})" if local else ""
        raise ParaservoError(f"--workers: must be in 1..{cap}{why}, got {workers}")


def make_executor(workers: int | None = None, dask: str | None = None) -> Executor:
    """The engine the options ask for: ``dask`` (``local`` or an address) or ``workers`` local
    processes (default: every core; 1: this process)."""
    check_workers(workers, dask)
    if dask is not None:
        return DaskExecutor(dask, workers)
    n = available_cores() if workers is None else workers
    return InlineExecutor() if n == 1 else LocalExecutor(n)
