"""Scenarios: lines, camera, initial and desired poses, control law and sensor settings.

``Scenario.paper()`` is the simulation of the paper's Section 4. Scenario files (JSON, format
versions 1 and 2, documented in README.md; example: ``assets/paper_scenario.json``) are read by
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
from ..core.unified import CentralCamera, UnifiedCamera
from ..errors import ScenarioError
from ..inputs import describe, printable
from ..sensors import check_feature_set
from .imaging_config import ImagingConfig
from .robot_config import RobotConfig
from .scene_config import with_image_keys
from .validate import check_camera, check_integer, check_range, numbers

FORMAT_VERSION = 1
#: The format versions read: 1 (the paper's camera, a free-flying camera) and 2, which adds the
#: camera models (``camera.model``: :mod:`.camera_config`) and the ``robot`` key (:mod:`.robot_config`).
#: A scenario is written as version 1 when it needs nothing of version 2.
FORMAT_VERSIONS = (1, 2)
#: Format version of a file with a "robot" key (an eye-in-hand arm: :mod:`.robot_config`).
ROBOT_FORMAT_VERSION = 2
#: Scenario files larger than this are refused before parsing.
MAX_FILE_BYTES = 1 << 20
MAX_LINES = 1000
#: Where the features come from: "analytic" = the model (+ noisy points of each arc when noise > 0),
#: "image" = extracted from the rendered image itself (paraservo_viz.imaging.image_sensor, OpenCV),
#: "tracked" = the moving-edge tracker in the camera image of the scene (paraservo_viz.imaging.tracker_sensor).
FEATURE_SOURCES: tuple[str, ...] = ("analytic", "image", "tracked")
#: Control period dt [s]: 1 us (a fast embedded loop) to 1 s.
MIN_DT, MAX_DT = 1e-6, 1.0
MAX_NOISE_PX = 50.0
MAX_STEPS = 10_000_000
#: stop.tolerance on |s - s*| in the units of the sensor's own features (1/m for the paper's camera,
#: dimensionless for a unified camera, whose s = (n_x, n_y)/n_z is a_p times the paper's): above it a
#: run may "converge" before moving.
MAX_TOLERANCE = 1.0
MAX_NAME = 200

#: Section 4 of the paper: world-frame Pluecker coordinates (rounded to 4 decimals there).
PAPER_LINES_U = ((0.0, 1.0, 0.0), (0.0, 0.9806, 0.1961), (0.9623, 0.1925, 0.1925))
PAPER_LINES_N = ((0.0, 0.0, -1.0), (0.0, -0.1961, 0.9806), (0.1961, 0.0, -0.9806))
PAPER_INITIAL_POSE = (0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
PAPER_DESIRED_POSE = (0.1, 0.1, 1.1, math.pi / 8, math.pi / 8, math.pi / 8)


def check_name(name: Any) -> str:
    """A scenario name: a string of at most :data:`MAX_NAME` characters, with no control characters
    (newline, ESC of terminal escape sequences, bidirectional overrides: it is printed as is)."""
    if not isinstance(name, str) or len(name) > MAX_NAME:
        raise ScenarioError("name", f"must be a string of at most {MAX_NAME} characters")
    if not name.isprintable():
        bad = next(c for c in name if not c.isprintable())
        raise ScenarioError("name", f"contains the control character {printable(bad)} (at {name.index(bad)})")
    return name


def check_pose(r: Any, where: str) -> FloatArray:
    """A pose vector (t [m], theta u [rad]): 6 finite numbers with |theta u| <= pi and |t| <= 1 km."""
    a = numbers(r, where, shape=(6,))
    with np.errstate(over="ignore"):  # 1e308 entries: an infinite norm, refused below
        rot, trans = np.linalg.norm(a[3:]), np.linalg.norm(a[:3])
    if rot > math.pi + 1e-9:
        raise ScenarioError(where, f"rotation |theta u| = {rot:.4g} rad exceeds pi")
    if trans > 1e3:
        raise ScenarioError(where, "translation is over 1 km: not a sensible pose")
    return a


@dataclass(frozen=True, eq=False)
class Scenario:
    """Everything a servo run needs. Poses are cMo vectors (t [m], theta u [rad]); dt in s."""

    lines: Lines
    #: the paper's paracatadioptric camera or any unified (xi) central camera
    camera: CentralCamera = field(default_factory=ParaCatadioptricCamera)
    initial_pose: FloatArray = field(default_factory=lambda: np.array(PAPER_INITIAL_POSE))
    desired_pose: FloatArray = field(default_factory=lambda: np.array(PAPER_DESIRED_POSE))
    control: ControlLaw = field(default_factory=ControlLaw)
    dt: float = 0.02
    noise_px: float = 0.0
    seed: int = 0
    points_per_line: int = 50
    feature_source: Literal["analytic", "image", "tracked"] = "analytic"
    stop_tolerance: float = 1e-9
    max_steps: int = 5000
    name: str = "custom"
    #: the eye-in-hand arm (None: a free-flying camera); with it initial_pose is the camera pose of q0
    robot: RobotConfig | None = None
    #: the omni camera's features (file: ``camera.feature_set``): "normal_ratio" (the paper's eq. 17;
    #: for a unified camera ``(n_x, n_y)/n_z``) or, for a unified camera, "sphere" (h = n/|n|, 3 per line)
    feature_set: str = "normal_ratio"
    #: stop a run when |e| has settled (file: ``stop.settle``; :class:`~paraservo_viz.sim.monitor.SettleWatch`):
    #: a noisy run at its noise floor, which never reaches stop_tolerance, ends there
    settle: bool = False
    #: the camera image's scene (file: ``scene``, :mod:`.scene_config`): a Scene, "auto" or None (auto, not saved)
    scene: Any = None
    #: the camera image's effects (file: ``imaging``, :mod:`.imaging_config`); None: the defaults, not saved
    imaging: ImagingConfig | None = None

    def __post_init__(self) -> None:
        if self.robot is not None:
            object.__setattr__(self, "initial_pose", self.robot.initial_pose)
        if len(self.lines) < 3:
            raise ScenarioError(
                "lines", f"at least 3 lines are needed to control 6 DOF (rank 2 each), got {len(self.lines)}"
            )
        if len(self.lines) > MAX_LINES:
            raise ScenarioError("lines", f"at most {MAX_LINES} lines, got {len(self.lines)}")
        _check_duplicates(self.lines)
        if not isinstance(self.camera, (ParaCatadioptricCamera, UnifiedCamera)):
            raise ScenarioError("camera", f"must be a central camera, got {type(self.camera).__name__}")
        check_camera(self.camera)
        check_feature_set(self.feature_set, self.camera)
        object.__setattr__(self, "initial_pose", check_pose(self.initial_pose, "initial_pose"))
        object.__setattr__(self, "desired_pose", check_pose(self.desired_pose, "desired_pose"))
        check_range(self.dt, "control.dt", MIN_DT, MAX_DT, unit="s")
        check_range(self.noise_px, "noise.pixels", 0.0, MAX_NOISE_PX, unit="px")
        check_range(self.stop_tolerance, "stop.tolerance", 0.0, MAX_TOLERANCE)
        for name, where, lo, hi in (
            ("seed", "noise.seed", 0, 2**63 - 1),
            ("points_per_line", "noise.points_per_line", 3, 10_000),
            ("max_steps", "stop.max_steps", 1, MAX_STEPS),
        ):
            check_integer(getattr(self, name), where, lo, hi)
        if self.feature_source not in FEATURE_SOURCES:
            raise ScenarioError(
                "features", f"must be one of {', '.join(FEATURE_SOURCES)}, got {describe(self.feature_source)}"
            )
        check_name(self.name)
        if not isinstance(self.settle, bool):
            raise ScenarioError("stop.settle", f"must be true or false, got {describe(self.settle)}")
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
        """The scenario as a version-1 JSON object: each line as it was given, two points for a
        finite segment, ``n`` and ``u`` for an infinite line (a mixed scenario stays mixed)."""
        finite = self.lines.finite
        lines = [
            {"points": self.lines.segments[i].tolist()} if finite[i] else {"n": n.tolist(), "u": u.tolist()}
            for i, (n, u) in enumerate(zip(self.lines.n, self.lines.u))
        ]
        g = self.control.gain
        gain: Any = dataclasses.asdict(g) if isinstance(g, AdaptiveGain) else g
        d = {
            "version": FORMAT_VERSION if isinstance(self.camera, ParaCatadioptricCamera) else FORMAT_VERSIONS[-1],
            "name": self.name,
            "camera": self._camera_dict(),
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
            "stop": {"tolerance": self.stop_tolerance, "max_steps": self.max_steps}
            | ({"settle": True} if self.settle else {}),
        }
        d = d if self.robot is None else self._with_robot(d)
        return with_image_keys(d, self.scene, self.imaging)

    def _camera_dict(self) -> dict[str, Any]:
        """The camera's JSON object, with ``feature_set`` when it is not the default."""
        d = self.camera.to_dict()
        return d if self.feature_set == "normal_ratio" else {**d, "feature_set": self.feature_set}

    def _with_robot(self, d: dict[str, Any]) -> dict[str, Any]:
        """With an arm: format version 2, the ``robot`` key and no ``initial_pose`` (it follows from q0)."""
        d = {k: v for k, v in d.items() if k != "initial_pose"}
        d["version"] = max(d["version"], ROBOT_FORMAT_VERSION)
        d["robot"] = self.robot.to_dict()  # type: ignore[union-attr]
        return d

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2)


