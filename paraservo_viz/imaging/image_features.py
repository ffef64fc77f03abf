"""Features measured from the rendered image itself (issue 3): line pixels -> robust fit -> s.

A second feature source besides ``sensors.noise.measure_features`` (analytic points + noise). For
each line i, with a predicted normal ``n_i`` giving the search region:

1. **Pixels.** The lines-only image (:func:`paraservo_viz.imaging.omni.render_lines_only`) is black
   except for the anti-aliased arcs, so a pixel of line i is ``alpha * c_i`` (c_i its colour,
   ``alpha`` its coverage). A pixel is given to the line whose colour direction it matches best
   (cosine >= ``min_cosine``) among the lines whose predicted conic passes within
   ``search_band_px`` of it; ``alpha = pixel . c_i / |c_i|^2`` is its weight.
2. **Lift.** Pixel centres are lifted to unit rays ``d = camera.lift(u)`` (inverse of eq. 3), once
   per candidate pixel: the search band of step 1 and the fit of step 3 use the same rays.
3. **Robust fit** of the constrained paracatadioptric line image: the conic of eq. (9)-(11) is
   fixed by the normal n alone (eq. 10), ``n . d = 0`` for every point (eq. 7). RANSAC over
   minimal samples of 2 rays (``n = d_1 x d_2``, plus the prediction as one hypothesis), scored
   by the weighted count of pixels within ``inlier_px`` of the hypothesis' conic; then weighted
   least squares on the inliers (the scatter-matrix fit of ``sensors.noise.fit_line_normals``),
   inliers re-selected and refit ``refits`` times. The weights ``alpha * g^2``, with g [px/rad]
   the pixels per radian of angle off the line's great circle (:func:`conic_distance_px`), make the
   least squares minimise the distance to the conic in pixels rather than the algebraic residual.
4. **Features** of the fitted normal, oriented like the prediction: ``s = (n_x, n_y)/(a_p n_z)``
   (eq. 17) for the paper's camera, the sensor's own (``features``) for a unified camera.

Any central camera (issue 12): the paper's :class:`ParaCatadioptricCamera` or a
:class:`~paraservo_viz.core.unified.UnifiedCamera` (any xi, with or without distortion). Only g
depends on the model: the parabolic projection is conformal, ``g = f a_p / (1 + d_z)`` whatever the
direction; the unified one is not (per radian, radial scale ``(1 + xi d_z)/(d_z + xi)^2``,
tangential ``1/(d_z + xi)``), so g is taken across the line's image at each ray
(:func:`normal_scale_px`) and depends on the normal too.

Only the lines-only image is meant as input: overlays in line colours (conics, trails) or a grey
background would be picked up as line pixels.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..core.camera import ParaCatadioptricCamera
from ..core.features import line_features
from ..core.kernels import FloatArray
from ..core.se3 import cross
from ..core.unified import CentralCamera, UnifiedCamera, distortion_jacobian
from ..core.unified_features import unified_line_features
from ..sensors import Measurement
from .omni import render_lines_only
from .style import LINES_ONLY_STYLE, RenderStyle, line_colors

#: RGB -> grey weights of cv2.COLOR_RGB2GRAY.
_GREY = np.array([0.299, 0.587, 0.114])


@dataclass(frozen=True)
class ExtractionConfig:
    """Parameters of the pixel extraction and robust fit (distances in pixels).

    ``inlier_px`` must exceed the half-width of a drawn line (~1 px for 1 px anti-aliased lines)
    plus the vertex noise amplitude; :func:`measure_features_from_image` widens it by its
    ``noise_px``. ``search_band_px`` must exceed ``inlier_px`` plus the prediction's error.
    """

    min_cosine: float = 0.985
    min_alpha: float = 0.08
    search_band_px: float = 8.0
    inlier_px: float = 1.5
    hypotheses: int = 48
    scoring_pixels: int = 400
    refits: int = 2
    min_pixels: int = 12


def _scale_px(camera: CentralCamera, rays: FloatArray, n: FloatArray | None = None) -> FloatArray:
    """Pixels per radian g across the image of the great circle ``n . d = 0`` at unit rays d (P, 3):
    the paper's camera ``g = f a_p / (1 + d_z)`` (eq. 3, conformal: n does not enter, f =
    sqrt(fx fy)), (P,); a unified camera :func:`normal_scale_px` (n (3,) -> (P,), (N, 3) -> (N, P))."""
    if isinstance(camera, ParaCatadioptricCamera):
        f = float(np.sqrt(camera.K[0, 0] * camera.K[1, 1]))
        return f * camera.a_p / np.maximum(1.0 + rays[..., 2], 1e-9)
    if n is None:
        raise ValueError("a unified camera's pixel scale depends on the line's normal n")
    return normal_scale_px(camera, n, rays)


def _pixel_velocity(camera: UnifiedCamera, rays: FloatArray, m: FloatArray, v: FloatArray) -> FloatArray:
    """d u / d d along tangent vectors v (..., 3) at unit rays d [px/rad] (m the rays' normalised
    points): ``dm = (v_xy - m v_z)/(d_z + xi)`` (|d| = 1 fixed), then the distortion's Jacobian, then K."""
    dm = (v[..., :2] - m * v[..., 2:3]) / np.maximum(rays[..., 2:3] + camera.xi, 1e-12)
    if camera.distorted:
        dm = np.einsum("...ij,...j->...i", distortion_jacobian(m, camera.distortion), dm)
    K = camera.K
    return np.stack([K[0, 0] * dm[..., 0] + K[0, 1] * dm[..., 1], K[1, 1] * dm[..., 1]], axis=-1)


