import numpy as np
import pytest

from paraservo_viz import AdaptiveGain, ControlLaw, ScenarioError, control_law, pseudo_inverse, saturate


def test_pseudo_inverse_full_rank(rng):
    L = rng.normal(size=(6, 6))
    P = pseudo_inverse(L)
    assert P.rank == 6
    assert np.allclose(P.pinv, np.linalg.inv(L))
    assert P.cond == pytest.approx(np.linalg.cond(L))


def test_pseudo_inverse_threshold_drops_small_singular_values(rng):
    U, _ = np.linalg.qr(rng.normal(size=(8, 8)))
    V, _ = np.linalg.qr(rng.normal(size=(6, 6)))
    sv = np.array([5, 3, 2, 1, 1e-3, 1e-9])
    L = U[:, :6] @ np.diag(sv) @ V.T
    P = pseudo_inverse(L, sv_threshold=1e-6)
    assert P.rank == 5
    expected = V[:, :5] @ np.diag(1 / sv[:5]) @ U[:, :5].T
    assert np.allclose(P.pinv, expected)


def test_saturation_keeps_direction():
    T = np.array([1.0, 2.0, 2.0, 0.1, 0.0, 0.0])
    out, f = saturate(T, 0.3, None)
    assert np.linalg.norm(out[:3]) == pytest.approx(0.3)
    assert np.allclose(out / f, T)
    out, f = saturate(T, 10, 0.05)
    assert np.linalg.norm(out[3:]) == pytest.approx(0.05) and f == pytest.approx(0.5)
    assert saturate(T, None, None)[1] == 1.0


def test_adaptive_gain_is_vispstyle():
    g = AdaptiveGain(gain_at_zero=4.0, gain_at_infinity=0.4, slope_at_zero=30.0)
    assert g(0.0) == pytest.approx(4.0)
    assert g(1e6) == pytest.approx(0.4)
    h = 1e-7
    assert (g(h) - g(0.0)) / h == pytest.approx(-30.0, rel=1e-4)


def test_law_modes(rng):
    L = rng.normal(size=(6, 6))
    Ls = rng.normal(size=(6, 6))
    e = rng.normal(size=6)
    for mode, M in (("current", L), ("desired", Ls), ("mean", 0.5 * (L + Ls))):
        out = control_law(ControlLaw(gain=0.7, interaction=mode), e, L, Ls)
        assert np.allclose(out.T, -0.7 * np.linalg.solve(M, e))
        # the law makes the linearised error decrease: M T = -lambda e
        assert np.allclose(M @ out.T, -0.7 * e)


@pytest.mark.parametrize("kwargs", [{"gain": -1}, {"gain": 0}, {"gain": float("nan")}, {"gain": 1e9}, {"interaction": "foo"}, {"max_linear_speed": -1.0}])
def test_bad_law(kwargs):
    with pytest.raises(ScenarioError):
        ControlLaw(**kwargs)
