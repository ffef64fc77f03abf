"""What the simulator needs from a camera + line-feature model (ViSP keeps camera and visual
feature apart the same way), and what a measurement gives.

All methods are vectorised over leading axes: n_c, u_c (..., N, 3) -> (..., N, ...), camera frame,
Pluecker coordinates (n [m], u unit).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..core.features import normals_from_features
from ..core.kernels import FloatArray

#: Column suffixes of a line's features in the exports: ``s1_x, s1_y`` (2 per line), ``.., s1_z`` (3).
COLUMN_AXES = ("x", "y", "z")


@dataclass(frozen=True)
class FeatureUnits:
    """What a sensor's features are (the one description the recording, the exports, the figures
    and the app's plots use): ``name`` the feature set, ``components`` the names of a line's k
    features, ``units`` the unit of each, ``norm_unit`` the unit of |s - s*|, ``definition`` the
    formula in words. ``parts``: the feature sets of a recording made with several sensors of k
    features per line ("mixed"), in the order they were used; empty otherwise. ``a_p`` [m]: the
    paper's features' a_p, where a sensor gave it (:meth:`with_a_p`; s depends on it: two values
    are two feature sets, and a recording's rows give their normals with their own)."""

    name: str
    components: tuple[str, ...]
    units: tuple[str, ...]
    norm_unit: str
    definition: str
    parts: tuple[FeatureUnits, ...] = ()
    a_p: float | None = None

    def with_a_p(self, a_p: float) -> FeatureUnits:
        """These features with the camera's a_p [m] (the definition says its value)."""
        base = replace(self, a_p=None, definition=self.definition.split("; a_p = ")[0])
        return replace(base, a_p=float(a_p), definition=f"{base.definition}; a_p = {float(a_p):g} m")

    @property
    def per_line(self) -> int:
        """k, the number of features per line."""
        return len(self.components)

    @property
    def columns(self) -> tuple[str, ...]:
        """The column suffixes of a line's features (``x, y`` or ``x, y, z``, whatever the components)."""
        return COLUMN_AXES[: self.per_line]

    @property
    def unit_label(self) -> str:
        """The unit of s and s - s* in one label: ``1/m``, ``1``, or per component (``rho: 1, theta: rad``)."""
        if len(set(self.units)) == 1:
            return self.units[0]
        return ", ".join(f"{c}: {u}" for c, u in zip(self.components, self.units))

    @property
    def note(self) -> str:
        """One line for the exports' ``units_note``."""
        return f"s and e = s - s*: {self.definition}; |e| [{self.norm_unit}]"

    def to_dict(self) -> dict[str, Any]:
        """JSON form (the exports' ``features``)."""
        d: dict[str, Any] = {
            "name": self.name,
            "per_line": self.per_line,
            "components": list(self.components),
            "units": list(self.units),
            "norm_unit": self.norm_unit,
            "definition": self.definition,
        }
        if self.parts:
            d["parts"] = [p.to_dict() for p in self.parts]
        if self.a_p is not None:
            d["a_p"] = self.a_p
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> FeatureUnits:
        """Inverse of :meth:`to_dict` (KeyError, TypeError or ValueError for a malformed one)."""
        parts = tuple(cls.from_dict(p) for p in d.get("parts", ()))
        a_p = d.get("a_p")
        if a_p is not None and (isinstance(a_p, bool) or not isinstance(a_p, (int, float)) or not 0 < a_p < math.inf):
            raise ValueError("features: a_p must be a positive number of metres")
        units = cls(
            str(d["name"]),
            tuple(str(c) for c in d["components"]),
            tuple(str(u) for u in d["units"]),
            str(d["norm_unit"]),
            str(d["definition"]),
            parts,
            None if a_p is None else float(a_p),
        )
        if len(units.units) != units.per_line or not 1 <= units.per_line <= len(COLUMN_AXES):
            raise ValueError(f"features: {units.per_line} components with {len(units.units)} units")
        return units

    @classmethod
    def mixed(cls, parts: Sequence[FeatureUnits]) -> FeatureUnits:
        """The features of a recording made with the sensors of ``parts`` in turn (the same k
        each): units joined with "or" where they differ; one part is that part itself."""
        parts = tuple(dict.fromkeys(p for q in parts for p in (q.parts or (q,))))
        if len(parts) == 1:
            return parts[0]
        if len({p.per_line for p in parts}) != 1:
            raise ValueError("a recording holds one number of features per line")

        def either(values: Sequence[str]) -> str:
            return " or ".join(dict.fromkeys(values))

        k = parts[0].per_line
        comps = tuple(either([p.components[i] for p in parts]).replace(" or ", "/") for i in range(k))
        return cls(
            "mixed",
            comps,
            tuple(either([p.units[i] for p in parts]) for i in range(k)),
            either([p.norm_unit for p in parts]),
            "several sensors in turn (see events): " + "; then ".join(p.definition for p in parts),
            parts,
        )


#: The paper's paracatadioptric camera (eq. 17).
PARACATADIOPTRIC_FEATURES = FeatureUnits(
    "paracatadioptric", ("x", "y"), ("1/m", "1/m"), "1/m", "s = (n_x, n_y)/(a_p n_z) [1/m] (eq. 17)"
)
#: The unified camera's ratio features (eq. 17 with a_p = 1).
NORMAL_RATIO_FEATURES = FeatureUnits(
    "normal_ratio", ("x", "y"), ("1", "1"), "1", "s = (n_x, n_y)/n_z [1] (unified camera)"
)
#: The unified camera's sphere features: the unit normal of the interpretation plane.
SPHERE_FEATURES = FeatureUnits(
    "sphere", ("x", "y", "z"), ("1", "1", "1"), "1", "s = h = n/|n| [1], the interpretation plane's unit normal"
)
#: The perspective camera's (rho, theta) (ViSP's vpFeatureLine); |e| mixes both, as the law does.
RHO_THETA_FEATURES = FeatureUnits(
    "rho_theta",
    ("rho", "theta"),
    ("1", "rad"),
    "1",
    "s = (rho [1], theta [rad]), x cos(theta) + y sin(theta) = rho (perspective camera)",
)


def feature_normals(units: FeatureUnits, s: ArrayLike, a_p: float = 1.0, kind: ArrayLike | None = None) -> FloatArray:
    """Unit interpretation-plane normals (K, N, 3) (the sign of the true n) of recorded features
    s (K, k N) (or (K, N, k)) of ``units``; ``a_p`` [m] the paracatadioptric camera's (eq. 17:
    ``n ~ (a_p s, 1)``) where ``units`` carry none (``units.a_p`` first); ratio features
    ``n ~ (s, 1)``; sphere ``n = h``; (rho, theta) ``n ~ (cos theta, sin theta, -rho)``. A
    "mixed" recording needs ``kind`` (K,), each row's index into ``units.parts``. NaN where a row
    has no normal (e.g. an unknown kind)."""
    s = np.asarray(s, dtype=float)
    k = units.per_line
    s = s.reshape(len(s), -1, k)
    if units.parts:
        out = np.full(s.shape[:2] + (3,), np.nan)
        rows = np.full(len(s), -1) if kind is None else np.asarray(kind)
        for j, part in enumerate(units.parts):
            at = rows == j
            if at.any():
                out[at] = feature_normals(part, s[at], a_p)
        return out
    with np.errstate(all="ignore"):
        if units.name == "sphere":
            return s / np.linalg.norm(s, axis=-1, keepdims=True)
        if units.name == "rho_theta":
            n = np.stack([np.cos(s[..., 1]), np.sin(s[..., 1]), -s[..., 0]], axis=-1)
            return n / np.linalg.norm(n, axis=-1, keepdims=True)
        if units.name == "paracatadioptric":
            return normals_from_features(s, a_p if units.a_p is None else units.a_p)
        if units.name == "normal_ratio":
            return normals_from_features(s, 1.0)
    return np.full(s.shape[:2] + (3,), np.nan)


@dataclass(frozen=True)
class Measurement:
    """Features measured by the simulated sensor at one pose.

    ``s`` (N, k) features, k per line (2: the paper's ``(n_x, n_y)/(a_p n_z)`` [1/m], or the unified
    camera's ``(n_x, n_y)/n_z`` [1]; 3: the unified camera's sphere features h [1]); ``n_hat`` (N, 3)
    fitted unit normals (sign of the true n);
    ``pixels`` (N, M, 2) the (noisy) image points used, NaN where ``mask`` is False.
    A tracker's measurement (feature source "tracked") adds per line ``good_sites`` (N,), the
    moving-edge sites its fit kept, and ``residual_px`` (N,), the fit's RMS residual [px].
    """

    s: FloatArray
    n_hat: FloatArray
    pixels: FloatArray
    mask: NDArray[np.bool_]
    good_sites: NDArray[np.int64] | None = None
    residual_px: FloatArray | None = None


class LineSensor(Protocol):
    """What the simulator needs from a camera + line-feature model."""

    #: "omni", "perspective": the camera, as the CLI and the app name it.
    name: str
    #: What ``measure`` measures from: "analytic" (the model + noisy arc points) or "image".
    feature_source: str

    @property
    def feature_units(self) -> FeatureUnits:
        """What the features are and their units (:class:`FeatureUnits`)."""

    @property
    def features_per_line(self) -> int:
        """k, the number of features per line (2 or 3)."""

    def features(self, n: FloatArray, u: FloatArray) -> FloatArray:
        """s (..., N, k) of lines (n, u) in the camera frame (k features per line, 2 or 3)."""

    def interaction(self, n: FloatArray, u: FloatArray) -> FloatArray:
        """L (..., N, k, 6), ``s' = L T``."""

    def error(self, s: FloatArray, s_star: FloatArray) -> FloatArray:
        """s - s* (wrapping angles where features have them)."""

    def usable(
        self, n: FloatArray, u: FloatArray, ends: FloatArray | None = None
    ) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
        """(ok, near_singular) per line: ok False = lost or degenerate, the step cannot be taken.

        ``ends`` (..., N, 2, 3): camera-frame end points of finite segments, None for infinite lines.
        """

    def check(self, n: FloatArray, u: FloatArray, ends: FloatArray | None = None) -> list[str]:
        """Warnings for one pose (N lines); raises DegenerateGeometryError when a line is unusable."""

    def measure(
        self,
        n: FloatArray,
        u: FloatArray,
        noise_px: float,
        rng: np.random.Generator,
        points_per_line: int = 50,
        ends: FloatArray | None = None,
    ) -> Measurement:
        """Features measured from noisy image points of one pose."""