def pixel_scale(camera: CentralCamera, rays: ArrayLike, n: ArrayLike) -> FloatArray:
    """Pixels per radian across the image of the great circle of unit normal n (3,) at unit rays
    (P, 3) [px/rad], for any camera here (:func:`_scale_px`)."""
    return _scale_px(camera, np.asarray(rays, dtype=float), np.asarray(n, dtype=float))


def normal_scale_px(camera: UnifiedCamera, n: ArrayLike, rays: ArrayLike) -> FloatArray:
    """Pixels per radian across the image of the great circle ``n . d = 0`` at unit rays d (P, 3):
    ``g = A / |J t|``, with t = unit(n x d) the circle's tangent, J the pixel Jacobian of the
    projection on the sphere (:func:`_pixel_velocity`: K, distortion) and
    ``A = fx fy det(J_dist) (1 + xi d_z)/(d_z + xi)^3`` its area scale [px^2/sr] (the product of
    the radial ``(1 + xi d_z)/(d_z + xi)^2`` and tangential ``1/(d_z + xi)`` scales): an angle delta
    off the circle moves the image by ``g delta`` px across the curve. n (3,) -> (P,), (N, 3) -> (N, P)."""
    n = np.asarray(n, dtype=float)
    d = np.asarray(rays, dtype=float)
    if n.ndim == 2:
        d = np.broadcast_to(d, (len(n),) + d.shape)
        n = n[:, None, :]
    xi = camera.xi
    dz = d[..., 2]
    den = np.maximum(dz + xi, 1e-12)
    m = d[..., :2] / den[..., None]
    area = camera.K[0, 0] * camera.K[1, 1] * (1.0 + xi * dz) / den**3
    if camera.distorted:
        J = distortion_jacobian(m, camera.distortion)
        area = area * (J[..., 0, 0] * J[..., 1, 1] - J[..., 0, 1] * J[..., 1, 0])
    t = cross(np.broadcast_to(n, d.shape), d)
    t = t / np.maximum(np.linalg.norm(t, axis=-1, keepdims=True), 1e-300)
    speed = np.linalg.norm(_pixel_velocity(camera, d, m, t), axis=-1)
    return np.abs(area) / np.maximum(speed, 1e-12)


def conic_distance_px(camera: CentralCamera, n: ArrayLike, rays: ArrayLike) -> FloatArray:
    """Approximate pixel distance from the images of unit rays (P, 3) to the image of each normal's
    line: the ray's angle to the interpretation plane ``asin(|n . d|/|n|)`` times the pixels per
    radian g across the line's image at d (:func:`_scale_px`; the paper's camera: eq. 3,
    ``g = f a_p / (1 + d_z)``, exact for a pixel-isotropic K). First order in the distance.
    n (3,) or (N, 3) -> (P,) or (N, P).
    """
    n = np.asarray(n, dtype=float)
    rays = np.asarray(rays, dtype=float)
    unit = n / np.linalg.norm(n, axis=-1, keepdims=True)
    c = np.abs(rays @ unit.T).T if unit.ndim == 2 else np.abs(rays @ unit)
    return _scale_px(camera, rays, unit) * np.arcsin(np.minimum(c, 1.0))


