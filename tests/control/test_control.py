import math

import numpy as np
import pytest

from paraservo_viz import AdaptiveGain, ControlLaw, ScenarioError, control_law, pseudo_inverse, saturate
from paraservo_viz.control import condition_numbers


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


@pytest.mark.parametrize(
    "kwargs",
    [
        {"gain": -1},
        {"gain": 0},
        {"gain": float("nan")},
        {"gain": 1e9},
        {"interaction": "foo"},
        {"max_linear_speed": -1.0},
    ],
)
def test_bad_law(kwargs):
    with pytest.raises(ScenarioError):
        ControlLaw(**kwargs)


def _with_singular_values(rng, sv, rows=6):
    U, _ = np.linalg.qr(rng.normal(size=(rows, rows)))
    V, _ = np.linalg.qr(rng.normal(size=(6, 6)))
    return U[:, :6] @ np.diag(sv) @ V.T


def _reference_task(L, e, sv_threshold=1e-6):
    return pseudo_inverse(L, sv_threshold).pinv @ e


@pytest.mark.parametrize("rows", [6, 8])
def test_law_is_the_least_squares_solution(rng, rows):
    """Well conditioned (normal equations, first bound), spread singular values (second bound),
    cond above the normal-equations limit and rank 5 (SVD): all give L^+ e."""
    e = rng.normal(size=rows)
    cases = {
        "well": rng.normal(size=(rows, 6)),
        "spread": _with_singular_values(rng, [1, 0.5, 0.1, 0.03, 0.01, 0.002], rows),
        "ill": _with_singular_values(rng, [1, 1, 1, 1, 1, 1e-5], rows),
        "rank5": _with_singular_values(rng, [3, 2, 1, 1, 0.5, 1e-9], rows),
    }
    for name, L in cases.items():
        out = control_law(ControlLaw(gain=1.0), e, L, L)
        ref = _reference_task(L, e)
        assert np.allclose(out.task, ref, rtol=1e-8, atol=1e-12 * np.abs(ref).max()), name
        assert np.allclose(out.T, -ref, rtol=1e-8, atol=1e-12 * np.abs(ref).max()), name
        sv = np.linalg.svd(L, compute_uv=False)
        assert out.pinv.rank == (5 if name == "rank5" else 6), name
        assert out.pinv.cond == pytest.approx(sv[0] / sv[-1], rel=1e-6), name
        assert np.allclose(out.pinv.singular_values, sv, rtol=1e-6, atol=1e-9 * sv[0]), name
    # the SVD path is the pseudo-inverse itself, bit for bit
    L = cases["ill"]
    assert np.array_equal(control_law(ControlLaw(gain=1.0), e, L, L).task, _reference_task(L, e))


def test_batched_law_is_bit_for_bit_the_single_one(rng):
    """A batch mixing every path (first bound, second bound, SVD) gives, for each scenario,
    exactly what that scenario gives alone (the batched simulator relies on it)."""
    Ls = [rng.normal(size=(6, 6)) for _ in range(20)]
    Ls += [_with_singular_values(rng, [1, 0.5, 0.1, 0.03, 0.01, 0.002]) for _ in range(5)]
    Ls += [_with_singular_values(rng, [1, 1, 1, 1, 1, 1e-5]), _with_singular_values(rng, [3, 2, 1, 1, 0.5, 1e-9])]
    L = np.array(Ls)
    L_star = rng.normal(size=(6, 6))
    e = rng.normal(size=(len(L), 6))
    for law in (
        ControlLaw(gain=0.7),
        ControlLaw(gain=AdaptiveGain(), interaction="mean", max_linear_speed=0.5, max_angular_speed=0.3),
        ControlLaw(gain=0.5, interaction="desired"),
    ):
        batch = control_law(law, e, L, L_star)
        for i in range(len(L)):
            one = control_law(law, e[i : i + 1], L[i : i + 1], L_star)
            assert np.array_equal(batch.T[i], one.T[0]), i
            assert np.array_equal(batch.task[i], one.task[0]), i
            assert batch.pinv.take(i).rank == one.pinv.take(0).rank
            assert batch.gain[i] == one.gain[0] and batch.saturation[i] == one.saturation[0]


def test_least_squares_from_a_batchs_cholesky_is_least_squares(rng):
    """The batched step hands the scenarios its first bound leaves uncertified, with the normal
    equations and Cholesky solve it made for the whole batch, to least_squares_from_cholesky: the
    same x, rank and M^T M as least_squares on those scenarios alone, bit for bit, on every path
    (second bound, SVD, rank 5), for one scenario and for several."""
    from paraservo_viz.control import normal_equations as C

    Ls = [rng.normal(size=(6, 6)) for _ in range(C.FLOAT_LOOP_MAX + 10)]  # the batch's array form
    Ls += [_with_singular_values(rng, [1, 0.5, 0.1, 0.03, 0.01, 0.002]) for _ in range(3)]  # second bound
    Ls += [_with_singular_values(rng, [1, 1, 1, 1, 1, 1e-5]), _with_singular_values(rng, [3, 2, 1, 1, 0.5, 1e-9])]
    M, e, thr = np.array(Ls), rng.normal(size=(len(Ls), 6)), 1e-6
    aug = np.concatenate([M, e[..., None]], axis=-1)
    normal = np.matmul(np.swapaxes(aug[..., :6], -1, -2), aug)
    out = C.solve_normal_equations(normal)
    uncertified = np.flatnonzero(~(out[7] < C.certified_cond_limit(thr) * out[8]))
    assert len(uncertified) >= 5  # the spread, ill and rank-5 ones at least
    paths = set()
    for pick in [uncertified, uncertified[:1], uncertified[-1:], np.arange(len(M))]:
        x0, rank0, n0 = C.least_squares(M[pick], e[pick], thr)
        x1, rank1, n1 = C.least_squares_from_cholesky(M[pick], e[pick], normal[pick], out[:, pick], thr)
        assert np.array_equal(x0, x1)
        assert (rank0 is None and rank1 is None) or np.array_equal(rank0, rank1)
        assert (n0 is None and n1 is None) or np.array_equal(n0, n1)
        paths.add("svd" if rank0 is not None else "certified")
    assert paths == {"svd", "certified"}


