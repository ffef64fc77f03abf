"""The trajectory the 3D view draws: camera centres spread evenly along the path (app/scene.py)."""

from __future__ import annotations

import numpy as np
import pytest

from paraservo_viz.app.scene import along_path


def _converging_path(k: int) -> np.ndarray:
    """A camera that covers most of its path in the first steps, as a converging servo does."""
    t = np.linspace(0.0, 80.0, k)
    r = np.exp(-t / 2.0)
    return np.stack([0.5 * r * np.cos(3 * r), 0.5 * r * np.sin(3 * r), 0.1 * t / 80.0], axis=-1)


def _path_length(p: np.ndarray) -> np.ndarray:
    return np.concatenate(([0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))))


@pytest.mark.parametrize("k, n", [(2000, 500), (2000, 2), (5000, 37), (600, 500)])
def test_drawn_points_are_recorded_centres_in_order_spread_along_the_path(k, n):
    pts = _converging_path(k)
    out = along_path(pts, n)
    assert 2 <= len(out) <= n
    idx = [int(np.flatnonzero((pts == p).all(axis=1))[0]) for p in out]  # each one of the points given
    assert idx == sorted(set(idx)) and idx[0] == 0 and idx[-1] == k - 1  # in order, both ends kept
    s = _path_length(pts)
    step = np.diff(s).max()
    gaps = np.diff(s[idx])
    assert gaps.max() <= s[-1] / (n - 2 if n > 2 else 1) + step + 1e-12
    if k >= 2 * n > 4:  # evenly over time would leave the start (where the camera moves) with few points
        assert gaps.max() < np.diff(s[np.linspace(0, k - 1, n).astype(int)]).max() / 2


def test_few_points_are_all_drawn_and_a_still_camera_gives_its_ends():
    pts = _converging_path(300)
    assert along_path(pts, 500) is pts
    still = np.zeros((1000, 3))
    assert np.array_equal(along_path(still, 500), np.zeros((2, 3)))


def test_a_path_beyond_float_range_is_spread_over_time_without_error():
    pts = _converging_path(1000)
    pts[500:] = 1e308
    pts[-1] = -1e308
    out = along_path(pts, 100)
    assert len(out) == 100 and np.array_equal(out[0], pts[0]) and np.array_equal(out[-1], pts[-1])