def line_pixels(
    image: ArrayLike,
    camera: CentralCamera,
    n_pred: ArrayLike,
    colors: ArrayLike | None = None,
    config: ExtractionConfig = ExtractionConfig(),
) -> list[tuple[FloatArray, FloatArray]]:
    """Step 1 (module doc): each line's pixel centres (P_i, 2) [px] and coverage weights (P_i,)."""
    return [(c.uv, c.alpha) for c in _line_pixels(image, camera, n_pred, colors, config)]


@dataclass(frozen=True)
class _LinePixels:
    """One line's pixels: centres uv (P, 2) [px], coverage alpha (P,), their unit rays d (P, 3)
    (``camera.lift``) and the scale g (P,) [px/rad] across the predicted line's image at d
    (:func:`_scale_px`)."""

    uv: FloatArray
    alpha: FloatArray
    rays: FloatArray
    g: FloatArray


def _line_pixels(
    image: ArrayLike,
    camera: CentralCamera,
    n_pred: ArrayLike,
    colors: ArrayLike | None,
    config: ExtractionConfig,
) -> list[_LinePixels]:
    """:func:`line_pixels`, each line's pixels with their rays and scales (lifted once for all)."""
    img = np.ascontiguousarray(image, dtype=np.uint8)
    n_pred = np.atleast_2d(np.asarray(n_pred, dtype=float))
    N = len(n_pred)
    cols = (line_colors(N) if colors is None else np.asarray(colors)).astype(float)
    empty = [_LinePixels(np.zeros((0, 2)), np.zeros(0), np.zeros((0, 3)), np.zeros(0)) for _ in range(N)]
    if N == 0:
        return empty
    # candidate pixels: grey level above min_alpha times the darkest line colour's grey level
    grey = cv2.cvtColor(img, cv2.COLOR_RGB2GRAY)
    thresh = config.min_alpha * float(np.min(cols @ _GREY))
    _, binary = cv2.threshold(grey, thresh, 255, cv2.THRESH_BINARY)
    found = cv2.findNonZero(binary)
    if found is None:
        return empty
    xy = found.reshape(-1, 2)
    pix = img.reshape(-1, 3)[xy[:, 1] * img.shape[1] + xy[:, 0]].astype(float)
    uv = xy.astype(float)
    rays = camera.lift(uv)
    proj = pix @ cols.T  # (P, N): pixel . c_i
    col_norm = np.linalg.norm(cols, axis=-1)
    cosine = proj / (np.sqrt(np.einsum("pc,pc->p", pix, pix))[:, None] * col_norm)
    finite = np.all(np.isfinite(n_pred), axis=-1) & (np.linalg.norm(np.nan_to_num(n_pred), axis=-1) > 0)
    in_band = np.zeros((len(uv), N), dtype=bool)
    if finite.any():
        in_band[:, finite] = (conic_distance_px(camera, n_pred[finite], rays) <= config.search_band_px).T
    score = np.where(in_band, cosine, -np.inf)
    best = np.argmax(score, axis=1)
    rows = np.arange(len(uv))
    alpha = proj[rows, best] / (col_norm[best] ** 2)
    ok = (score[rows, best] >= config.min_cosine) & (alpha >= config.min_alpha)
    line = np.where(ok, best, -1)
    out = []
    for i in range(N):
        sel = np.flatnonzero(line == i)
        out.append(_LinePixels(uv[sel], alpha[sel], rays[sel], _scale_px(camera, rays[sel], n_pred[i])))
    return out


