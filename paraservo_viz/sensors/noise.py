"""The simulated sensor's noise model (paper Section 4): noisy image points of each visible arc and
the constrained fit of the line image they give.

"Additive noise with maximum amplitude of 1 pixel", for any central camera: points sampled evenly along the visible arc
(:func:`~paraservo_viz.core.arcs.sample_visible_arc`) are projected to pixels, uniform noise in
[-noise_px, noise_px] is added to each coordinate, the points are lifted back to rays, and the
interpretation-plane normal is re-estimated by the fit constrained to paracatadioptric line images:
a line image is fixed by n (3 unknowns, linear), ``n . lift(u_k) = 0``, solved in the
least-squares sense as the smallest eigenvector of the rays' scatter matrix. The features are then
eq. (17) of the fitted normal.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike

from ..core.arcs import BandCamera, sample_visible_arc
from ..core.features import line_features
from ..core.kernels import FloatArray
from .base import Measurement


def fit_line_normals(rays: ArrayLike, mask: ArrayLike | None = None) -> FloatArray:
    """Constrained fit of paracatadioptric line images: unit n minimising sum (n . d_k)^2.

    rays (N, M, 3) unit; mask (N, M) selects the points of each line. Returns (N, 3) unit normals
    (NaN for lines with fewer than 2 points). The 3 unknowns are linear: this is the
    least-squares solution of ``p_k^T A(n) p_k = 0`` in ray space (see module docstring).
    """
    d = np.asarray(rays, dtype=float)
    w = np.ones(d.shape[:-1]) if mask is None else np.asarray(mask, dtype=float)
    S = np.einsum("nm,nmi,nmj->nij", w, d, d)
    _, vecs = np.linalg.eigh(S)
    normal = vecs[..., :, 0]
    return np.where((w.sum(-1) >= 2)[:, None], normal, np.nan)


def measure_features(
    camera: BandCamera,
    n: ArrayLike,
    u: ArrayLike,
    noise_px: float,
    rng: np.random.Generator,
    points_per_line: int = 50,
    phi_range: ArrayLike | None = None,
    features: Callable[[FloatArray], FloatArray] | None = None,
) -> Measurement:
    """Image points of each visible arc + uniform pixel noise -> lift -> constrained fit -> features.

    ``camera``: any central camera with ``dz_band``, ``project`` and ``lift`` (the paper's
    :class:`~paraservo_viz.core.camera.ParaCatadioptricCamera` or a
    :class:`~paraservo_viz.core.unified.UnifiedCamera`); ``features`` maps the fitted normals
    (N, 3) to s (default: eq. 17, ``(n_x, n_y)/(a_p n_z)``). Points whose noisy pixel has no lift
    (outside the lift's domain for xi > 1, or where a distortion cannot be inverted) are dropped
    from the fit (``mask`` False).
    """
    n = np.asarray(n, dtype=float)
    rays, mask = sample_visible_arc(camera, n, u, points_per_line, phi_range)
    uv = camera.project(rays)
    if noise_px > 0:
        uv = uv + rng.uniform(-noise_px, noise_px, size=uv.shape)
    lifted = camera.lift(uv)
    finite = np.isfinite(lifted[..., 0]) & np.isfinite(lifted[..., 1]) & np.isfinite(lifted[..., 2])
    if not finite[mask].all():
        mask = mask & finite
        lifted = np.where(mask[..., None], lifted, 0.0)
    n_hat = fit_line_normals(lifted, mask)
    sign = np.sign(np.sum(n_hat * n, axis=-1))
    n_hat = n_hat * np.where(sign == 0, 1.0, sign)[:, None]
    uv = np.where(mask[..., None], uv, np.nan)
    s = line_features(n_hat, camera.a_p) if features is None else features(n_hat)  # type: ignore[attr-defined]
    return Measurement(s=s, n_hat=n_hat, pixels=uv, mask=mask)
