"""Issue 5: the server and the session under load, long runs, signals; bounded memory."""

from __future__ import annotations

import asyncio
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest
import viser
import websockets
from run_async import run_async

from paraservo_viz.live.recording import Recorder, rss_mb
from paraservo_viz.live.session import ServoSession

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def app():
    from paraservo_viz.app import AppConfig, ServoApp

    a = ServoApp(AppConfig(port=0, render_without_clients=True, run_ends=False)).start()  # runs until paused
    a.session.set_speed(5.0)
    yield a
    a.stop()


async def _client_session(url: str, seconds: float) -> int:
    """A raw viser websocket client: receives the scene and the stream for ``seconds``; bytes received."""
    got = 0
    async with websockets.connect(url, subprotocols=[f"viser-v{viser.__version__}"], max_size=None) as ws:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            try:
                msg = await asyncio.wait_for(ws.recv(), timeout=max(0.01, end - time.monotonic()))
                got += len(msg)
            except asyncio.TimeoutError:
                break
    return got


async def connect_cycles(url: str, n: int) -> None:
    """``n`` viser websocket clients one after the other: each connects, takes its first message, leaves."""
    for _ in range(n):
        async with websockets.connect(url, subprotocols=[f"viser-v{viser.__version__}"], max_size=None) as ws:
            await ws.recv()


def _http_ok(port: int) -> bool:
    with urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=5) as r:
        return r.status == 200


def test_five_clients_at_once_are_served_and_the_servo_runs_on(app):
    """Five raw websocket clients at once each get the scene and a stream of images while the
    servo steps on (its steps/s under them: ``bench/app_clients.py``; issue 24, no rates here)."""
    s = app.session
    s.reset()
    s.run()
    k0 = s.state().k
    url = f"ws://127.0.0.1:{app.port}"

    async def five():
        return await asyncio.gather(*[_client_session(url, 3.0) for _ in range(5)])

    received = run_async(five())
    st = s.state()
    s.pause()
    assert all(r > 50_000 for r in received)  # each got the scene and a stream of images
    assert st.running and st.message is None and st.k > k0  # the servo stepped on, never paused itself
    assert _http_ok(app.port)


def test_hundred_connect_disconnect_cycles(app):
    s = app.session
    s.reset()
    s.run()
    url = f"ws://127.0.0.1:{app.port}"

    run_async(connect_cycles(url, 10))  # warm-up
    time.sleep(0.5)
    before = rss_mb()
    k0 = s.state().k
    run_async(connect_cycles(url, 100))
    k1 = s.state().k
    time.sleep(1.0)
    after = rss_mb()
    s.pause()
    assert s.state().message is None  # the servo never paused itself
    assert k1 > k0  # and stepped on meanwhile (its steps/s: bench/app_clients.py)
    assert after - before < 60, f"memory grew by {after - before:.0f} MB over 100 cycles"
    assert _http_ok(app.port)
    deadline = time.monotonic() + 10
    while app.server.get_clients() and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not app.server.get_clients()  # every disconnect was seen


def test_long_run_memory_is_bounded(paper):
    """A run 5x the recording's capacity (the 100k-step run with its rates: bench/long_run.py):
    the recording stays within capacity, the user is told, and memory grows by less than 1 KB a
    step after the first 200 (6 MB over 6000 steps; 1.4 MB was measured over 20k steps, mostly
    the preallocated recording)."""
    warm, steps, capacity = 200, 6_000, 1_200
    s = ServoSession(paper, capacity=capacity)
    for _ in range(warm):  # the first steps' one-off allocations (imports, caches) are not growth
        s.step()
    start = rss_mb()
    for _ in range(steps - warm):
        s.step()
    assert s.state().k == steps
    assert s.state().recorded <= capacity
    assert any("dropped" in w for w in s.state().warnings)  # the user is told
    tr = s.trajectory()
    assert tr.t[0] == 0.0 and tr.t[-1] == pytest.approx((steps - 1) * paper.dt)
    assert np.all(np.diff(tr.t) > 0)
    assert rss_mb() - start < steps / 1000  # [MB]: 1 KB a step


def test_recorder_memory_is_preallocated():
    r = Recorder(3, capacity=1000)
    cols = [r.series(n) for n in ("t",)]
    assert len(cols[0]) == 0
    assert r._t.nbytes == 8000  # fixed at construction: appends never grow it


def _start_app(*args: str) -> tuple[subprocess.Popen, int]:
    sock = socket.socket()
    sock.bind(("127.0.0.1", 0))
    port = sock.getsockname()[1]
    sock.close()
    p = subprocess.Popen(
        [sys.executable, str(ROOT / "app.py"), "--port", str(port), *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=ROOT,
    )
    deadline = time.monotonic() + 60
    line = ""
    while time.monotonic() < deadline:
        line = p.stdout.readline()
        if "running at" in line or p.poll() is not None:
            break
    host = args[args.index("--host") + 1] if "--host" in args else "127.0.0.1"
    assert f"running at http://{host}:{port}" in line, line + (p.stderr.read() if p.poll() is not None else "")
    return p, port


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_stops_cleanly_and_frees_the_port(sig):
    p, port = _start_app("--run")
    assert _http_ok(port)
    p.send_signal(sig)
    out, err = p.communicate(timeout=20)
    assert p.returncode == 0, err
    assert "stopped" in out
    assert "Traceback" not in err
    s = socket.socket()
    s.bind(("127.0.0.1", port))  # free again
    s.close()


def test_binds_loopback_by_default_and_warns_otherwise():
    p, port = _start_app()
    try:
        conns = (
            subprocess.run(["ss", "-ltnH"], capture_output=True, text=True).stdout
            if Path("/usr/bin/ss").exists() or Path("/bin/ss").exists()
            else ""
        )
        if conns:
            mine = [ln for ln in conns.splitlines() if f":{port} " in ln]
            assert mine and all("127.0.0.1:" in ln for ln in mine)
    finally:
        p.send_signal(signal.SIGINT)
        p.communicate(timeout=20)
    p, port = _start_app("--host", "127.0.0.2")
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=20)
    assert "no authentication" in err


@pytest.mark.parametrize(
    "args, words",
    [
        (["--scenario", "/nope.json"], "cannot read"),
        (["--port", "70000"], "--port"),
        (["--host", ""], "--host is empty"),
        (["--bogus"], "unrecognized"),
        (["--scene-hz", "0"], "--scene-hz"),
        (["--scene-hz", "1e400"], "argument --scene-hz: must be a finite number, got 1e400"),  # not inf
        (["--port", "9" * 400], "argument --port: must be an integer of at most 40 digits, got a 400-digit"),
    ],
)
def test_app_bad_arguments(args, words):
    r = subprocess.run(
        [sys.executable, str(ROOT / "app.py"), *args], capture_output=True, text=True, cwd=ROOT, timeout=60
    )
    assert r.returncode == 2
    assert words in r.stderr and len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr
