"""The scenario's ``"camera"`` key: the paper's paracatadioptric camera (format versions 1 and 2)
or, in format version 2, any central camera of the unified (xi) model.

* ``{"model": "paracatadioptric", "p", "K", "image_size", "rim_ratio", "blind_ratio"}``: today's
  camera (version 1 has no ``model`` key; in version 2 it is the default);
* ``{"model": "unified", "xi", "K", "image_size", "field_deg", "blind_deg", "distortion"}``:
  :class:`~paraservo_viz.core.unified.UnifiedCamera` (``xi`` in [0, 10]; ``K`` in pixels per
  normalised image unit, default f = 300 px; ``distortion`` (k1, k2, p1, p2) radial-tangential);
* ``{"model": "hyperbolic", "d", "p", ...}``: a hyperbolic mirror of foci distance d [m] and
  latus rectum 4p [m], ``xi = d/sqrt(d^2 + 4p^2)``, the other keys as ``unified``;
* ``{"calibration": PATH, ...}`` (``model`` ``unified`` or absent): an OpenCV-omnidir
  (``cv::omnidir::calibrate``, ``%YAML:1.0`` with ``!!opencv-matrix``) or Kalibr (camchain
  ``camera_model: omni``) calibration, YAML or JSON, a path relative to the scenario file's
  folder; ``image_size``, ``field_deg``, ``blind_deg`` beside it override the file. Saving writes
  the calibration's values (the file is not needed again).

Every invalid value raises ScenarioError naming the key path (``camera.xi: must be in [0, 10] ...``).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from ..core.camera import ParaCatadioptricCamera
from ..core.unified import CentralCamera, UnifiedCamera
from ..errors import ScenarioError
from ..inputs import LIMITS, describe, printable, read_text
from .validate import numbers

#: The camera models of format version 2.
CAMERA_MODELS: tuple[str, ...] = ("paracatadioptric", "unified", "hyperbolic")
#: Keys of each model (``model`` itself aside).
MODEL_KEYS: dict[str, tuple[str, ...]] = {
    "paracatadioptric": ("p", "K", "image_size", "rim_ratio", "blind_ratio"),
    "unified": ("xi", "K", "image_size", "field_deg", "blind_deg", "distortion", "calibration"),
    "hyperbolic": ("d", "p", "K", "image_size", "field_deg", "blind_deg", "distortion"),
}
#: Why a scenario that does not come from a file of this machine (a browser upload) names no file.
UPLOAD_NO_FILES = "an uploaded scenario may name no file on the server (only built-in assets or inline values)"
#: Calibration files larger than this are refused unread.
MAX_CALIBRATION_BYTES = LIMITS["calibration"][0]


def camera_from_json(raw: Any, version: int, base_dir: Path | None = None, upload: bool = False) -> CentralCamera:
    """The camera of a scenario's ``"camera"`` value (module docstring); ``version`` the file's
    format version (1: the paracatadioptric keys only); ``base_dir`` the folder a relative
    ``calibration`` path is taken from (default: the working folder); ``upload``: no file may be
    named (a ``calibration`` is refused, :data:`UPLOAD_NO_FILES`)."""
    if not isinstance(raw, dict):
        raise ScenarioError("camera", f"must be a JSON object, got {describe(raw)}")
    if version == 1:
        model = "paracatadioptric"
        if "model" in raw or "calibration" in raw:
            key = "model" if "model" in raw else "calibration"
            raise ScenarioError(f"camera.{key}", 'needs format version 2 ("version": 2)')
    else:
        model = raw.get("model", "unified" if "calibration" in raw else "paracatadioptric")
        if model not in CAMERA_MODELS:
            raise ScenarioError("camera.model", f"must be one of {', '.join(CAMERA_MODELS)}, got {describe(model)}")
    keys = MODEL_KEYS[model]
    for k in raw:
        if k not in keys and k != "model" and not str(k).startswith("_") and k != "description":
            raise ScenarioError(
                f"camera.{printable(str(k))}",
                f"unknown key for a {model} camera (expected one of: {', '.join(keys)}"
                + (", feature_set)" if version >= 2 else ")"),
            )
    size = raw.get("image_size", [800, 800])
    if not (
        isinstance(size, list) and len(size) == 2 and all(isinstance(v, int) and not isinstance(v, bool) for v in size)
    ):
        raise ScenarioError("camera.image_size", f"must be [width, height] integers, got {describe(size)}")
    K = None if raw.get("K") is None else numbers(raw["K"], "camera.K", (3, 3))

    def number(k: str, default: Any = ...) -> Any:
        if k not in raw:
            if default is ...:
                raise ScenarioError(f"camera.{k}", f"missing required key (a {model} camera)")
            return default
        return None if raw[k] is None and default is None else float(numbers(raw[k], f"camera.{k}", ()))

    if model == "paracatadioptric":
        return ParaCatadioptricCamera(
            p=number("p"),
            K=K,
            image_size=tuple(size),
            rim_ratio=number("rim_ratio", 1.25),
            blind_ratio=number("blind_ratio", 0.15),
        )
    kw: dict[str, Any] = {"field_deg": number("field_deg", None), "blind_deg": number("blind_deg", None)}
    if "distortion" in raw:
        kw["distortion"] = tuple(numbers(raw["distortion"], "camera.distortion", (4,)).tolist())
    if model == "hyperbolic":
        return UnifiedCamera.hyperbolic(number("d"), number("p"), K=K, image_size=tuple(size), **kw)
    if "calibration" in raw:
        for k in ("xi", "K", "distortion"):
            if k in raw:
                raise ScenarioError(f"camera.{k}", "not allowed beside camera.calibration (the file gives it)")
        if upload:
            raise ScenarioError(
                "camera.calibration", f"{UPLOAD_NO_FILES}: give the camera's values inline (xi, K, ...)"
            )
        data = read_calibration(raw["calibration"], base_dir)
        if "image_size" in raw:
            kw["image_size"] = tuple(size)
        return _at("camera.calibration", lambda: UnifiedCamera.from_calibration(data, **kw))
    return UnifiedCamera(number("xi"), K=K, image_size=tuple(size), **kw)


def _at(prefix: str, build: Callable[[], CentralCamera]) -> CentralCamera:
    """``build()``, its ScenarioError's key path put under ``prefix``
    (``calibration.xi`` -> ``camera.calibration.xi``)."""
    try:
        return build()
    except ScenarioError as exc:
        where = exc.where.removeprefix("calibration").removeprefix("camera").lstrip(".")
        raise ScenarioError(f"{prefix}.{where}" if where else prefix, exc.why) from None


def read_calibration(spec: Any, base_dir: Path | None = None) -> Mapping[str, Any]:
    """An OpenCV-omnidir or Kalibr calibration file (YAML or JSON) parsed into a mapping.

    ``spec`` a path string (relative to ``base_dir``); a regular file of at most
    :data:`MAX_CALIBRATION_BYTES`. YAML: OpenCV's ``%YAML:1.0`` first line is dropped (PyYAML
    reads YAML 1.1 only) and ``!!opencv-matrix`` nodes become plain mappings ``{rows, cols, dt, data}``.
    """
    if not isinstance(spec, str) or not spec:
        raise ScenarioError("camera.calibration", f"must be a file path (a string), got {describe(spec)}")
    path = Path(spec)
    if not path.is_absolute() and base_dir is not None:
        path = base_dir / path
    label = f"camera.calibration: {printable(str(path))}"
    text = read_text(path, "calibration", label)
    parsed = _parse_yaml(text, label)
    if not isinstance(parsed, Mapping):
        raise ScenarioError(label, f"must hold a mapping (YAML or JSON keys), got {describe(parsed)}")
    return parsed


def _parse_yaml(text: str, label: str) -> Any:
    """YAML (a superset of JSON) text -> objects, OpenCV's dialect included (see :func:`read_calibration`)."""
    import yaml  # PyYAML: only calibration files need it

    if text.startswith("%YAML:"):  # dropped, its line kept: the messages' line numbers are the file's
        text = "\n" + text.split("\n", 1)[1] if "\n" in text else ""

    class Twice(Exception):
        """A mapping's key given twice (PyYAML would keep the last silently), at 0-based ``line``."""

        def __init__(self, line: int) -> None:
            self.line = line

    class Loader(yaml.SafeLoader):
        def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
            seen: set[str] = set()
            for key_node, _ in node.value:
                if isinstance(key_node, yaml.ScalarNode):
                    if key_node.value in seen:
                        raise Twice(key_node.start_mark.line)
                    seen.add(key_node.value)
            return super().construct_mapping(node, deep=deep)

        def construct_yaml_int(self, node: yaml.ScalarNode) -> int:
            try:
                return super().construct_yaml_int(node)
            except ValueError:  # over Python's 4300 digits: a number no camera has
                raise Huge(node.start_mark.line) from None

    class Huge(Exception):
        """An integer too long for Python's int(), at 0-based ``line``."""

        def __init__(self, line: int) -> None:
            self.line = line

    def opencv_matrix(loader: yaml.SafeLoader, node: yaml.Node) -> dict[str, Any]:
        return loader.construct_mapping(node, deep=True)  # type: ignore[arg-type]

    Loader.add_constructor("tag:yaml.org,2002:int", Loader.construct_yaml_int)
    Loader.add_constructor("tag:yaml.org,2002:opencv-matrix", opencv_matrix)
    try:
        return yaml.load(text, Loader=Loader)  # noqa: S506 (a SafeLoader subclass)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" at line {mark.line + 1} column {mark.column + 1}" if mark is not None else ""
        raise ScenarioError(label, f"not valid YAML/JSON{at}") from None
    except RecursionError:
        raise ScenarioError(label, "nested too deeply") from None
    except Twice as exc:  # the key not quoted: a file's content is never echoed
        raise ScenarioError(label, f"a key at line {exc.line + 1} appears twice in its mapping") from None
    except Huge as exc:
        raise ScenarioError(label, f"the integer at line {exc.line + 1} has over 4300 digits") from None
