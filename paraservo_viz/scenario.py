"""Scenarios: lines, camera, initial and desired poses, control law and sensor settings.

``Scenario.paper()`` is the simulation of the paper's Section 4. Scenario files are JSON (format
version 1, documented in README.md; example: ``assets/paper_scenario.json``). Every invalid input
raises :class:`ScenarioError` whose one-line message names the key path and the reason.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from .camera import ParaCatadioptricCamera
from .control import INTERACTION_MODES, AdaptiveGain, ControlLaw
from .errors import ScenarioError
from .lines import Lines, lines_from_points, normalize_pluecker

FloatArray = NDArray[np.float64]
FORMAT_VERSION = 1
#: Scenario files larger than this are refused before parsing.
MAX_FILE_BYTES = 1 << 20
MAX_LINES = 1000
#: Where the features come from: "analytic" = the model (+ noisy points of each arc when noise > 0),
#: "image" = extracted from the rendered image itself (paraservo_viz.image_features, OpenCV).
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
    a = _numbers(r, where, shape=(6,))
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
            raise ScenarioError("lines", f"at least 3 lines are needed to control 6 DOF (rank 2 each), got {len(self.lines)}")
        if len(self.lines) > MAX_LINES:
            raise ScenarioError("lines", f"at most {MAX_LINES} lines, got {len(self.lines)}")
        _check_duplicates(self.lines)
        object.__setattr__(self, "initial_pose", check_pose(self.initial_pose, "initial_pose"))
        object.__setattr__(self, "desired_pose", check_pose(self.desired_pose, "desired_pose"))
        _check_range(self.dt, "control.dt", 0.0, MAX_DT, open_low=True)
        _check_range(self.noise_px, "noise.pixels", 0.0, MAX_NOISE_PX)
        _check_range(self.stop_tolerance, "stop.tolerance", 0.0, 1e3)
        for name, where, lo, hi in (("seed", "noise.seed", 0, 2**63 - 1), ("points_per_line", "noise.points_per_line", 3, 10_000), ("max_steps", "stop.max_steps", 1, MAX_STEPS)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not lo <= v <= hi:
                raise ScenarioError(where, f"must be an integer in {lo}..{hi}, got {v!r}")
        if self.feature_source not in FEATURE_SOURCES:
            raise ScenarioError("features", f"must be one of {', '.join(FEATURE_SOURCES)}, got {self.feature_source!r}")
        for name in ("dt", "noise_px", "stop_tolerance"):
            object.__setattr__(self, name, float(getattr(self, name)))

    def replace(self, **changes: Any) -> "Scenario":
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    @classmethod
    def paper(cls) -> "Scenario":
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

    @classmethod
    def from_dict(cls, d: Any) -> "Scenario":
        """Validate and build a scenario from a version-1 JSON object (see README)."""
        return _from_dict(d)

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2)

    @classmethod
    def from_json(cls, text: str | bytes, source: str = "scenario") -> "Scenario":
        """Parse scenario JSON text; ``source`` prefixes error messages (e.g. the file name)."""
        try:
            return _from_dict(parse_json(text))
        except ScenarioError as exc:
            raise ScenarioError(f"{source}: {exc.where}" if exc.where else source, exc.why) from None

    @classmethod
    def load(cls, path: str | Path) -> "Scenario":
        """Read a scenario file (at most 1 MiB)."""
        p = Path(path)
        try:
            size = p.stat().st_size
            if size > MAX_FILE_BYTES:
                raise ScenarioError(str(p), f"file is {size} bytes, over the {MAX_FILE_BYTES} byte limit")
            data = p.read_bytes()
        except OSError as exc:
            raise ScenarioError(str(p), f"cannot read: {exc.strerror or exc}") from None
        return cls.from_json(data, source=str(p))

    def save(self, path: str | Path) -> None:
        Path(path).write_text(self.to_json() + "\n")


def resolve_scenario(spec: str) -> Scenario:
    """``paper`` or a path to a JSON scenario file."""
    return Scenario.paper() if spec == "paper" else Scenario.load(spec)


# ---- validation helpers ---------------------------------------------------------------------
def parse_json(text: str | bytes) -> Any:
    """JSON text -> objects, refusing oversize input, non-UTF-8 bytes and duplicate keys."""
    if len(text) > MAX_FILE_BYTES:
        raise ScenarioError("", f"input is {len(text)} bytes, over the {MAX_FILE_BYTES} byte limit")
    if isinstance(text, bytes):
        try:
            text = text.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise ScenarioError("", f"not UTF-8 text (byte {exc.start}): is this a JSON file?") from None

    def no_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for k, v in pairs:
            if k in out:
                raise ScenarioError(k, "key appears twice")
            out[k] = v
        return out

    try:
        return json.loads(text, object_pairs_hook=no_duplicates)
    except json.JSONDecodeError as exc:
        raise ScenarioError("", f"malformed JSON at line {exc.lineno} column {exc.colno}: {exc.msg}") from None
    except RecursionError:
        raise ScenarioError("", "JSON nested too deeply") from None


def _numbers(v: Any, where: str, shape: tuple[int, ...]) -> FloatArray:
    def bad() -> ScenarioError:
        dims = "x".join(str(s) for s in shape)
        return ScenarioError(where, f"must be {'a number' if not shape else 'an array of ' + dims + ' numbers'}, got {_short(v)}")

    def is_num(x: Any) -> bool:
        return isinstance(x, (int, float)) and not isinstance(x, bool)

    def walk(x: Any, dims: tuple[int, ...]) -> bool:
        if not dims:
            return is_num(x)
        return isinstance(x, list) and len(x) == dims[0] and all(walk(e, dims[1:]) for e in x)

    if isinstance(v, (np.ndarray, tuple)):
        v = np.asarray(v).tolist()
    if not walk(v, shape):
        raise bad()
    a = np.array(v, dtype=float)
    if not np.all(np.isfinite(a)):
        raise ScenarioError(where, "contains NaN or infinity")
    return a


def _short(v: Any) -> str:
    try:
        s = json.dumps(v, allow_nan=False)
    except (TypeError, ValueError):
        s = repr(v)
    return s if len(s) <= 40 else s[:37] + "..."


def _check_range(v: Any, where: str, lo: float, hi: float, open_low: bool = False) -> None:
    if isinstance(v, bool) or not isinstance(v, (int, float, np.floating)) or not math.isfinite(v):
        raise ScenarioError(where, f"must be a finite number, got {_short(v) if not isinstance(v, np.floating) else v}")
    if (v <= lo if open_low else v < lo) or v > hi:
        raise ScenarioError(where, f"must be in {'(' if open_low else '['}{lo:g}, {hi:g}], got {v:g}")


def _check_duplicates(lines: Lines) -> None:
    n, u = lines.n, lines.u
    for i in range(len(n)):
        for j in range(i):
            for sign in (1.0, -1.0):
                if np.allclose(u[i], sign * u[j], atol=1e-9) and np.allclose(n[i], sign * n[j], atol=1e-9):
                    raise ScenarioError(f"lines[{i}]", f"is the same line as lines[{j}]")


class _Obj:
    """A JSON object being read: typed getters with key paths, and a check for unknown keys."""

    def __init__(self, d: Any, where: str, keys: tuple[str, ...]) -> None:
        if not isinstance(d, dict):
            raise ScenarioError(where or "scenario", f"must be a JSON object, got {_short(d)}")
        self.d, self.where = d, where
        for k in d:
            if k not in keys and not str(k).startswith("_") and k != "description":
                raise ScenarioError(self.at(k), f"unknown key (expected one of: {', '.join(keys)})")

    def at(self, k: str) -> str:
        return f"{self.where}.{k}" if self.where else k

    def get(self, k: str, default: Any = ..., required: bool = False) -> Any:
        if k not in self.d:
            if required or default is ...:
                raise ScenarioError(self.at(k), "missing required key")
            return default
        return self.d[k]

    def number(self, k: str, default: Any = ...) -> Any:
        if k not in self.d and default is not ...:
            return default
        v = self.get(k)
        return None if v is None and default is None else float(_numbers(v, self.at(k), ()))

    def integer(self, k: str, default: Any = ...) -> int:
        v = self.get(k, default)
        if isinstance(v, float) and v.is_integer():
            v = int(v)
        if isinstance(v, bool) or not isinstance(v, int):
            raise ScenarioError(self.at(k), f"must be an integer, got {_short(v)}")
        return v

    def sub(self, k: str, keys: tuple[str, ...]) -> "_Obj":
        return _Obj(self.get(k, {}), self.at(k), keys)


def _from_dict(d: Any) -> Scenario:
    top = _Obj(d, "", ("version", "name", "camera", "lines", "initial_pose", "desired_pose", "control", "noise", "features", "stop"))
    version = top.get("version", required=True)
    if version != FORMAT_VERSION or isinstance(version, bool):
        raise ScenarioError("version", f"unsupported format version {_short(version)} (this program reads version {FORMAT_VERSION})")
    name = top.get("name", "custom")
    if not isinstance(name, str) or len(name) > 200:
        raise ScenarioError("name", "must be a string of at most 200 characters")

    cam = top.sub("camera", ("p", "K", "image_size", "rim_ratio", "blind_ratio"))
    K = cam.get("K", None)
    size = cam.get("image_size", [800, 800])
    if not (isinstance(size, list) and len(size) == 2 and all(isinstance(v, int) and not isinstance(v, bool) for v in size)):
        raise ScenarioError("camera.image_size", f"must be [width, height] integers, got {_short(size)}")
    camera = ParaCatadioptricCamera(
        p=cam.number("p"),
        K=None if K is None else _numbers(K, "camera.K", (3, 3)),
        image_size=tuple(size),
        rim_ratio=cam.number("rim_ratio", 1.25),
        blind_ratio=cam.number("blind_ratio", 0.15),
    )

    raw_lines = top.get("lines", required=True)
    if not isinstance(raw_lines, list):
        raise ScenarioError("lines", f"must be an array of lines, got {_short(raw_lines)}")
    if len(raw_lines) > MAX_LINES:
        raise ScenarioError("lines", f"at most {MAX_LINES} lines, got {len(raw_lines)}")
    lines = _lines_from_json(raw_lines)

    ctl = top.sub("control", ("gain", "dt", "interaction", "sv_threshold", "max_linear_speed", "max_angular_speed"))
    gain_raw = ctl.get("gain", 0.5)
    if isinstance(gain_raw, dict):
        g = _Obj(gain_raw, "control.gain", ("gain_at_zero", "gain_at_infinity", "slope_at_zero"))
        gain: float | AdaptiveGain = AdaptiveGain(
            gain_at_zero=g.number("gain_at_zero"),
            gain_at_infinity=g.number("gain_at_infinity"),
            slope_at_zero=g.number("slope_at_zero"),
        )
    else:
        gain = float(_numbers(gain_raw, "control.gain", ()))
    mode = ctl.get("interaction", "current")
    if mode not in INTERACTION_MODES:
        raise ScenarioError("control.interaction", f"must be one of {', '.join(INTERACTION_MODES)}, got {_short(mode)}")
    law = ControlLaw(
        gain=gain,
        interaction=mode,
        sv_threshold=ctl.number("sv_threshold", 1e-6),
        max_linear_speed=ctl.number("max_linear_speed", None),
        max_angular_speed=ctl.number("max_angular_speed", None),
    )
    noise = top.sub("noise", ("pixels", "seed", "points_per_line"))
    stop = top.sub("stop", ("tolerance", "max_steps"))
    return Scenario(
        lines=lines,
        camera=camera,
        initial_pose=check_pose(top.get("initial_pose", required=True), "initial_pose"),
        desired_pose=check_pose(top.get("desired_pose", required=True), "desired_pose"),
        control=law,
        dt=ctl.number("dt", 0.02),
        noise_px=noise.number("pixels", 0.0),
        seed=noise.integer("seed", 0),
        points_per_line=noise.integer("points_per_line", 50),
        feature_source=top.get("features", "analytic"),
        stop_tolerance=stop.number("tolerance", 1e-9),
        max_steps=stop.integer("max_steps", 5000),
        name=name,
    )


def _lines_from_json(raw: list[Any]) -> Lines:
    n_list, u_list, seg_list = [], [], []
    kinds = set()
    for i, item in enumerate(raw):
        at = f"lines[{i}]"
        if not isinstance(item, dict):
            raise ScenarioError(at, f"must be an object with n and u, or points, got {_short(item)}")
        if "points" in item:
            _Obj(item, at, ("points",))
            pts = _numbers(item["points"], f"{at}.points", (2, 3))
            n, u = lines_from_points(pts[:1], pts[1:], where="lines")
            n_list.append(n[0])
            u_list.append(u[0])
            seg_list.append(pts)
            kinds.add("points")
        else:
            o = _Obj(item, at, ("n", "u"))
            n_list.append(_numbers(o.get("n", required=True), f"{at}.n", (3,)))
            u_list.append(_numbers(o.get("u", required=True), f"{at}.u", (3,)))
            kinds.add("pluecker")
    if len(kinds) > 1:
        raise ScenarioError("lines", "mix of Pluecker lines and two-point segments: use one kind for all lines")
    if not n_list:
        raise ScenarioError("lines", "at least 3 lines are needed to control 6 DOF, got 0")
    n, u, notes = normalize_pluecker(np.array(n_list), np.array(u_list))
    segments = np.array(seg_list) if seg_list else None
    return Lines(n=n, u=u, segments=segments, corrections=tuple(notes))
