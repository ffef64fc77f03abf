"""Line images and line features of the unified central camera (:mod:`.unified`), vectorised.

A line (n, u) (Pluecker, camera frame) lies in the interpretation plane ``h . X = 0``, h = n/|n|.
The lifted ray ``(eta m, eta - xi)`` of an image point m is in that plane iff
``eta (h_x x + h_y y + h_z) = xi h_z``; with ``eta^2 (1 + r^2) - 2 xi eta + xi^2 - 1 = 0`` (the
ray is unit) this is ``(m, 1)^T Omega (m, 1) = 0`` (Barreto-Araujo):

    Omega = [[h_x^2 (1 - xi^2) - h_z^2 xi^2, h_x h_y (1 - xi^2),           h_x h_z],
             [h_x h_y (1 - xi^2),           h_y^2 (1 - xi^2) - h_z^2 xi^2, h_y h_z],
             [h_x h_z,                      h_y h_z,                       h_z^2  ]]

an ellipse, parabola or hyperbola; a straight line at xi = 0 (``Omega = h h^T`` up to the
h_z^2 xi^2 terms), a circle at xi = 1.

Two feature sets, neither depending on xi (only visibility and the image do):

* ``s = (Omega_13, Omega_23)/Omega_33 = (n_x, n_y)/n_z`` [dimensionless]: the paper's eq. (17) with
  a_p = 1 (the paracatadioptric s times a_p), ``L = (1/n_z) [[1, 0, -s_1], [0, 1, -s_2]] [[u]x [n]x]``
  (eq. 18-21 with a_p = 1), singular where n_z = 0 (the plane contains the mirror axis).
* the unit normal ``h = n/|n|`` on the sphere (3 features, rank 2 per line), with
  ``h' = (I - h h^T) n'/|n|`` and ``n' = [u]x v + [n]x w`` (eq. 19):
  ``L_h = [(1/|n|)(I - h h^T)[u]x, [h]x]``, since ``(I - h h^T)[n]x/|n| = [h]x - h (h^T [h]x) = [h]x``:
  the rotation block does not depend on the depth |n| (nor on anything but h), only the
  translation block does. Defined for every n != 0.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .features import line_features, line_interaction
from .kernels import FloatArray
from .se3 import skew


def unified_line_conic(n: ArrayLike, xi: float) -> FloatArray:
    """Omega (..., 3, 3) of the lines of normal n (..., 3) (any scale; h = n/|n| is used) for xi."""
    n = np.asarray(n, dtype=float)
    h = n / np.linalg.norm(n, axis=-1, keepdims=True)
    hx, hy, hz = h[..., 0], h[..., 1], h[..., 2]
    a = 1.0 - xi * xi
    b = xi * xi * hz * hz
    return np.stack(
        [
            np.stack([hx * hx * a - b, hx * hy * a, hx * hz], -1),
            np.stack([hx * hy * a, hy * hy * a - b, hy * hz], -1),
            np.stack([hx * hz, hy * hz, hz * hz], -1),
        ],
        -2,
    )


def unified_line_features(n: ArrayLike) -> FloatArray:
    """``s = (n_x, n_y)/n_z`` (..., 2) [dimensionless] of normals n (..., 3): eq. (17) with a_p = 1
    (the same arithmetic, bit for bit, as :func:`~.features.line_features` ``(n, 1.0)``)."""
    return line_features(n, 1.0)


def unified_line_interaction(n: ArrayLike, u: ArrayLike) -> FloatArray:
    """L (..., 2, 6) of s = (n_x, n_y)/n_z: ``(1/n_z) [[1, 0, -s_1], [0, 1, -s_2]] [[u]x [n]x]``;
    translational columns in 1/m (per m/s), rotational dimensionless (per rad/s); inf where n_z = 0.
    It is :func:`~.features.line_interaction` with a_p = 1."""
    return line_interaction(n, u, 1.0)


def sphere_features(n: ArrayLike) -> FloatArray:
    """The unit normal ``h = n/|n|`` (..., 3) of each interpretation plane [dimensionless]."""
    n = np.asarray(n, dtype=float)
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


def sphere_interaction(n: ArrayLike, u: ArrayLike) -> FloatArray:
    """L_h (..., 3, 6) of h = n/|n|: ``[(1/|n|)(I - h h^T)[u]x, [h]x]`` (module docstring);
    translational columns in 1/m, rotational dimensionless and depth-free."""
    n = np.asarray(n, dtype=float)
    dist = np.linalg.norm(n, axis=-1)
    h = n / dist[..., None]
    P = np.eye(3) - h[..., :, None] * h[..., None, :]
    return np.concatenate([(P @ skew(u)) / dist[..., None, None], skew(h)], axis=-1)