def fit_normal_robust(
    camera: CentralCamera,
    uv: ArrayLike,
    weight: ArrayLike,
    rng: np.random.Generator,
    config: ExtractionConfig = ExtractionConfig(),
    n_prior: ArrayLike | None = None,
) -> tuple[FloatArray, NDArray[np.bool_]]:
    """Steps 2-3 (module doc) for one line: unit normal (3,) and the inlier mask (P,).

    NaN normal (and no inliers) when fewer than ``config.min_pixels`` pixels support the fit.
    """
    uv = np.asarray(uv, dtype=float).reshape(-1, 2)
    return fit_normal_rays(camera, camera.lift(uv), weight, rng, config, n_prior)


def fit_normal_rays(
    camera: CentralCamera,
    rays: ArrayLike,
    weight: ArrayLike,
    rng: np.random.Generator,
    config: ExtractionConfig = ExtractionConfig(),
    n_prior: ArrayLike | None = None,
    scale_px: ArrayLike | None = None,
) -> tuple[FloatArray, NDArray[np.bool_]]:
    """Step 3 (module doc) on unit rays (P, 3) already lifted, weights (P,): unit normal (3,) and
    the inlier mask (P,) (NaN normal below ``config.min_pixels`` inliers). The one robust fit of a
    line image, also that of the moving-edge tracker (:mod:`.tracker`). ``scale_px`` (P,): the
    pixels per radian g at the rays when the caller has them (:func:`pixel_scale` for a nearby
    normal, as a tracker does from its previous one), used for every hypothesis and refit; by
    default the paper's camera's (exact) or, for a unified camera, each normal's own."""
    d = np.asarray(rays, dtype=float).reshape(-1, 3)
    if scale_px is not None:
        g = np.asarray(scale_px, dtype=float).reshape(-1)
    else:
        g = _scale_px(camera, d) if isinstance(camera, ParaCatadioptricCamera) else None
    return _fit_rays(camera, d, g, np.asarray(weight, dtype=float).reshape(-1), rng, config, n_prior)


def _fit_rays(
    camera: CentralCamera,
    d: FloatArray,
    g: FloatArray | None,
    w: FloatArray,
    rng: np.random.Generator,
    config: ExtractionConfig,
    n_prior: ArrayLike | None,
) -> tuple[FloatArray, NDArray[np.bool_]]:
    """Step 3 of :func:`fit_normal_robust` on the lifted rays d (P, 3), coverage weights w (P,)
    and, for the paper's (conformal) camera, the scales g (P,) [px/rad]. For a unified camera
    (g None) the scale depends on the normal: each hypothesis is scored with its own and every
    refit re-weights with the current normal's."""
    P = len(d)
    nan = np.full(3, np.nan)
    if P < max(config.min_pixels, 2):
        return nan, np.zeros(P, dtype=bool)
    hyp = _hypotheses(d, rng, config.hypotheses, n_prior)
    sub = rng.choice(P, size=min(P, config.scoring_pixels), replace=False)
    g_sub = _scale_px(camera, d[sub], hyp) if g is None else g[sub]
    res = np.abs(hyp @ d[sub].T) * g_sub  # (H, S) pixel residuals (small-angle)
    n = hyp[int(np.argmax((res < config.inlier_px) @ w[sub]))]
    for _ in range(max(config.refits, 1)):
        g_n = _scale_px(camera, d, n) if g is None else g
        inl = np.abs(d @ n) * g_n < config.inlier_px
        if np.count_nonzero(inl) < config.min_pixels:
            return nan, np.zeros(P, dtype=bool)
        n = _smallest_eigenvector((d * (w * g_n * g_n * inl)[:, None]).T @ d)
    g_n = _scale_px(camera, d, n) if g is None else g
    return n, np.abs(d @ n) * g_n < config.inlier_px


def _smallest_eigenvector(S: FloatArray) -> FloatArray:
    """Unit eigenvector of the smallest eigenvalue of the weighted scatter matrix
    ``S = sum_k w_k d_k d_k^T`` (3, 3): the least-squares normal of ``n . d_k = 0`` (eq. 7), as in
    :func:`paraservo_viz.sensors.noise.fit_line_normals` (which builds S by a three-operand einsum,
    ~4x slower than this matmul for one line of 1500 rays)."""
    return np.linalg.eigh(S)[1][:, 0]


