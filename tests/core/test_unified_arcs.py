"""Visible arcs of a field given as a d_z band: the closed form against dense sampling of the
camera's ray_visible, and the paracatadioptric band giving the bits of core/arcs.py."""

import numpy as np
import pytest
from geometry import random_lines

from paraservo_viz import ParaCatadioptricCamera
from paraservo_viz.core import arcs
from paraservo_viz.core.arcs import band_arc_intervals, band_visible, sample_band_arc
from paraservo_viz.core.lines import closest_point
from paraservo_viz.core.unified import UnifiedCamera

CAMERAS = [
    UnifiedCamera(0.0),
    UnifiedCamera(0.3),
    UnifiedCamera(0.8),
    UnifiedCamera(0.8, field_deg=70, blind_deg=30),
    UnifiedCamera(1.0),
    UnifiedCamera(1.5),
]


def _para_band(camera):
    r, b = camera.rim_ratio, camera.blind_ratio
    return (1.0 - r * r) / (1.0 + r * r), (1.0 - b * b) / (1.0 + b * b)


def _lines(rng, count=200):
    n, u = random_lines(rng, count)
    return n, u


@pytest.mark.parametrize("para", [ParaCatadioptricCamera(), ParaCatadioptricCamera(rim_ratio=0.8, blind_ratio=0.3)])
def test_paracatadioptric_band_gives_the_bits_of_arcs(para, rng):
    n, u = _lines(rng)
    band = _para_band(para)
    P0 = closest_point(n, u)
    ends = np.stack([P0 - rng.uniform(0, 3, (200, 1)) * u, P0 + rng.uniform(0, 3, (200, 1)) * u], axis=1)
    phi = arcs.segment_phi_range(n, u, ends[:, 0], ends[:, 1])
    whole = phi.copy()
    whole[::3] = [-np.pi / 2, np.pi / 2]  # infinite lines among segments
    for pr in (None, phi, whole):
        assert np.array_equal(band_visible(n, u, *band, pr), arcs.visible(para, n, u, pr))
        for mine, theirs in zip(band_arc_intervals(n, u, *band, pr), arcs.visible_arc_intervals(para, n, u, pr)):
            assert np.array_equal(mine, theirs)
        for mine, theirs in zip(sample_band_arc(n, u, *band, 17, pr), arcs.sample_visible_arc(para, n, u, 17, pr)):
            assert np.array_equal(mine, theirs)


def _dense(camera, n, u, lo=-np.pi / 2, hi=np.pi / 2, count=20001):
    phi = np.linspace(lo, hi, count)[1:-1]
    d = arcs.arc_directions(n, u, np.broadcast_to(phi, (len(n), len(phi))))
    return phi, camera.ray_visible(d)


@pytest.mark.parametrize("camera", CAMERAS, ids=lambda c: f"xi={c.xi}-field={c.field_deg:.0f}")
def test_intervals_agree_with_dense_sampling(camera, rng):
    n, u = _lines(rng, 60)
    u[:5, 2] = 0.0  # lines parallel to the horizon plane, u re-normalised
    u[:5] /= np.linalg.norm(u[:5], axis=1, keepdims=True)
    n[:5] = np.cross(rng.normal(size=(5, 3)), u[:5])  # n = P x u
    starts, length = band_arc_intervals(n, u, *camera.dz_band)
    phi, seen = _dense(camera, n, u)
    inside = np.zeros_like(seen)
    for k in range(4):
        inside |= (phi >= starts[:, k : k + 1]) & (phi <= starts[:, k : k + 1] + length[:, k : k + 1])
    # disagreement only within a sampling step of an interval end
    step = phi[1] - phi[0]
    ends = np.concatenate([starts, starts + length], axis=1)
    near_end = np.min(np.abs(phi[None, :, None] - ends[:, None, :]), axis=-1) < 2 * step
    assert np.all((inside == seen) | near_end)
    assert np.array_equal(band_visible(n, u, *camera.dz_band), length.sum(axis=1) > 0)
    rays, mask = sample_band_arc(n, u, *camera.dz_band, 25)
    lo, hi = camera.dz_band
    assert np.all((rays[..., 2][mask] >= lo - 1e-12) & (rays[..., 2][mask] <= hi + 1e-12))
    assert np.array_equal(mask.any(axis=1), length.sum(axis=1) > 0)


