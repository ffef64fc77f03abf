"""A moving-edge tracker of line images in grey camera images, for every central camera (issue 21).

ViSP tracks lines and ellipses with moving edges (vpMeLine, vpMeEllipse); here the curve is a
line's image under the camera model, the image of the great circle ``n . d = 0`` (eq. 7: a circle
for the paper's camera, eq. 10; a conic for the unified xi model; no conic with distortion), so
each line's state is its unit normal n and the tracked arc on that circle. For every frame:

1. **Sites** every ``sample_px`` px along the predicted arc, extended by ``extend_px`` past each
   end (:func:`~.tracker_sites.arc_sites`): the arc ends and any gap are re-seeded at every frame,
   and the sites are resampled along the whole arc each frame (so never too few while the edge is
   there).
2. **Search** of +-``range_px`` px along the image normal at each site for the strongest edge of
   the line's polarity, with ViSP's likelihood threshold and contrast test against the site's
   previous contrast (:func:`~.tracker_sites.search_edges`; the reference of a new site is its
   nearest previous site's, or the line's median).
3. **Robust refit** of n from the found edges' lifted rays: RANSAC on ``n . d = 0`` then the
   pixel-weighted constrained least squares, the fit of the image-measured sensor
   (:func:`~.image_features.fit_normal_rays`). Good sites are its inliers (``inlier_px``); the
   RMS of their distances to the fitted image [px] is the fit's residual.
4. A line with fewer than ``min_sites`` good sites is **lost**: its state is kept as it was,
   it is reported (:attr:`TrackFrame.lost`, :meth:`TrackFrame.lost_message`: named, with the
   frame), and it is not refit from what little it saw.

The polarity of each line (which side is brighter) is learnt at the first frame (the sign of most
found contrasts) unless given. Initialisation: from the model at a pose (:meth:`LineTracker.from_model`)
or from two or more image points of each line (:meth:`LineTracker.from_points`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..core.arcs import sample_visible_arc, segment_phi_range
from ..core.kernels import FloatArray
from ..core.se3 import cross
from ..core.unified import CentralCamera
from ..errors import ParaservoError
from .image_features import ExtractionConfig, fit_normal_rays, pixel_scale
from .tracker_sites import Sites, arc_sites, plane_basis, search_edges

#: Longest tracked arc [rad]: a line's image is less than half its great circle.
MAX_ARC = math.pi - 1e-3


@dataclass(frozen=True)
class TrackerConfig:
    """The tracker's parameters (pixels, grey levels of an 8-bit image).

    ``sample_px`` k: site spacing along the arc; ``range_px``: search half-length along the
    normal; ``mask_half`` h: samples on each side of the oriented derivative mask (ViSP's mask
    size ``2 h + 1``), also averaged along the curve over ``2 h + 1``; ``threshold``: least
    contrast of an edge [grey levels]; ``mu``: (mu1, mu2), the contrast must be within
    ``[1 - mu1, 1 + mu2]`` times the site's previous one (ViSP's mu1, mu2); ``min_sites``: fewer
    good sites and the line is lost; ``inlier_px``: RANSAC's and the refit's inlier distance;
    ``extend_px``: sites re-seeded past each arc end per frame; ``hypotheses``: RANSAC samples;
    ``polarity``: +1 (brighter on the side of +n), -1, or 0 (learnt at the first frame).
    """

    sample_px: float = 5.0
    range_px: int = 8
    mask_half: int = 2
    threshold: float = 10.0
    mu: tuple[float, float] = (0.5, 0.5)
    min_sites: int = 10
    inlier_px: float = 1.5
    extend_px: float = 15.0
    hypotheses: int = 12
    polarity: int = 0

    def __post_init__(self) -> None:
        checks = (
            ("sample_px", 1.0 <= self.sample_px <= 100.0, "1..100 px"),
            ("range_px", isinstance(self.range_px, int) and 1 <= self.range_px <= 64, "an integer 1..64 px"),
            ("mask_half", isinstance(self.mask_half, int) and 1 <= self.mask_half <= 8, "an integer 1..8"),
            ("threshold", 0.0 <= self.threshold <= 255.0, "0..255 grey levels"),
            ("mu", len(self.mu) == 2 and 0.0 <= self.mu[0] <= 1.0 and self.mu[1] >= 0.0, "(0..1, >= 0)"),
            ("min_sites", isinstance(self.min_sites, int) and self.min_sites >= 3, "an integer >= 3"),
            ("inlier_px", 0.0 < self.inlier_px <= 20.0, "in (0, 20] px"),
            ("extend_px", 0.0 <= self.extend_px <= 200.0, "0..200 px"),
            ("hypotheses", isinstance(self.hypotheses, int) and self.hypotheses >= 1, "an integer >= 1"),
            ("polarity", self.polarity in (-1, 0, 1), "-1, 0 or 1"),
        )
        for name, ok, want in checks:
            if not ok:
                raise ParaservoError(f"tracker.{name}: must be {want}")

    @property
    def fit(self) -> ExtractionConfig:
        """The robust fit's parameters (:class:`~.image_features.ExtractionConfig`)."""
        return ExtractionConfig(inlier_px=self.inlier_px, hypotheses=self.hypotheses, min_pixels=self.min_sites)

    @property
    def margin_px(self) -> float:
        """How far inside the image a site must be for its whole search segment to be."""
        return float(self.range_px + self.mask_half + 1)