def _hypotheses(d: FloatArray, rng: np.random.Generator, count: int, n_prior: ArrayLike | None) -> FloatArray:
    """Unit plane normals through random ray pairs ``d_i x d_j`` (degenerate pairs dropped), plus
    the prior normal when given; (H, 3)."""
    ij = rng.integers(0, len(d), size=(max(count, 1), 2))
    h = cross(d[ij[:, 0]], d[ij[:, 1]])
    norm = np.linalg.norm(h, axis=-1)
    h = h[norm > 1e-9] / norm[norm > 1e-9, None]
    if n_prior is not None and np.all(np.isfinite(n_prior)) and np.linalg.norm(n_prior) > 0:
        prior = np.asarray(n_prior, dtype=float)
        h = np.concatenate([prior[None] / np.linalg.norm(prior), h])
    return h if len(h) else np.array([[0.0, 0.0, 1.0]])


def measure_image(
    camera: CentralCamera,
    image: ArrayLike,
    n_pred: ArrayLike,
    rng: np.random.Generator,
    *,
    colors: ArrayLike | None = None,
    config: ExtractionConfig = ExtractionConfig(),
    features: Callable[[FloatArray], FloatArray] | None = None,
) -> Measurement:
    """Steps 1-4 (module doc) on a lines-only image: a :class:`Measurement` whose ``pixels`` are
    each line's inlier pixels (padded with NaN, ``mask`` False there) and ``s`` the features of the
    fitted normals (NaN for a line with too few pixels): ``features`` (fitted normals (N, 3) -> s),
    by default eq. (17) ``(n_x, n_y)/(a_p n_z)`` for the paper's camera, ``(n_x, n_y)/n_z`` for a
    unified one."""
    n_pred = np.atleast_2d(np.asarray(n_pred, dtype=float))
    found = _line_pixels(image, camera, n_pred, colors, config)
    conformal = isinstance(camera, ParaCatadioptricCamera)
    normals, kept = [], []
    for px, prior in zip(found, n_pred):
        n, inl = _fit_rays(camera, px.rays, px.g if conformal else None, px.alpha, rng, config, prior)
        if np.all(np.isfinite(n)) and np.all(np.isfinite(prior)) and n @ prior < 0:
            n = -n
        normals.append(n)
        kept.append(px.uv[inl])
    N = len(n_pred)
    M = max([len(k) for k in kept] + [1])
    pixels = np.full((N, M, 2), np.nan)
    mask = np.zeros((N, M), dtype=bool)
    for i, k in enumerate(kept):
        pixels[i, : len(k)] = k
        mask[i, : len(k)] = True
    n_hat = np.array(normals).reshape(N, 3)
    with np.errstate(divide="ignore", invalid="ignore"):
        if features is not None:
            s = features(n_hat)
        elif conformal:
            s = line_features(n_hat, camera.a_p)  # type: ignore[union-attr]
        else:
            s = unified_line_features(n_hat)
    return Measurement(s=s, n_hat=n_hat, pixels=pixels, mask=mask)


def measure_features_from_image(
    camera: CentralCamera,
    n_c: ArrayLike,
    u_c: ArrayLike,
    rng: np.random.Generator,
    *,
    noise_px: float = 0.0,
    segments_c: ArrayLike | None = None,
    style: RenderStyle | None = None,
    config: ExtractionConfig = ExtractionConfig(),
    features: Callable[[FloatArray], FloatArray] | None = None,
) -> Measurement:
    """Render the lines-only image of lines ``(n_c, u_c)`` (camera frame) with every polyline
    vertex moved by uniform noise in [-noise_px, noise_px] px (the paper's Section 4 noise, as
    image noise), then :func:`measure_image` (``features`` passed on) with the true normals as the
    search prediction.

    ``style`` defaults to :data:`paraservo_viz.imaging.style.LINES_ONLY_STYLE` (1 px lines); the inlier
    threshold and the search band are widened by ``noise_px``.
    """
    img = render_lines_only(
        camera, n_c, u_c, segments_c=segments_c, style=style or LINES_ONLY_STYLE, jitter_px=noise_px, rng=rng
    )
    if noise_px > 0:
        config = dataclasses.replace(
            config, inlier_px=config.inlier_px + noise_px, search_band_px=config.search_band_px + noise_px
        )
    return measure_image(camera, img, n_c, rng, config=config, features=features)
