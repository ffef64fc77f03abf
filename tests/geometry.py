"""Random valid lines and poses for the model tests (not a conftest: tests/browser has its own)."""

from __future__ import annotations

import numpy as np

from paraservo_viz.core.se3 import cross


def random_lines(rng: np.random.Generator, count: int) -> tuple[np.ndarray, np.ndarray]:
    """Pluecker (n, u) of random lines through points 0.5-2 m away (camera frame)."""
    u = rng.normal(size=(count, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    P = rng.normal(size=(count, 3))
    P *= rng.uniform(0.5, 2.0, size=(count, 1)) / np.linalg.norm(P, axis=1, keepdims=True)
    return cross(P, u), u


def random_pose(rng: np.random.Generator, t_scale: float = 0.3, r_scale: float = 0.5) -> np.ndarray:
    return np.concatenate([rng.uniform(-t_scale, t_scale, 3), rng.uniform(-r_scale, r_scale, 3)])