def test_straight_line_kernel_is_the_loops(rng):
    """The compiled straight-line elimination computes exactly the loop-written kernel."""
    from paraservo_viz.control import normal_equations as C

    L = rng.normal(size=(6, 6))
    entries = np.concatenate([L.T @ L, (L.T @ rng.normal(size=6))[:, None]], axis=1).reshape(42).tolist()
    assert C.NORMAL_EQUATIONS(C.sqrt_or_nan, *entries) == C.normal_equations_kernel(entries, C.sqrt_or_nan)
    columns = [np.array([x, 2 * x]) for x in entries]
    compiled = C.NORMAL_EQUATIONS(C.sqrt_or_nan_array, *columns)
    loops = C.normal_equations_kernel(columns, C.sqrt_or_nan_array)
    assert all(np.array_equal(a, b) for a, b in zip(compiled, loops))
    assert all(a[0] == b for a, b in zip(compiled, C.NORMAL_EQUATIONS(C.sqrt_or_nan, *entries)))


def test_array_form_is_the_float_form_bit_for_bit(rng):
    """The batch's compiled form (one block, ufuncs writing into reused rows) gives exactly the
    float form's numbers per scenario, for well and badly conditioned and indefinite matrices,
    any strides; its rows really are reused (fewer rows than operations)."""
    from paraservo_viz.control import normal_equations as C

    Ls = [rng.normal(size=(6, 6)) for _ in range(30)]
    Ls += [_with_singular_values(rng, [1, 0.5, 0.1, 0.03, 0.01, 1e-7]) for _ in range(5)]
    aug = np.concatenate([np.array(Ls), rng.normal(size=(len(Ls), 6, 1))], axis=-1)
    normal = np.matmul(np.swapaxes(aug[..., :6], -1, -2), aug)
    normal[-3:] = rng.normal(size=(3, 6, 7))  # not positive definite: nan from the first bad pivot
    with np.errstate(all="ignore"):
        block = C.NORMAL_EQUATIONS_ARRAYS(*normal.reshape(-1, 42).T)  # strided inputs
        again = C.NORMAL_EQUATIONS_ARRAYS(*np.ascontiguousarray(normal.reshape(-1, 42).T))
    assert block.shape == (9, len(normal)) and np.array_equal(block, again, equal_nan=True)
    for i, m in enumerate(normal.reshape(-1, 42).tolist()):
        one = np.array(C.NORMAL_EQUATIONS(C.sqrt_or_nan, *m))
        if i < len(Ls):
            assert np.array_equal(block[:, i], one, equal_nan=True), i
        else:  # nan in both (np.sqrt of a negative pivot, sqrt_or_nan of it)
            assert np.isnan(one[:6]).any() and np.isnan(block[:6, i]).any(), i
    small = C.solve_normal_equations(normal[:5])  # the float loop
    large = C.solve_normal_equations(normal[: C.FLOAT_LOOP_MAX + 3])  # the array form
    assert len(normal[:5]) < C.FLOAT_LOOP_MAX and np.array_equal(small, large[:, :5])
    f = C.NORMAL_EQUATIONS_ARRAYS
    assert 9 <= f.block_rows < f.operations / 3  # ~170 operations in far fewer rows


def test_cond_report_certified_bound_and_batched_conds(rng):
    """The certified bound answers "cond > 1e4?" without an eigen-decomposition and is right;
    condition_numbers over many steps' reports gives each report's own cond, bit for bit."""
    cases = [rng.normal(size=(6, 6)) for _ in range(5)]
    cases += [_with_singular_values(rng, [1, 1, 1, 1, 1, 1e-5]), _with_singular_values(rng, [3, 2, 1, 1, 0.5, 1e-9])]
    cases += [_with_singular_values(rng, [1, 0.5, 0.1, 0.03, 0.01, 0.002], 8)]
    reports = [control_law(ControlLaw(gain=1.0), rng.normal(size=len(L)), L, L).pinv for L in cases]
    fresh = [control_law(ControlLaw(gain=1.0), rng.normal(size=len(L)), L, L).pinv for L in cases]
    for r, L in zip(reports, cases):
        true_cond = np.linalg.cond(L)
        assert r.cond_bound == math.inf or true_cond < r.cond_bound
        assert r.cond_exceeds(1e4) == (true_cond > 1e4)
        assert r.cond_exceeds(10.0) == (true_cond > 10.0)
    assert [r.cond_bound for r in reports[:5]] == [1e4] * 5  # well conditioned: certified
    assert reports[5].cond_bound == math.inf and reports[6].cond_bound == math.inf
    batched = condition_numbers(fresh)
    assert np.array_equal(batched, np.array([float(r.cond) for r in reports]))
    assert condition_numbers([]).shape == (0,)
