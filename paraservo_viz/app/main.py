"""``python app.py [--host H] [--port P] [--scenario paper|FILE.json]``: start the app, print its URL."""

from __future__ import annotations

import signal
import sys
import threading
from collections.abc import Sequence

from ..console import Parser, log_path, setup_logging
from ..errors import ParaservoError


def main(argv: Sequence[str] | None = None) -> int:
    setup_logging()
    parser = Parser(prog="app.py", description="paraservo-viz: interactive paracatadioptric visual servoing from lines")
    parser.add_argument(
        "--host",
        default="127.0.0.1",
        help="address to bind (default 127.0.0.1; 0.0.0.0 exposes the app, which has no authentication)",
    )
    parser.add_argument("--port", type=int, default=8080, help="port (0 = any free port)")
    parser.add_argument("--scenario", default="paper", help="'paper' or a scenario JSON file")
    parser.add_argument("--run", action="store_true", help="start the servo right away")
    parser.add_argument(
        "--scene-hz",
        type=float,
        default=10.0,
        help="3D view updates per second (lower it, e.g. 1, for browsers without a GPU)",
    )
    try:
        args = parser.parse_args(argv)
        if not 0 <= args.port <= 65535:
            raise ParaservoError(f"--port must be in 0..65535, got {args.port}")
        if not 0.2 <= args.scene_hz <= 30:
            raise ParaservoError(f"--scene-hz must be in [0.2, 30], got {args.scene_hz:g}")
        from ..scenario import resolve_scenario
        from .config import AppConfig
        from .servo_app import ServoApp

        scenario = resolve_scenario(args.scenario)
        for note in scenario.lines.corrections:
            print(f"note: {note}", file=sys.stderr)
        if args.host not in ("127.0.0.1", "localhost", "::1"):
            print(
                f"warning: binding to {args.host}: anyone who can reach this machine can control the app "
                "(no authentication)",
                file=sys.stderr,
            )
        try:
            app = ServoApp(
                AppConfig(
                    host=args.host, port=args.port, scenario=args.scenario, autostart=args.run, scene_hz=args.scene_hz
                ),
                scenario,
            )
        except OSError as exc:
            raise ParaservoError(f"cannot listen on {args.host}:{args.port}: {exc.strerror or exc}") from None
    except ParaservoError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except Exception as exc:
        import logging

        logging.getLogger("paraservo_viz").exception("start-up failed")
        print(f"internal error: {type(exc).__name__}: {exc} (details in {log_path()})", file=sys.stderr)
        return 1

    done = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: done.set())
    signal.signal(signal.SIGINT, lambda *_: done.set())
    app.start()
    print(f"paraservo-viz running at {app.url}  (scenario: {scenario.name}; Ctrl-C to stop)", flush=True)
    try:
        while not done.wait(0.5):
            pass
    finally:
        app.stop()
        print("stopped", flush=True)
    return 0
