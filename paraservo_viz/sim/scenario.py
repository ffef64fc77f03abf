"""Scenarios: lines, camera, initial and desired poses, control law and sensor settings.

``Scenario.paper()`` is the simulation of the paper's Section 4. Scenario files (JSON, format
version 1, documented in README.md; example: ``assets/paper_scenario.json``) are read by
:mod:`.scenario_file`. Every invalid input raises :class:`ScenarioError` whose one-line message
names the key path and the reason.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from ..control import AdaptiveGain, ControlLaw
from ..core.camera import ParaCatadioptricCamera
from ..core.kernels import FloatArray
from ..core.lines import Lines, normalize_pluecker
from ..errors import ScenarioError
from .validate import check_range, numbers

FORMAT_VERSION = 1
#: Scenario files larger than this are refused before parsing.
MAX_FILE_BYTES = 1 << 20
MAX_LINES = 1000
#: Where the features come from: "analytic" = the model (+ noisy points of each arc when noise > 0),
#: "image" = extracted from the rendered image itself (paraservo_viz.imaging.image_sensor, OpenCV).
FEATURE_SOURCES: tuple[str, ...] = ("analytic", "image")
MAX_DT = 1.0
MAX_NOISE_PX = 50.0
MAX_STEPS = 10_000_000

#: Section 4 of the paper: world-frame Pluecker coordinates (rounded to 4 decimals there).
PAPER_LINES_U = ((0.0, 1.0, 0.0), (0.0, 0.9806, 0.1961), (0.9623, 0.1925, 0.1925))
PAPER_LINES_N = ((0.0, 0.0, -1.0), (0.0, -0.1961, 0.9806), (0.1961, 0.0, -0.9806))
PAPER_INITIAL_POSE = (0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
PAPER_DESIRED_POSE = (0.1, 0.1, 1.1, math.pi / 8, math.pi / 8, math.pi / 8)


def check_pose(r: Any, where: str) -> FloatArray:
    """A pose vector (t [m], theta u [rad]): 6 finite numbers with |theta u| <= pi."""
    a = numbers(r, where, shape=(6,))
    if np.linalg.norm(a[3:]) > math.pi + 1e-9:
        raise ScenarioError(where, f"rotation |theta u| = {np.linalg.norm(a[3:]):.4g} rad exceeds pi")
    if np.linalg.norm(a[:3]) > 1e3:
        raise ScenarioError(where, "translation is over 1 km: not a sensible pose")
    return a


@dataclass(frozen=True, eq=False)
class Scenario:
    """Everything a servo run needs. Poses are cMo vectors (t [m], theta u [rad]); dt in s."""

    lines: Lines
    camera: ParaCatadioptricCamera = field(default_factory=ParaCatadioptricCamera)
    initial_pose: FloatArray = field(default_factory=lambda: np.array(PAPER_INITIAL_POSE))
    desired_pose: FloatArray = field(default_factory=lambda: np.array(PAPER_DESIRED_POSE))
    control: ControlLaw = field(default_factory=ControlLaw)
    dt: float = 0.02
    noise_px: float = 0.0
    seed: int = 0
    points_per_line: int = 50
    feature_source: Literal["analytic", "image"] = "analytic"
    stop_tolerance: float = 1e-9
    max_steps: int = 5000
    name: str = "custom"

    def __post_init__(self) -> None:
        if len(self.lines) < 3:
            raise ScenarioError(
                "lines", f"at least 3 lines are needed to control 6 DOF (rank 2 each), got {len(self.lines)}"
            )
        if len(self.lines) > MAX_LINES:
            raise ScenarioError("lines", f"at most {MAX_LINES} lines, got {len(self.lines)}")
        _check_duplicates(self.lines)
        object.__setattr__(self, "initial_pose", check_pose(self.initial_pose, "initial_pose"))
        object.__setattr__(self, "desired_pose", check_pose(self.desired_pose, "desired_pose"))
        check_range(self.dt, "control.dt", 0.0, MAX_DT, open_low=True)
        check_range(self.noise_px, "noise.pixels", 0.0, MAX_NOISE_PX)
        check_range(self.stop_tolerance, "stop.tolerance", 0.0, 1e3)
        for name, where, lo, hi in (
            ("seed", "noise.seed", 0, 2**63 - 1),
            ("points_per_line", "noise.points_per_line", 3, 10_000),
            ("max_steps", "stop.max_steps", 1, MAX_STEPS),
        ):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not lo <= v <= hi:
                raise ScenarioError(where, f"must be an integer in {lo}..{hi}, got {v!r}")
        if self.feature_source not in FEATURE_SOURCES:
            raise ScenarioError("features", f"must be one of {', '.join(FEATURE_SOURCES)}, got {self.feature_source!r}")
        for name in ("dt", "noise_px", "stop_tolerance"):
            object.__setattr__(self, name, float(getattr(self, name)))

    def replace(self, **changes: Any) -> Scenario:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    @classmethod
    def paper(cls) -> Scenario:
        """Section 4 of the paper: r_i, r_d, its three lines (re-orthogonalised), 1 px noise."""
        n, u, notes = normalize_pluecker(PAPER_LINES_N, PAPER_LINES_U)
        return cls(lines=Lines(n=n, u=u, corrections=tuple(notes)), noise_px=1.0, name="paper")

    # ---- JSON ---------------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """The scenario as a version-1 JSON object (lines as Pluecker, or points for segments)."""
        if self.lines.segments is not None:
            lines = [{"points": seg.tolist()} for seg in self.lines.segments]
        else:
            lines = [{"n": n.tolist(), "u": u.tolist()} for n, u in zip(self.lines.n, self.lines.u)]
        g = self.control.gain
        gain: Any = dataclasses.asdict(g) if isinstance(g, AdaptiveGain) else g
        return {
            "version": FORMAT_VERSION,
            "name": self.name,
            "camera": self.camera.to_dict(),
            "lines": lines,
            "initial_pose": self.initial_pose.tolist(),
            "desired_pose": self.desired_pose.tolist(),
            "control": {
                "gain": gain,
                "dt": self.dt,
                "interaction": self.control.interaction,
                "sv_threshold": self.control.sv_threshold,
                "max_linear_speed": self.control.max_linear_speed,
                "max_angular_speed": self.control.max_angular_speed,
            },
            "noise": {"pixels": self.noise_px, "seed": self.seed, "points_per_line": self.points_per_line},
            "features": self.feature_source,
            "stop": {"tolerance": self.stop_tolerance, "max_steps": self.max_steps},
        }

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2)


def _check_duplicates(lines: Lines) -> None:
    n, u = lines.n, lines.u
    for i in range(len(n)):
        for j in range(i):
            for sign in (1.0, -1.0):
                if np.allclose(u[i], sign * u[j], atol=1e-9) and np.allclose(n[i], sign * n[j], atol=1e-9):
                    raise ScenarioError(f"lines[{i}]", f"is the same line as lines[{j}]")
