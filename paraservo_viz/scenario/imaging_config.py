"""The scenario's ``"imaging"`` key (format version 2): how the camera image departs from the ideal one.

``{"noise": 2, "blur_px": 0.7, "vignetting": 0.2, "exposure": 1, "jpeg_quality": null,
"supersample": 2, "seed": 0}`` (the defaults: a camera-like image), applied in this order by
:mod:`paraservo_viz.imaging.camera_effects`: exposure (a factor on the radiance), vignetting
(``1 - vignetting (r/r_rim)^2``, r the distance from the principal point), Gaussian blur of
sigma ``blur_px`` [px], Gaussian sensor noise of sigma ``noise`` [grey levels of 255], rounding to
8 bits, JPEG compression at ``jpeg_quality`` (1..100; null: none). ``supersample`` (1..4):
samples per pixel side where the surface seen changes (edges, the mirror rim). ``seed``: the noise
stream (each image its own: ``SeedSequence(seed, spawn_key=(frame,))``). Noise 0, blur 0,
vignetting 0, exposure 1, JPEG null and supersample 1 give the ideal image (:data:`IDEAL`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

from ..errors import ScenarioError
from ..inputs import describe, printable
from .validate import check_integer, check_range, numbers

IMAGING_KEYS = ("noise", "blur_px", "vignetting", "exposure", "jpeg_quality", "supersample", "seed")
#: Ranges: noise [grey levels], blur [px], vignetting [1], exposure [factor].
RANGES = {"noise": (0.0, 100.0), "blur_px": (0.0, 20.0), "vignetting": (0.0, 1.0), "exposure": (0.01, 100.0)}


@dataclass(frozen=True)
class ImagingConfig:
    """The ``imaging`` key (module docstring); validated on construction (ScenarioError ``imaging.KEY``)."""

    noise: float = 2.0
    blur_px: float = 0.7
    vignetting: float = 0.2
    exposure: float = 1.0
    jpeg_quality: int | None = None
    supersample: int = 2
    seed: int = 0

    def __post_init__(self) -> None:
        for k, (lo, hi) in RANGES.items():
            check_range(getattr(self, k), f"imaging.{k}", lo, hi)
            object.__setattr__(self, k, float(getattr(self, k)))
        if self.jpeg_quality is not None:
            check_integer(self.jpeg_quality, "imaging.jpeg_quality", 1, 100)
        check_integer(self.supersample, "imaging.supersample", 1, 4)
        check_integer(self.seed, "imaging.seed", 0, 2**63 - 1)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


#: The ideal image: each pixel the albedo x texture of what its ray meets.
IDEAL = ImagingConfig(noise=0.0, blur_px=0.0, vignetting=0.0, exposure=1.0, jpeg_quality=None, supersample=1)


def imaging_from_json(raw: Any, version: Any) -> ImagingConfig:
    """The ``imaging`` object of a scenario file (format version 2); absent keys take the defaults."""
    if version != 2:
        raise ScenarioError("imaging", 'needs format version 2 ("version": 2)')
    if not isinstance(raw, dict):
        raise ScenarioError("imaging", f"must be a JSON object, got {describe(raw)}")
    values: dict[str, Any] = {}
    for k, v in raw.items():
        if str(k).startswith("_") or k == "description":
            continue
        if k not in IMAGING_KEYS:
            raise ScenarioError(
                f"imaging.{printable(str(k))}", f"unknown key (expected one of: {', '.join(IMAGING_KEYS)})"
            )
        if k in RANGES:
            v = float(numbers(v, f"imaging.{k}", ()))
        elif isinstance(v, float) and v.is_integer():
            v = int(v)
        values[k] = v
    return ImagingConfig(**values)
