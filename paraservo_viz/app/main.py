"""``python app.py [--host H] [--port P] [--next-free-port] [--scenario paper|FILE.json]``: start
the app, print its URL.

* The address is checked before anything is loaded (:func:`check_address`): a host that does not
  resolve within :data:`RESOLVE_TIMEOUT_S` or cannot be bound here (``8.8.8.8``), and a busy port,
  are one-line errors (exit 2); ``--next-free-port`` takes the next free port instead. (viser
  itself would silently move to P+1, and for an unbindable host try 1000 ports and never serve.)
* Ctrl-C and SIGTERM end the app within ~2 s in every state: the start-up (loading the scenario,
  building the app) runs in a thread the main thread waits for, so a signal is seen even while a
  long load blocks; once serving, the stop has a deadline, after which the process exits anyway;
  a second signal exits at once.
* IPv6 addresses are printed in brackets (``http://[::1]:8080``: :func:`~paraservo_viz.app.urls.app_url`).
"""

from __future__ import annotations

import errno
import logging
import os
import signal
import socket
import sys
import threading
from collections.abc import Callable, Sequence
from typing import Any

from ..console import EXIT_BAD_INPUT, Parser, finite_float, log_where, open_std_streams, option_int, say, setup_logging
from ..errors import ParaservoError
from .config import SCENE_HZ_RANGE
from .urls import app_url

log = logging.getLogger("paraservo_viz")
#: How long the host name may take to resolve [s] (a DNS that does not answer).
RESOLVE_TIMEOUT_S = 4.0
#: How long stopping the app may take once asked [s], then the process exits anyway.
STOP_TIMEOUT_S = 1.5
#: How many ports --next-free-port tries after the one asked.
NEXT_PORTS = 100
#: Exit status of a start-up ended by a signal (128 + the signal's number, the shell's convention).
EXIT_SIGNAL = {signal.SIGINT: 130, signal.SIGTERM: 143}


def build_parser() -> Parser:
    parser = Parser(prog="app.py", description="paraservo-viz: interactive paracatadioptric visual servoing from lines")
    parser.add_argument(
        "--host",
        default="127.0.0.1",
        help="address to bind (default 127.0.0.1; 0.0.0.0 exposes the app, which has no authentication)",
    )
    parser.add_argument(
        "--port", type=option_int, default=8080, help="port (0 = any free port); a busy port is an error"
    )
    parser.add_argument(
        "--next-free-port", action="store_true", help="if --port is busy, serve on the next free port after it"
    )
    parser.add_argument("--scenario", default="paper", help="'paper' or a scenario JSON file")
    parser.add_argument("--run", action="store_true", help="start the servo right away")
    parser.add_argument(
        "--scene-hz",
        type=finite_float,
        default=10.0,
        help="a new page's 3D view updates per second (each page can change its own; e.g. 1 without a GPU)",
    )
    return parser


def _resolve(host: str, port: int) -> list[tuple[Any, ...]]:
    """getaddrinfo of the address to listen on, within :data:`RESOLVE_TIMEOUT_S` (a thread: the
    resolver has no timeout of its own)."""
    found: list[Any] = []

    def ask() -> None:
        try:
            found.append(socket.getaddrinfo(host, port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE))
        except OSError as exc:
            found.append(exc)

    t = threading.Thread(target=ask, name="resolve", daemon=True)
    t.start()
    t.join(RESOLVE_TIMEOUT_S)
    if not found:
        raise ParaservoError(f"--host {host}: did not resolve within {RESOLVE_TIMEOUT_S:g} s")
    if isinstance(found[0], OSError):
        raise ParaservoError(f"--host {host}: cannot be resolved ({found[0].strerror or found[0]})")
    return found[0]


def _bind_error(host: str, port: int) -> OSError | None:
    """The error of binding every address of ``host`` at ``port`` as the server will (SO_REUSEADDR,
    IPv6 sockets IPv6 only), or None when all bind."""
    for family, kind, proto, _, address in _resolve(host, port):
        with socket.socket(family, kind, proto) as s:
            s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            if family == socket.AF_INET6:
                s.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_V6ONLY, 1)
            try:
                s.bind(address)
            except OSError as exc:
                return exc
    return None


def check_address(host: str, port: int, next_free: bool = False) -> int:
    """The port to serve on: ``port`` if ``host`` can listen there; with ``next_free`` the first
    free one of the next :data:`NEXT_PORTS`; else :class:`ParaservoError` naming what was typed."""
    last = min(port + (NEXT_PORTS if next_free and port else 0), 65535)
    for candidate in range(port, last + 1):
        exc = _bind_error(host, candidate)
        if exc is None:
            return candidate
        if exc.errno != errno.EADDRINUSE:
            raise ParaservoError(f"--host {host}: cannot listen there ({exc.strerror or exc})")
    if next_free and last > port:
        raise ParaservoError(f"--port {port}: it and the next {last - port} ports are in use on {host}")
    if next_free and port:
        raise ParaservoError(f"--port {port}: already in use on {host}, and no port after it to try")
    raise ParaservoError(f"--port {port}: already in use on {host} (--next-free-port takes the next free one)")


