"""Lines: mixed finite / infinite storage, vectorised input normalisation, arcs of infinite lines (issue 11)."""

import numpy as np
import pytest

from paraservo_viz import ScenarioError
from paraservo_viz.core.arcs import HALF_PI, segment_phi_range, visible, visible_arc_intervals
from paraservo_viz.core.camera import ParaCatadioptricCamera
from paraservo_viz.core.lines import PLUECKER_TOLERANCE, Lines, closest_point, normalize_pluecker
from paraservo_viz.core.se3 import pose_to_matrix


def _reference_normalize(n, u, where="lines"):
    """The per-line loop normalize_pluecker was before it was vectorised (its results and messages)."""
    n = np.atleast_2d(np.asarray(n, dtype=float)).copy()
    u = np.atleast_2d(np.asarray(u, dtype=float)).copy()
    notes = []
    for i in range(len(u)):
        at = f"{where}[{i}]"
        if not (np.all(np.isfinite(n[i])) and np.all(np.isfinite(u[i]))):
            raise ScenarioError(at, "n and u must be finite numbers")
        nu = float(np.linalg.norm(u[i]))
        if nu < 1e-12:
            raise ScenarioError(f"{at}.u", "is the zero vector, not a direction")
        if abs(nu - 1.0) > PLUECKER_TOLERANCE:
            raise ScenarioError(f"{at}.u", f"must be a unit vector, |u| = {nu:.6g}")
        if abs(nu - 1.0) > 1e-12:
            u[i] /= nu
            n[i] /= nu
        nn = max(float(np.linalg.norm(n[i])), 1e-6)  # n = 0 (through the world origin) is a valid line
        dot = float(u[i] @ n[i])
        if abs(dot) > PLUECKER_TOLERANCE * nn:
            raise ScenarioError(at, f"u.n = {dot:.3g} is not 0: n must be normal to u (Pluecker constraint)")
        if abs(dot) > 1e-12 * nn:
            n[i] -= dot * u[i]
        if abs(nu - 1.0) > 1e-12 or abs(dot) > 1e-12 * nn:
            notes.append(f"{at}: re-orthogonalised (|u| was {nu:.7f}, u.n was {dot:.2e}; n moved by {abs(dot):.2e} m)")
    return n, u, notes


def _random_lines(rng, count):
    u = rng.normal(size=(count, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    P = rng.uniform(-1, 1, size=(count, 3)) + [0.0, 0.0, 0.5]
    return np.cross(P, u), u


def test_vectorised_normalisation_gives_the_per_line_bits_and_notes():
    rng = np.random.default_rng(3)
    n, u = _random_lines(rng, 400)
    # a mix of exact lines, rounded ones (corrected with a note) and ones just inside the tolerance
    u[::3] = np.round(u[::3], 4)
    n[::5] = np.round(n[::5], 4)
    u[7] *= 1.0 + 0.5 * PLUECKER_TOLERANCE
    n[11] += 0.5 * PLUECKER_TOLERANCE * np.linalg.norm(n[11]) * u[11]
    got = normalize_pluecker(n, u)
    want = _reference_normalize(n, u)
    assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])
    assert got[2] == want[2] and len(got[2]) > 100


@pytest.mark.parametrize(
    "row, change",
    [
        (5, lambda n, u: (n, u * 0.0)),
        (6, lambda n, u: (n, u * 2.0)),
        (7, lambda n, u: (n * np.nan, u)),
        (8, lambda n, u: (n * 0.0 + 1e-7 * u, u)),  # |n| ~ 0: u.n against 1e-6 m
        (9, lambda n, u: (n + 0.5 * np.linalg.norm(n) * u, u)),
    ],
)
def test_vectorised_normalisation_names_the_first_offending_line(row, change):
    rng = np.random.default_rng(4)
    n, u = _random_lines(rng, 1000)
    n[row], u[row] = change(n[row], u[row])
    n[900], u[900] = n[900], u[900] * 3.0  # a later offender is not the one reported
    with pytest.raises(ScenarioError) as got:
        normalize_pluecker(n, u)
    with pytest.raises(ScenarioError) as want:
        _reference_normalize(n, u)
    assert str(got.value) == str(want.value) and got.value.where.startswith(f"lines[{row}]")


