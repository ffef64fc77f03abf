"""The simulated sensor's noise model (paper Section 4): noisy image points of each visible arc and
the constrained fit of the line image they give.

"Additive noise with maximum amplitude of 1 pixel": points sampled evenly along the visible arc
(:func:`~paraservo_viz.core.arcs.sample_visible_arc`) are projected to pixels, uniform noise in
[-noise_px, noise_px] is added to each coordinate, the points are lifted back to rays, and the
interpretation-plane normal is re-estimated by the fit constrained to paracatadioptric line images:
a line image is fixed by n (3 unknowns, linear), ``n . lift(u_k) = 0``, solved in the
least-squares sense as the smallest eigenvector of the rays' scatter matrix. The features are then
eq. (17) of the fitted normal.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..core.arcs import sample_visible_arc
from ..core.camera import ParaCatadioptricCamera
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
    camera: ParaCatadioptricCamera,
    n: ArrayLike,
    u: ArrayLike,
    noise_px: float,
    rng: np.random.Generator,
    points_per_line: int = 50,
    phi_range: ArrayLike | None = None,
) -> Measurement:
    """Image points of each visible arc + uniform pixel noise -> constrained fit -> features s."""
    n = np.asarray(n, dtype=float)
    rays, mask = sample_visible_arc(camera, n, u, points_per_line, phi_range)
    uv = camera.project(rays)
    if noise_px > 0:
        uv = uv + rng.uniform(-noise_px, noise_px, size=uv.shape)
    n_hat = fit_line_normals(camera.lift(uv), mask)
    sign = np.sign(np.sum(n_hat * n, axis=-1))
    n_hat = n_hat * np.where(sign == 0, 1.0, sign)[:, None]
    uv = np.where(mask[..., None], uv, np.nan)
    return Measurement(s=line_features(n_hat, camera.a_p), n_hat=n_hat, pixels=uv, mask=mask)