@dataclass(frozen=True)
class LineTrack:
    """One line's state (a snapshot of the tracker's): unit normal ``n``, the arc ``theta in
    [lo, hi]`` on its circle in the basis (e1, ``n x e1``), the polarity (+1, -1, 0 not yet known),
    the good sites' angles and contrasts of the last frame (the next frame's references), and what
    the last frame found (good sites, RMS residual [px], lost)."""

    name: str
    n: FloatArray
    e1: FloatArray
    lo: float
    hi: float
    polarity: int
    ref_theta: FloatArray
    ref_contrast: FloatArray
    good: int
    rms_px: float
    lost: bool


@dataclass(frozen=True)
class TrackFrame:
    """What one frame gave: ``n`` (N, 3) unit normals (the previous ones for a lost line), ``good``
    (N,) good sites, ``rms_px`` (N,) the fit's RMS residual [px] (NaN when lost), ``lost`` (N,),
    ``sites`` (N, M, 2) every site's found edge [px] (its search position where none) with
    ``site_found`` (N, M) (an edge passed the tests) and ``site_good`` (N, M) (inliers of the fit),
    ``frame`` its index."""

    frame: int
    names: tuple[str, ...]
    n: FloatArray
    good: NDArray[np.int64]
    rms_px: FloatArray
    lost: NDArray[np.bool_]
    sites: FloatArray
    site_found: NDArray[np.bool_]
    site_good: NDArray[np.bool_]
    min_sites: int

    def lost_message(self) -> str | None:
        """``line 2 (name) lost at frame 17: 4 good sites < 10`` for the first lost line, else None."""
        for i in np.flatnonzero(self.lost):
            return (
                f"line {i + 1} ({self.names[i]}) lost at frame {self.frame}: "
                f"{self.good[i]} good sites < {self.min_sites}"
            )
        return None


def _grey(image: ArrayLike) -> NDArray[np.uint8]:
    img = np.asarray(image)
    if img.dtype != np.uint8:
        raise ParaservoError(f"tracker: the image must be 8-bit, got {img.dtype}")
    if img.ndim == 3 and img.shape[2] in (3, 4):
        img = cv2.cvtColor(img, cv2.COLOR_RGB2GRAY if img.shape[2] == 3 else cv2.COLOR_RGBA2GRAY)
    if img.ndim != 2:
        raise ParaservoError(f"tracker: the image must be (H, W) grey or (H, W, 3) colour, got shape {img.shape}")
    return np.ascontiguousarray(img)


def _arc_from_rays(n: FloatArray, rays: FloatArray) -> tuple[FloatArray, float, float]:
    """(e1, lo, hi) of the arc through unit rays (P, 3) of the circle of normal n, centred (lo = -hi)."""
    e1, e2 = plane_basis(n, rays[0])
    theta = np.arctan2(rays @ e2, rays @ e1)  # in (-pi, pi): from rays[0], which is at 0
    lo, hi = float(np.min(theta)), float(np.max(theta))
    mid = 0.5 * (lo + hi)
    e1, _ = plane_basis(n, np.cos(mid) * e1 + np.sin(mid) * e2)
    half = min(0.5 * (hi - lo), 0.5 * MAX_ARC)
    return e1, -half, half