def test_a_line_through_the_world_origin_is_kept():
    """n = 0 in the world frame is a line through the world origin, not through the mirror focus
    (that depends on the pose: the sensor checks the camera-frame n at the scenario's poses)."""
    n, u, notes = normalize_pluecker([[0, 0, 0], [0, 0, -1]], [[0, 1, 0], [0, 1, 0]])
    assert n[0].tolist() == [0, 0, 0] and u[0].tolist() == [0, 1, 0] and not notes


def test_lines_far_away_are_refused():
    with pytest.raises(ScenarioError, match=r"lines\[1\].n: \|n\| = 2e\+03 m"):
        normalize_pluecker([[0, 0, -1], [0, 0, -2000.0], [0, 0, 1e300]], [[0, 1, 0], [0, 1, 0], [1, 0, 0]])


def test_lines_store_a_mix_of_segments_and_infinite_lines():
    n, u = _random_lines(np.random.default_rng(5), 3)
    P0 = closest_point(n, u)
    seg = np.stack([P0 - u, P0 + u], axis=1)
    seg[[0, 2]] = np.nan
    lines = Lines(n=n, u=u, segments=seg)
    assert lines.finite.tolist() == [False, True, False]
    cMo = pose_to_matrix([0.1, 0.2, 1.0, 0.1, 0.2, 0.3])
    ends = lines.segments_in(cMo)
    assert np.isnan(ends[[0, 2]]).all() and np.isfinite(ends[1]).all()
    batch = lines.segments_in(np.stack([cMo, cMo]))
    assert batch.shape == (2, 3, 2, 3) and np.array_equal(batch[1], ends, equal_nan=True)
    # all infinite: stored as None (the fast path's case), and a wrong shape is refused
    assert Lines(n=n, u=u, segments=np.full((3, 2, 3), np.nan)).segments is None
    assert Lines(n=n, u=u).finite.tolist() == [False] * 3
    with pytest.raises(ScenarioError, match="segments"):
        Lines(n=n, u=u, segments=np.zeros((2, 2, 3)))


@pytest.mark.parametrize("rim, blind", [(1.25, 0.15), (0.9, 0.3), (3.0, 0.0), (1.0, 0.5), (0.6, 0.55)])
def test_an_infinite_line_among_segments_is_its_whole_arc(rim, blind):
    """NaN end points give the phi range (-pi/2, pi/2), and visibility exactly that of phi_range=None."""
    rng = np.random.default_rng(6)
    cam = ParaCatadioptricCamera(rim_ratio=rim, blind_ratio=blind)
    n, u = _random_lines(rng, 300)
    nan = np.full((300, 3), np.nan)
    pr = segment_phi_range(n, u, nan, nan)
    assert np.array_equal(pr, np.tile([-HALF_PI, HALF_PI], (300, 1)))
    assert np.array_equal(visible(cam, n, u, pr), visible(cam, n, u))
    for a, b in zip(visible_arc_intervals(cam, n, u, pr), visible_arc_intervals(cam, n, u)):
        assert np.array_equal(a, b)
    # rows of finite segments keep their own range
    P0 = closest_point(n, u)
    P1, P2 = P0 - 0.3 * u, P0 + 0.3 * u
    P1[::2] = np.nan
    mixed = segment_phi_range(n, u, P1, P2)
    assert np.array_equal(mixed[1::2], segment_phi_range(n[1::2], u[1::2], P1[1::2], P2[1::2]))
    assert np.array_equal(mixed[::2], pr[::2])