class Signals:
    """SIGINT and SIGTERM: the first sets :attr:`asked` (and remembers which), a second one
    ends the process at once. A signal the process was started with ignored (SIGINT in a
    background job of a non-interactive shell) stays ignored, as in every command."""

    def __init__(self) -> None:
        self.asked = threading.Event()
        self.which: int | None = None
        for sig in EXIT_SIGNAL:
            if signal.getsignal(sig) is not signal.SIG_IGN:
                signal.signal(sig, self._on_signal)

    def _on_signal(self, signum: int, frame: Any) -> None:
        if self.asked.is_set():
            exit_now(EXIT_SIGNAL.get(signum, 1))
        self.which = signum
        self.asked.set()


def exit_now(code: int) -> None:
    """End the process without waiting for threads that may be stuck (a callback in a long
    computation, a thread pool's workers): the streams and the log are flushed first."""
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError, AttributeError):
            pass
    logging.shutdown()
    os._exit(code)


def _in_thread(fn: Callable[[], Any], signals: Signals) -> Any:
    """``fn()`` run in a thread while the main thread stays free for signals; a signal first:
    ``interrupted``, the process ends (the thread may be blocked in a long load)."""
    result: list[Any] = []

    def work() -> None:
        try:
            result.append((True, fn()))
        except BaseException as exc:  # handed to the main thread
            result.append((False, exc))

    t = threading.Thread(target=work, name="start-up", daemon=True)
    t.start()
    while t.is_alive() and not signals.asked.wait(0.05):
        pass
    if not result:  # a signal came first
        say("interrupted")
        exit_now(EXIT_SIGNAL.get(signals.which or signal.SIGINT, 130))
    ok, value = result[0]
    if not ok:
        raise value
    return value


def _start(args: Any) -> Any:
    """Check the address, load the scenario, build the app (serving from here on)."""
    port = check_address(args.host, args.port, args.next_free_port)
    if port != args.port:
        say(f"note: port {args.port} is in use: serving on {port}")
    from ..scenario import resolve_scenario
    from .config import AppConfig

    scenario = resolve_scenario(args.scenario)  # a bad scenario refused before viser's imports
    for note in scenario.lines.corrections:
        say(f"note: {note}")
    if args.host not in ("127.0.0.1", "localhost", "::1"):
        say(
            f"warning: binding to {args.host}: anyone who can reach this machine can control the app "
            "(no authentication)"
        )
    config = AppConfig(host=args.host, port=port, scenario=args.scenario, autostart=args.run, scene_hz=args.scene_hz)
    from .servo_app import ServoApp

    try:
        app = ServoApp(config, scenario)
    except OSError as exc:
        raise ParaservoError(f"cannot listen on {app_url(args.host, port)}: {exc.strerror or exc}") from None
    if port and app.port != port:  # taken between the check and the server's bind: viser moved on
        app.stop()
        raise ParaservoError(f"--port {port}: already in use on {args.host} (--next-free-port takes the next free one)")
    return app, scenario


def _check_args(args: Any) -> None:
    if not args.host.strip():
        raise ParaservoError("--host is empty: give a host name or address (default 127.0.0.1)")
    if not 0 <= args.port <= 65535:
        raise ParaservoError(f"--port must be in 0..65535, got {args.port}")
    lo, hi = SCENE_HZ_RANGE
    if not lo <= args.scene_hz <= hi:
        raise ParaservoError(f"--scene-hz must be in [{lo:g}, {hi:g}], got {args.scene_hz:g}")


def main(argv: Sequence[str] | None = None) -> int:
    open_std_streams()
    setup_logging()
    try:
        args = build_parser().parse_args(argv)
        _check_args(args)
    except ParaservoError as exc:
        say(f"error: {exc}")
        return EXIT_BAD_INPUT
    signals = Signals()
    try:
        app, scenario = _in_thread(lambda: _start(args), signals)
    except ParaservoError as exc:
        say(f"error: {exc}")
        return EXIT_BAD_INPUT
    except Exception as exc:
        log.exception("start-up failed")
        say(f"internal error: {type(exc).__name__}: {exc} ({log_where()})")
        return 1
    return _serve(app, scenario, signals)


def _serve(app: Any, scenario: Any, signals: Signals) -> int:
    """Run until a signal, then stop within :data:`STOP_TIMEOUT_S` (or exit regardless)."""
    stopper = threading.Thread(target=app.stop, name="stop", daemon=True)
    try:
        app.start()
        try:
            print(
                f"paraservo-viz running at {app_url(app.config.host, app.port)}  "
                f"(scenario: {scenario.name}; Ctrl-C to stop)",
                flush=True,
            )
        except OSError:
            pass  # stdout gone (a closed pipe): the app serves all the same
        while not signals.asked.wait(0.5):
            pass
    finally:
        stopper.start()
        stopper.join(STOP_TIMEOUT_S)
        try:
            print("stopped", flush=True)
        except OSError:
            pass
    exit_now(0)
    return 0
