"""Load time of scenario files with 10, 100 and 1000 lines (MAX_LINES, the documented maximum).

Each file is the paper's scenario with its lines replaced by random distinct lines near the
camera (half Pluecker, half two-point segments, mixed in one file), written to a temporary file
and read by ``load_scenario`` (parse, validation, Pluecker normalisation, duplicate check, the
images at the initial and desired poses). Prints the best of 5 loads for each size [s].

    python bench/scenario_load.py
"""

from __future__ import annotations

import json
import tempfile
import time
from pathlib import Path

import numpy as np

from paraservo_viz.core.camera import ParaCatadioptricCamera
from paraservo_viz.core.lines import Lines
from paraservo_viz.core.se3 import pose_to_matrix
from paraservo_viz.scenario.scenario import MAX_LINES
from paraservo_viz.scenario.scenario_file import load_scenario
from paraservo_viz.sensors import OmniLineSensor

ASSET = Path(__file__).resolve().parents[1] / "assets" / "paper_scenario.json"


def random_lines(count: int, rng: np.random.Generator, poses: list) -> list[dict]:
    """``count`` random lines about 1-2 m below the paper's camera, even ones as Pluecker, odd ones
    as points, each with a usable image at both ``poses`` (cMo vectors)."""
    sensor = OmniLineSensor(ParaCatadioptricCamera())
    out: list[dict] = []
    while len(out) < count:
        P = rng.uniform([-1.0, -1.0, -0.5], [1.0, 1.0, 0.5])
        u = rng.normal(size=3)
        u /= np.linalg.norm(u)
        ends = np.stack([P - 0.5 * u, P + 0.5 * u])
        finite = len(out) % 2 == 1
        lines = Lines(n=np.cross(P, u)[None], u=u[None], segments=ends[None] if finite else None)
        ok = True
        for pose in poses:
            cMo = pose_to_matrix(pose)
            n_c, u_c = lines.in_camera(cMo)
            good, near = sensor.usable(n_c, u_c, lines.segments_in(cMo))
            ok &= bool(good[0] and not near[0])
        if ok:
            out.append({"points": ends.tolist()} if finite else {"n": lines.n[0].tolist(), "u": u.tolist()})
    return out


def main() -> None:
    rng = np.random.default_rng(0)
    base = json.loads(ASSET.read_text())
    with tempfile.TemporaryDirectory() as tmp:
        for count in (10, 100, MAX_LINES):
            d = dict(base, lines=random_lines(count, rng, [base["initial_pose"], base["desired_pose"]]))
            path = Path(tmp) / f"lines{count}.json"
            path.write_text(json.dumps(d))
            best = float("inf")
            for _ in range(5):
                t0 = time.perf_counter()
                sc = load_scenario(path)
                best = min(best, time.perf_counter() - t0)
            assert len(sc.lines) == count
            print(f"{count:5d} lines ({path.stat().st_size / 1024:.0f} KiB): {best * 1e3:8.1f} ms per load")


if __name__ == "__main__":
    main()
