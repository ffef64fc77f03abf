"""``python app.py`` as a process: a busy port, a host that cannot be bound, Ctrl-C and SIGTERM in
every state (serving, loading a scenario, a stop that hangs), the URL of an IPv6 host.

A hang fails through the timeouts (of ``wait`` and of reading the output), never through a timed
assertion."""

from __future__ import annotations

import os
import select
import signal
import socket
import subprocess
import sys
from pathlib import Path

import pytest
from child_signals import IGNORING_SIGINT, signal_state

from paraservo_viz.app.main import check_address
from paraservo_viz.app.urls import app_url
from paraservo_viz.errors import ParaservoError

ROOT = Path(__file__).resolve().parents[2]
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}
TIMEOUT = 120  # generous: the machine may be loaded; only a hang reaches it


def start(*args: str, code: str | None = None) -> subprocess.Popen:
    cmd = [sys.executable, "-c", code] if code else [sys.executable, str(ROOT / "app.py"), *args]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=ROOT, env=ENV)


def read_until(p: subprocess.Popen, marker: bytes) -> bytes:
    """stdout up to the line holding ``marker`` (within TIMEOUT, else the test fails)."""
    seen = b""
    while marker not in seen:
        ready, _, _ = select.select([p.stdout], [], [], TIMEOUT)
        assert ready, f"no {marker!r} within {TIMEOUT} s: {seen[-300:]!r}"
        chunk = os.read(p.stdout.fileno(), 65536)
        assert chunk, f"the app ended before {marker!r}: {p.wait()} {p.stderr.read()[-500:]!r}"
        seen += chunk
    return seen


def finish(p: subprocess.Popen) -> tuple[int, str]:
    """The exit status (a hang: the test fails by the timeout) and stderr but the scenario's notes."""
    code = p.wait(TIMEOUT)
    lines = [ln for ln in p.stderr.read().decode().splitlines() if not ln.startswith("note: lines[")]
    return code, "\n".join(lines)


def errors_only(p: subprocess.Popen) -> tuple[int, list[str]]:
    code, err = finish(p)
    return code, err.splitlines()


@pytest.fixture
def busy_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        yield s.getsockname()[1]


def test_a_busy_port_is_an_error_and_next_free_port_serves_beside_it(busy_port):
    code, err = errors_only(start("--port", str(busy_port)))
    assert code == 2
    assert err == [f"error: --port {busy_port}: already in use on 127.0.0.1 (--next-free-port takes the next free one)"]
    p = start("--port", str(busy_port), "--next-free-port")
    out = read_until(p, b"running at")
    url = out.decode().split("running at ")[1].split()[0]
    port = int(url.rsplit(":", 1)[1])
    assert url == f"http://127.0.0.1:{port}" and port != busy_port
    p.send_signal(signal.SIGTERM)
    code, err = finish(p)
    assert code == 0 and err == f"note: port {busy_port} is in use: serving on {port}", err
    with pytest.raises(ParaservoError, match=f"--port {busy_port}: already in use"):
        check_address("127.0.0.1", busy_port)
    assert check_address("127.0.0.1", busy_port, next_free=True) != busy_port


def test_the_last_port_busy_with_next_free_port_says_there_is_none_after_it():
    """--next-free-port at 65535: no "the next 0 ports" (nothing after it to try)."""
    with socket.socket() as s:
        try:
            s.bind(("127.0.0.1", 65535))
            s.listen()
        except OSError:
            pass  # taken by another process: busy all the same
        with pytest.raises(ParaservoError) as info:
            check_address("127.0.0.1", 65535, next_free=True)
    assert str(info.value) == "--port 65535: already in use on 127.0.0.1, and no port after it to try"


@pytest.mark.parametrize(
    "host, words", [("nonexistent.invalid", "cannot be resolved"), ("8.8.8.8", "cannot listen there")]
)
def test_a_host_that_cannot_be_bound_is_an_error(host, words):
    code, err = errors_only(start("--host", host, "--port", "0"))
    assert code == 2 and len(err) == 1 and err[0].startswith(f"error: --host {host}: {words}"), err


def test_a_signal_ends_the_app_while_it_serves():
    p = start("--port", "0", "--run")
    read_until(p, b"running at")
    p.send_signal(signal.SIGINT)
    code, err = finish(p)
    assert code == 0 and err == "", err
    assert b"stopped" in p.stdout.read()


#: The app with a scenario load that never ends (pure Python: the GIL is released as usual).
LOADING = (
    "import sys, paraservo_viz.scenario as s\n"
    "def load(spec):\n"
    "    print('loading', flush=True)\n"
    "    while True: pass\n"
    "s.resolve_scenario = load\n"
    "from paraservo_viz.app.main import main\n"
    "sys.exit(main(['--port', '0']))\n"
)
#: The app whose stop never returns (e.g. a thread that does not join).
STUCK_STOP = (
    "import sys, time, paraservo_viz.app.servo_app as a\n"
    "def stop(self):\n"
    "    while True: time.sleep(1)\n"
    "a.ServoApp.stop = stop\n"
    "from paraservo_viz.app.main import main\n"
    "sys.exit(main(['--port', '0']))\n"
)


@pytest.mark.parametrize("sig, status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_ends_a_scenario_load(sig, status):
    p = start(code=LOADING)
    read_until(p, b"loading")
    p.send_signal(sig)
    code, err = finish(p)
    assert code == status and err == "interrupted", err


def test_a_signal_ends_the_app_when_its_stop_hangs():
    p = start(code=STUCK_STOP)
    read_until(p, b"running at")
    p.send_signal(signal.SIGTERM)
    code, err = finish(p)
    assert code == 0 and err == "", err


def test_an_app_started_with_sigint_ignored_keeps_it_and_stops_on_sigterm():
    """As every command (tests/test_cli.py): SIGINT ignored at the start stays ignored."""
    cmd = [sys.executable, "-c", IGNORING_SIGINT, str(ROOT / "app.py"), "--port", "0"]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=ROOT, env=ENV)
    try:
        read_until(p, b"running at")
        assert "SigIgn yes" in signal_state(p.pid), signal_state(p.pid)
        p.send_signal(signal.SIGINT)
        with pytest.raises(subprocess.TimeoutExpired):
            p.wait(timeout=1.5)
        state = signal_state(p.pid, signal.SIGTERM)  # said if it does not end
        p.send_signal(signal.SIGTERM)
        try:
            p.wait(TIMEOUT)
        except subprocess.TimeoutExpired:
            pytest.fail(f"not ended {TIMEOUT} s after its SIGTERM ({state})")
    finally:
        if p.poll() is None:
            p.kill()
            p.wait(30)
    code, err = finish(p)
    assert code == 0 and err == "", err


def _has_ipv6_loopback() -> bool:
    try:
        with socket.socket(socket.AF_INET6) as s:
            s.bind(("::1", 0))
        return True
    except OSError:
        return False


def test_ipv6_urls_are_in_brackets():
    assert app_url("::1", 8080) == "http://[::1]:8080"
    assert app_url("::", 8080) == "http://[::1]:8080"
    assert app_url("0.0.0.0", 8080) == "http://127.0.0.1:8080"
    assert app_url("localhost", 1) == "http://localhost:1"
    if not _has_ipv6_loopback():
        return  # the formatting above is what the app prints; no IPv6 here to serve on
    p = start("--host", "::1", "--port", "0")
    out = read_until(p, b"running at").decode()
    url = out.split("running at ")[1].split()[0]
    assert url.startswith("http://[::1]:"), url
    p.send_signal(signal.SIGTERM)
    assert finish(p)[0] == 0