class LineTracker:
    """The tracker handle: a camera, a :class:`TrackerConfig` and the state of each line (arrays
    over the lines; :attr:`tracks` gives one :class:`LineTrack` per line); :meth:`track` follows
    the lines into the next image."""

    def __init__(
        self,
        camera: CentralCamera,
        names: Sequence[str],
        n: ArrayLike,
        e1: ArrayLike,
        lo: ArrayLike,
        hi: ArrayLike,
        config: TrackerConfig = TrackerConfig(),
        seed: int = 0,
    ) -> None:
        self.camera = camera
        self.config = config
        self.names = tuple(names)
        N = len(self.names)
        self.n = np.array(n, dtype=float).reshape(N, 3)
        self.e1 = np.array(e1, dtype=float).reshape(N, 3)
        self.lo = np.array(lo, dtype=float).reshape(N)
        self.hi = np.array(hi, dtype=float).reshape(N)
        self.ext = np.zeros(N)  # the arc extension of the next frame [rad]
        if N:
            px_per_rad = arc_sites(camera, self.n, self.e1, self.lo, self.hi, config.sample_px, 0.0).px_per_rad
            self.ext = self._extension(px_per_rad)
        self.polarity = np.full(N, int(config.polarity))
        self.refs: list[tuple[FloatArray, FloatArray]] = [(np.zeros(0), np.zeros(0))] * N
        self.good = np.zeros(N, dtype=np.int64)
        self.rms_px = np.full(N, math.nan)
        self.lost = np.zeros(N, dtype=bool)
        self.frame = 0
        self.rng = np.random.default_rng(seed)

    @classmethod
    def from_model(
        cls,
        camera: CentralCamera,
        n_c: ArrayLike,
        u_c: ArrayLike,
        ends_c: ArrayLike | None = None,
        config: TrackerConfig = TrackerConfig(),
        names: Sequence[str] | None = None,
        seed: int = 0,
    ) -> LineTracker:
        """Tracks initialised from the model: lines (n_c, u_c) (N, 3) in the camera frame of the
        first image (the visible arc of each, of its segment with ``ends_c`` (N, 2, 3))."""
        n_c = np.atleast_2d(np.asarray(n_c, dtype=float))
        u_c = np.atleast_2d(np.asarray(u_c, dtype=float))
        phi = None
        if ends_c is not None:
            ends = np.asarray(ends_c, dtype=float)
            phi = segment_phi_range(n_c, u_c, ends[:, 0], ends[:, 1])
        rays, mask = sample_visible_arc(camera, n_c, u_c, 64, phi)
        names = [f"line {i + 1}" for i in range(len(n_c))] if names is None else list(names)
        arcs = []
        for i, name in enumerate(names):
            if not mask[i].any():
                raise ParaservoError(f"tracker: {name} has no visible image to track")
            n = n_c[i] / np.linalg.norm(n_c[i])
            arcs.append((n, *_arc_from_rays(n, rays[i][mask[i]])))
        return cls._of_arcs(camera, names, arcs, config, seed)

    @classmethod
    def from_points(
        cls,
        camera: CentralCamera,
        points: Sequence[ArrayLike],
        config: TrackerConfig = TrackerConfig(),
        names: Sequence[str] | None = None,
        seed: int = 0,
    ) -> LineTracker:
        """Tracks initialised from two or more image points [px] of each line in the first image:
        n the least-squares normal of their lifted rays, the arc spanning them (extended by the
        tracker at each frame). ParaservoError naming the line for points with no lift or no line."""
        names = [f"line {i + 1}" for i in range(len(points))] if names is None else list(names)
        arcs = []
        for name, pts in zip(names, points):
            uv = np.asarray(pts, dtype=float).reshape(-1, 2)
            rays = camera.lift(uv) if len(uv) else np.zeros((0, 3))
            if len(uv) < 2 or not np.all(np.isfinite(rays)):
                raise ParaservoError(f"{name}: needs 2 or more image points inside the camera's image")
            w, v = np.linalg.eigh(rays.T @ rays)
            if w[1] < 1e-10 * max(w[2], 1e-300):  # every point on one ray: no plane
                raise ParaservoError(f"{name}: its points are one image point, which gives no line")
            n = v[:, 0]
            arcs.append((n, *_arc_from_rays(n, rays)))
        return cls._of_arcs(camera, names, arcs, config, seed)

    @classmethod
    def _of_arcs(cls, camera: CentralCamera, names: Sequence[str], arcs: list, config: TrackerConfig, seed: int):
        cols = list(zip(*arcs)) if arcs else [np.zeros((0, 3))] * 2 + [np.zeros(0)] * 2
        return cls(camera, names, *(np.array(c) for c in cols), config=config, seed=seed)

    @property
    def normals(self) -> FloatArray:
        """The current unit normals (N, 3) (camera frame of the last image)."""
        return self.n.copy()

    @property
    def tracks(self) -> tuple[LineTrack, ...]:
        """The state of each line as :class:`LineTrack` snapshots."""
        return tuple(
            LineTrack(
                name,
                self.n[i].copy(),
                self.e1[i].copy(),
                float(self.lo[i]),
                float(self.hi[i]),
                int(self.polarity[i]),
                self.refs[i][0],
                self.refs[i][1],
                int(self.good[i]),
                float(self.rms_px[i]),
                bool(self.lost[i]),
            )
            for i, name in enumerate(self.names)
        )

    def track(self, image: ArrayLike) -> TrackFrame:
        """Follow every line into ``image`` (8-bit grey, or RGB converted): steps 1-4 of the module
        doc. A lost line keeps its state and is reported in the result; the others are updated."""
        img = _grey(image)
        w, h = self.camera.image_size
        if img.shape != (h, w):
            raise ParaservoError(f"tracker: the image is {img.shape[1]}x{img.shape[0]} px, the camera's {w}x{h}")
        cfg = self.config
        lo, hi = self.lo - self.ext, self.hi + self.ext
        mid = 0.5 * (self.lo + self.hi)
        wide = hi - lo > MAX_ARC
        lo, hi = np.where(wide, mid - 0.5 * MAX_ARC, lo), np.where(wide, mid + 0.5 * MAX_ARC, hi)
        sites = arc_sites(self.camera, self.n, self.e1, lo, hi, cfg.sample_px, cfg.margin_px)
        found = search_edges(
            img,
            sites.uv,
            sites.tangent,
            sites.normal,
            cfg.range_px,
            cfg.mask_half,
            cfg.threshold,
            self.polarity[sites.line].astype(float),
            self._references(sites),
            cfg.mu,
        )
        edges = sites.uv + np.nan_to_num(found.offset)[:, None] * sites.normal
        rays = np.full((len(edges), 3), np.nan)
        if found.found.any():
            rays[found.found] = self.camera.lift(edges[found.found])
        good = np.zeros(len(edges), dtype=bool)
        bounds = np.searchsorted(sites.line, np.arange(len(self.names) + 1))
        for i, (a, b) in enumerate(zip(bounds[:-1], bounds[1:])):
            good[a:b] = self._update(i, sites.theta[a:b], rays[a:b], found.found[a:b], found.contrast[a:b])
        self._recentre()
        self.ext = self._extension(sites.px_per_rad)
        frame = self._frame(sites.line, edges, found.found, good)
        self.frame += 1
        return frame

    def _extension(self, px_per_rad: FloatArray) -> FloatArray:
        """The angle [rad] of ``extend_px`` at each arc's largest pixel scale (0 where none)."""
        with np.errstate(divide="ignore"):
            return np.where(px_per_rad > 0, self.config.extend_px / np.maximum(px_per_rad, 1e-300), 0.0)

    def grow(self, image: ArrayLike, rounds: int = 60) -> TrackFrame:
        """Initialisation in the first image of lines given by a few points (:meth:`from_points`):
        track the same image again and again, with 3 good sites enough, so that each arc extends
        by ``extend_px`` per round along its edge until its good sites stop growing (at most
        ``rounds``); the frame counter does not advance. Then :meth:`track` the first frame."""
        config = self.config
        self.config = dataclasses.replace(config, min_sites=3)
        try:
            last = None
            for _ in range(rounds):
                frame = self.track(image)
                self.frame -= 1
                if last is not None and np.array_equal(frame.good, last):
                    break
                last = frame.good
        finally:
            self.config = config
        return frame

    def adopt_line(self, i: int, other: LineTracker, j: int = 0) -> None:
        """Line ``i`` takes the whole state of ``other``'s line ``j`` (same camera): normal, arc,
        polarity, references and last result (a line re-initialised by the user)."""
        self.n[i], self.e1[i], self.lo[i], self.hi[i] = other.n[j], other.e1[j], other.lo[j], other.hi[j]
        self.ext[i], self.polarity[i], self.refs[i] = other.ext[j], other.polarity[j], other.refs[j]
        self.good[i], self.rms_px[i], self.lost[i] = other.good[j], other.rms_px[j], other.lost[j]

    def _references(self, sites: Sites) -> FloatArray:
        """Each site's reference contrast: the previous frame's good site of its line nearest in
        angle (NaN, no test, for a line with none yet)."""
        ref = np.full(len(sites.theta), np.nan)
        for i, (theta, contrast) in enumerate(self.refs):
            at = sites.line == i
            if len(theta) == 0 or not at.any():
                continue
            t = sites.theta[at]
            j = np.clip(np.searchsorted(theta, t), 1, len(theta) - 1) if len(theta) > 1 else np.zeros(len(t), int)
            if len(theta) > 1:
                j = np.where(np.abs(t - theta[j - 1]) <= np.abs(t - theta[j]), j - 1, j)
            ref[at] = contrast[j]
        return ref

    def _update(
        self, i: int, theta: FloatArray, rays: FloatArray, found: NDArray[np.bool_], contrast: FloatArray
    ) -> NDArray[np.bool_]:
        """Steps 3-4 for line i: the good sites (S,); the line's state updated, or marked lost."""
        cfg = self.config
        if self.polarity[i] == 0 and found.any():  # first frame: the line's polarity is the majority's
            positive = np.count_nonzero(contrast[found] > 0)
            self.polarity[i] = 1 if positive >= np.count_nonzero(found) - positive else -1
            found = found & (np.sign(contrast) == self.polarity[i])
        good = np.zeros(len(theta), dtype=bool)
        use = found & np.isfinite(rays[:, 0])
        n = self.n[i]
        if np.count_nonzero(use) >= cfg.min_sites:
            idx = np.flatnonzero(use)
            g = pixel_scale(self.camera, rays[idx], n)  # at the previous normal: a first-order change
            fit, inl = fit_normal_rays(self.camera, rays[idx], np.ones(len(idx)), self.rng, cfg.fit, n, g)
            if np.all(np.isfinite(fit)):
                good[idx[inl]] = True
                n = fit if fit @ n >= 0 else -fit
        count = int(np.count_nonzero(good))
        self.good[i] = count
        if count < cfg.min_sites:
            self.lost[i], self.rms_px[i] = True, math.nan
            return good
        self.lost[i] = False
        residual = np.arcsin(np.minimum(np.abs(rays[good] @ n), 1.0)) * g[inl]  # conic_distance_px's, with g
        self.rms_px[i] = float(np.sqrt(np.mean(residual**2)))
        e1 = self.e1[i] - (self.e1[i] @ n) * n
        self.n[i], self.e1[i] = n, e1 / np.linalg.norm(e1)
        t = theta[good]
        self.lo[i], self.hi[i] = float(t.min()), float(t.max())
        self.refs[i] = (t, contrast[good])  # theta ascends with the sites
        return good

    def _recentre(self) -> None:
        """Rotate each arc's basis to the arc's middle (theta stays in (-pi/2, pi/2))."""
        mid = 0.5 * (self.lo + self.hi)
        e2 = cross(self.n, self.e1)
        self.e1 = np.cos(mid)[:, None] * self.e1 + np.sin(mid)[:, None] * e2
        self.lo, self.hi = self.lo - mid, self.hi - mid
        self.refs = [(t - m, c) for (t, c), m in zip(self.refs, mid)]

    def _frame(
        self, line: NDArray[np.intp], edges: FloatArray, found: NDArray[np.bool_], good: NDArray[np.bool_]
    ) -> TrackFrame:
        N = len(self.names)
        counts = np.bincount(line, minlength=N)
        M = int(max(counts.max(initial=0), 1))
        slot = np.arange(len(line)) - np.searchsorted(line, line)
        sites = np.full((N, M, 2), np.nan)
        site_found = np.zeros((N, M), dtype=bool)
        site_good = np.zeros((N, M), dtype=bool)
        sites[line, slot] = edges
        site_found[line, slot] = found
        site_good[line, slot] = good
        return TrackFrame(
            self.frame,
            self.names,
            self.n.copy(),
            self.good.copy(),
            self.rms_px.copy(),
            self.lost.copy(),
            sites,
            site_found,
            site_good,
            self.config.min_sites,
        )