#: Rows of the pairwise duplicate test done at once (bounds its memory: rows x N x 3 floats per array).
_DUPLICATE_ROWS = 128


def _check_duplicates(lines: Lines) -> None:
    """Refuse two lines that are the same (``u_i = +-u_j`` and ``n_i = +-n_j`` with the same sign, to
    ``np.allclose(..., atol=1e-9)``), naming the first pair (i > j, smallest i then smallest j).

    Vectorised over blocks of :data:`_DUPLICATE_ROWS` rows i against every j < i: the elementwise
    test ``|a - b| <= 1e-9 + 1e-5 |b|`` of ``np.allclose``, so the same pairs as the pairwise loop.
    """
    n, u = lines.n, lines.u
    N = len(n)
    for start in range(1, N, _DUPLICATE_ROWS):
        i = np.arange(start, min(N, start + _DUPLICATE_ROWS))
        dup = np.zeros((len(i), start + len(i) - 1), dtype=bool)
        for sign in (1.0, -1.0):
            su, sn = sign * u[: dup.shape[1]], sign * n[: dup.shape[1]]
            close_u = np.all(np.abs(u[i, None] - su[None]) <= 1e-9 + 1e-5 * np.abs(su[None]), axis=-1)
            close_n = np.all(np.abs(n[i, None] - sn[None]) <= 1e-9 + 1e-5 * np.abs(sn[None]), axis=-1)
            dup |= close_u & close_n
        dup &= np.arange(dup.shape[1])[None, :] < i[:, None]  # j < i only
        hits = np.argwhere(dup)  # row-major: the smallest i first, then the smallest j
        if len(hits):
            r, j = hits[0]
            raise ScenarioError(f"lines[{int(i[r])}]", f"is the same line as lines[{int(j)}]")