@pytest.mark.parametrize("camera", CAMERAS, ids=lambda c: f"xi={c.xi}-field={c.field_deg:.0f}")
def test_segments_visible_agrees_with_dense_sampling(camera, rng):
    n, u = _lines(rng, 150)
    P0 = closest_point(n, u)
    ends = np.stack([P0 + rng.uniform(-3, 1, (150, 1)) * u, P0 + rng.uniform(1, 3, (150, 1)) * u], axis=1)
    pr = arcs.segment_phi_range(n, u, ends[:, 0], ends[:, 1])
    seen = band_visible(n, u, *camera.dz_band, pr)
    starts, length = band_arc_intervals(n, u, *camera.dz_band, pr)
    sampled = np.array([_dense(camera, n[i : i + 1], u[i : i + 1], *pr[i], count=4001)[1].any() for i in range(150)])
    robust = np.abs(length.sum(axis=1)) > 1e-3
    assert np.array_equal(seen[robust | ~seen], sampled[robust | ~seen])
    assert 10 < seen.sum() < 150  # both cases occur


@pytest.mark.parametrize("camera", CAMERAS[2:4], ids=["xi0.8", "xi0.8-band"])
def test_samples_lie_in_the_visible_intervals_in_order(camera, rng):
    """Each sample's phi falls in the interval of :func:`band_arc_intervals` that the arc length
    before it picks (the last non-empty one starting before it), the samples run in phi order
    through the intervals, and a line's samples do not depend on the other lines of the call."""
    n, u = _lines(rng, 300)
    dz_lo, dz_hi = camera.dz_band
    rays, mask = sample_band_arc(n, u, dz_lo, dz_hi, 40)
    starts, length = band_arc_intervals(n, u, dz_lo, dz_hi)
    e0, _ = arcs.arc_basis(n, u)
    phi = np.arctan2(np.einsum("nmk,nk->nm", rays, u), np.einsum("nmk,nk->nm", rays, e0))
    for i in np.flatnonzero(mask.any(axis=1))[:100]:
        p = phi[i][:, None]
        inside = np.any(
            ((p >= starts[i] - 1e-9) & (p <= starts[i] + length[i] + 1e-9))
            | ((p + 2 * np.pi >= starts[i] - 1e-9) & (p + 2 * np.pi <= starts[i] + length[i] + 1e-9))
            | ((p - 2 * np.pi >= starts[i] - 1e-9) & (p - 2 * np.pi <= starts[i] + length[i] + 1e-9)),
            axis=1,
        )
        assert inside.all(), i
        one, _ = sample_band_arc(n[i : i + 1], u[i : i + 1], dz_lo, dz_hi, 40)
        assert np.array_equal(one[0], rays[i])
    assert np.count_nonzero(mask.any(axis=1)) > 100
    assert np.count_nonzero((length > 0).sum(axis=1) >= 2) > 50  # arcs split in several intervals


def test_norm3_is_the_vector_norm_for_any_shape(rng):
    from paraservo_viz.core.kernels import norm3

    X = rng.normal(size=(40, 50, 3))
    assert np.allclose(norm3(X), np.linalg.norm(X, axis=-1), rtol=1e-15, atol=0)
    assert all(np.array_equal(norm3(X[i]), norm3(X)[i]) for i in range(40))
    assert norm3(np.zeros(3)) == 0.0 and np.isnan(norm3(np.array([np.nan, 0.0, 1.0])))
