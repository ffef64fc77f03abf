"""The servo's rate under raw websocket clients (issue 5; issue 24 moved these figures out of
tests/test_robustness.py, which keeps the correctness checks: every client served, the servo
stepping on, memory, every disconnect seen).

The app runs in this process as in that test (``AppConfig(port=0, render_without_clients=True,
run_ends=False)``, x5: 250 steps/s nominal) and the servo's steps/s (wall clock) is printed

* over ``--seconds`` with no client (the baseline),
* while five raw viser websocket clients receive the scene and the image stream at once,
* while 100 clients connect, take their first message and leave, one after the other,

each with its ratio to the nominal rate [target: > 0.5, the former test's bound].

Run: ``python bench/app_clients.py [--seconds 3]``. Prints figures only.
"""

from __future__ import annotations

import argparse
import asyncio
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from test_robustness import _client_session, connect_cycles  # noqa: E402  (the test's clients)

from paraservo_viz.app import AppConfig, ServoApp  # noqa: E402


def rate_during(app: ServoApp, work) -> tuple[float, float]:
    """(servo steps/s, seconds) while ``work()`` runs."""
    s = app.session
    t0, k0 = time.monotonic(), s.state().k
    work()
    dt = time.monotonic() - t0
    return (s.state().k - k0) / dt, dt


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=3.0, help="length of the baseline and five-client windows")
    args = ap.parse_args()
    if args.seconds <= 0:
        ap.error("--seconds must be > 0")
    print(f"load average: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    app = ServoApp(AppConfig(port=0, render_without_clients=True, run_ends=False)).start()
    try:
        s = app.session
        s.set_speed(5.0)
        s.run()
        nominal = s.state().speed / s.scenario.dt
        url = f"ws://127.0.0.1:{app.port}"
        time.sleep(0.5)
        rows = [("no client", *rate_during(app, lambda: time.sleep(args.seconds)))]

        async def five():
            return await asyncio.gather(*[_client_session(url, args.seconds) for _ in range(5)])

        rows.append(("5 clients at once", *rate_during(app, lambda: asyncio.run(five()))))
        asyncio.run(connect_cycles(url, 10))  # warm-up
        rows.append(("100 connect/disconnect cycles", *rate_during(app, lambda: asyncio.run(connect_cycles(url, 100)))))
        s.pause()
        print(f"servo steps/s at x5 (nominal {nominal:.0f}):")
        for name, rate, dt in rows:
            print(f"  {name:32s} {rate:6.0f} steps/s over {dt:.1f} s = {rate / nominal:.2f} x nominal [> 0.5]")
    finally:
        app.stop()


if __name__ == "__main__":
    main()
