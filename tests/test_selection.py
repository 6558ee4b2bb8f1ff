"""keyposes.salient_poses against the naive DP (tests/naive.py) and brute force over subsets.

C_k and the chosen sets are pure max/min over entries of the same table, so given the same E
they must agree with the oracle exactly (bitwise), and the tie rule (smallest predecessor wins)
fixes the sets completely.
"""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import keyposes
import naive
from strategies import curves, interp_atol, position_curves, tables


def _table(curve, **kw):
    return keyposes.error_table(
        curve["positions"], curve["spheres"], weights=curve["weights"], **kw
    )


def assert_valid_set(frames, k, n, pins=()):
    assert isinstance(frames, np.ndarray)
    assert np.issubdtype(frames.dtype, np.integer)
    assert frames.shape == (k,)
    assert np.all(np.diff(frames) > 0), f"not sorted/unique: {frames}"
    assert frames[0] == 0 and frames[-1] == n - 1
    assert set(pins) <= set(frames.tolist())


def assert_matches_naive_dp(E, sel, k_max=None):
    n = E.shape[0]
    k_max = n if k_max is None else k_max
    C, sets = naive.salient_poses_dp(E, k_max)
    assert sel.n_frames == n
    assert sel.k_max == k_max
    np.testing.assert_array_equal(sel.ks, np.arange(2, k_max + 1))
    errors = np.asarray(sel.errors)
    assert errors.dtype == np.float64 and errors.shape == (k_max + 1,)
    assert np.all(np.isnan(errors[:2]))
    np.testing.assert_array_equal(errors[2:], C[2:])
    for k in range(2, k_max + 1):
        frames = sel.keyframes(k)
        assert_valid_set(frames, k, n)
        assert sel.error(k) == C[k]
        assert naive.set_cost(E, frames) == C[k]
        assert frames.tolist() == sets[k], f"k={k}: tie rule gives {sets[k]}, got {frames}"


# ----------------------------------------------------------------------------------------------
# against the naive DP, every k, exact sets
# ----------------------------------------------------------------------------------------------


@given(curves(max_spheres=1))
def test_dp_on_interp_tables_matches_naive(curve):
    E = _table(curve)
    assert_matches_naive_dp(E, keyposes.salient_poses(E))


@given(position_curves(), st.sampled_from([0.0, 1.0]))
def test_dp_on_line_tables_matches_naive(X, time_weight):
    E = keyposes.error_table(X, error="line", time_weight=time_weight)
    assert_matches_naive_dp(E, keyposes.salient_poses(E))


@given(tables())
def test_dp_on_synthetic_tables_matches_naive(E):
    # synthetic tables need not obey the inclusion bound: pruning must detect it
    assert_matches_naive_dp(E, keyposes.salient_poses(E))


@given(curves(max_n=40, max_spheres=1), st.integers(2, 40))
def test_k_max_truncates_and_agrees(curve, k_max):
    E = _table(curve)
    n = E.shape[0]
    k_max = min(k_max, n)
    sel = keyposes.salient_poses(E, k_max=k_max)
    assert_matches_naive_dp(E, sel, k_max)
    if k_max < n:
        with pytest.raises(ValueError, match="k"):
            sel.keyframes(k_max + 1)


def test_dp_against_naive_table_objectives(rng):
    # the implementation's C_k on its own table vs the naive DP on the naive table: the
    # tables differ only by rounding, so C_k agree to that tolerance (sets may differ by ties)
    X = np.cumsum(rng.normal(size=(35, 9)), axis=0) + 1e4
    sel = keyposes.salient_poses(keyposes.error_table(X))
    C, _ = naive.salient_poses_dp(naive.error_table(X))
    np.testing.assert_allclose(sel.errors[2:], C[2:], rtol=1e-9, atol=1e-8)


# ----------------------------------------------------------------------------------------------
# exact ties on integer-valued curves: the tie rule decides every set
# ----------------------------------------------------------------------------------------------


@st.composite
def integer_curves(draw):
    n = draw(st.integers(2, 30))
    d = draw(st.integers(1, 3))
    vals = draw(st.lists(st.integers(-2, 2), min_size=n * d, max_size=n * d))
    X = np.array(vals, dtype=np.int64).reshape(n, d)
    if draw(st.booleans()):
        X = np.cumsum(X, axis=0)
    if draw(st.booleans()):  # long constant runs: many intervals with error exactly 0
        X = np.repeat(X[: (n + 2) // 3], 3, axis=0)[:n]
    return X


@given(integer_curves(), st.sampled_from(["interp", "line"]))
def test_integer_curves_follow_tie_rule(X, error):
    E = keyposes.error_table(X, error=error)
    assert_matches_naive_dp(E, keyposes.salient_poses(E))


def test_tie_rule_on_constant_curve():
    # every set has cost 0; smallest predecessor wins gives {0, 1, ..., k-2, N-1}
    n = 9
    X = np.full((n, 2), 4)
    sel = keyposes.salient_poses(keyposes.error_table(X))
    for k in range(2, n + 1):
        assert sel.error(k) == 0.0
        assert sel.keyframes(k).tolist() == [*range(k - 1), n - 1]


def test_tie_rule_on_straight_line_integer_table():
    # a straight constant-speed line in exact integer arithmetic: E == 0 exactly when computed
    # well; whatever E is, the sets must be the naive DP's on that E
    n = 12
    X = np.column_stack([np.arange(n), 2 * np.arange(n), -3 * np.arange(n)])
    E = keyposes.error_table(X)
    np.testing.assert_allclose(E, 0.0, atol=1e-12)
    assert_matches_naive_dp(E, keyposes.salient_poses(E))


# ----------------------------------------------------------------------------------------------
# brute force over all subsets (N <= 10): the DP is optimal
# ----------------------------------------------------------------------------------------------


def _check_brute(E, sel):
    n = E.shape[0]
    B, best = naive.brute_force(E, return_sets=True)
    for k in range(2, n + 1):
        frames = sel.keyframes(k)
        assert_valid_set(frames, k, n)
        assert sel.error(k) == B[k], f"k={k}: C_k {sel.error(k)} != brute force {B[k]}"
        assert tuple(frames.tolist()) in best[k]


@given(curves(max_n=10, max_spheres=1))
def test_dp_equals_brute_force_on_curves(curve):
    E = _table(curve)
    _check_brute(E, keyposes.salient_poses(E))


@given(tables(max_n=10))
def test_dp_equals_brute_force_on_synthetic_tables(E):
    _check_brute(E, keyposes.salient_poses(E))


# ----------------------------------------------------------------------------------------------
# pruned vs unpruned
# ----------------------------------------------------------------------------------------------


def _same_selections(a, b, n):
    np.testing.assert_array_equal(a.errors, b.errors)
    for k in a.ks:
        np.testing.assert_array_equal(a.keyframes(k), b.keyframes(k))


@given(curves(max_spheres=1))
def test_pruned_equals_unpruned_interp(curve):
    E = _table(curve)
    n = E.shape[0]
    _same_selections(keyposes.salient_poses(E), keyposes.salient_poses(E, prune=False), n)


@given(st.one_of(tables(), position_curves().map(lambda X: keyposes.error_table(X, error="line"))))
def test_pruned_equals_unpruned_where_bound_fails(E):
    n = E.shape[0]
    _same_selections(keyposes.salient_poses(E), keyposes.salient_poses(E, prune=False), n)


def test_pruned_equals_unpruned_larger(rng):
    # smooth curve at N = 300 where pruning actually cuts most of the scan
    n = 300
    t = np.linspace(0, 6 * np.pi, n)[:, None]
    X = np.hstack([np.sin(t * a) * b for a, b in [(1.0, 3.0), (0.5, 2.0), (2.3, 0.5)]])
    X += 0.01 * rng.normal(size=X.shape)
    E = keyposes.error_table(X)
    pruned = keyposes.salient_poses(E)
    full = keyposes.salient_poses(E, prune=False)
    _same_selections(pruned, full, n)


# ----------------------------------------------------------------------------------------------
# metamorphic: time reversal keeps every C_k
# ----------------------------------------------------------------------------------------------


@given(st.one_of(tables(), curves(max_spheres=1).map(_table)))
def test_time_reversed_table_keeps_every_ck(E):
    R = E[::-1, ::-1].T.copy()  # R[i, j] = E[N-1-j, N-1-i]
    a, b = keyposes.salient_poses(E), keyposes.salient_poses(R)
    np.testing.assert_array_equal(a.errors, b.errors)


@given(curves(max_n=30, max_spheres=1))
def test_time_reversed_curve_keeps_every_ck(curve):
    rev = {
        "positions": None if curve["positions"] is None else curve["positions"][::-1],
        "spheres": None if curve["spheres"] is None else [u[::-1] for u in curve["spheres"]],
        "weights": curve["weights"],
    }
    E, F = _table(curve), _table(rev)
    a, b = keyposes.salient_poses(E), keyposes.salient_poses(F)
    # each C_k is an entry of its table; the tables agree to the table tolerance
    np.testing.assert_allclose(a.errors[2:], b.errors[2:], rtol=1e-9, atol=4 * interp_atol(curve))


def test_ck_extremes(rng):
    X = np.cumsum(rng.normal(size=(20, 3)), axis=0)
    E = keyposes.error_table(X)
    sel = keyposes.salient_poses(E)
    assert sel.error(2) == E[0, 19]
    assert sel.error(20) == 0.0
    assert sel.keyframes(2).tolist() == [0, 19]
    assert sel.keyframes(20).tolist() == list(range(20))


def test_integer_table_is_accepted():
    E = np.triu(np.arange(36).reshape(6, 6), 2)
    sel = keyposes.salient_poses(E)
    assert_matches_naive_dp(E.astype(np.float64), sel)


# ----------------------------------------------------------------------------------------------
# fixed keyframes
# ----------------------------------------------------------------------------------------------


def _check_fixed(E, pins, k_max=None):
    n = E.shape[0]
    k_max = n if k_max is None else k_max
    sel = keyposes.salient_poses(E, fixed=pins, k_max=k_max)
    B = naive.brute_force(E, fixed=pins) if n <= 10 else None
    C, _ = naive.salient_poses_dp(E, k_max, fixed=pins)
    need = len({0, n - 1, *pins})
    np.testing.assert_array_equal(sel.ks, np.arange(max(2, need), k_max + 1))
    errors = np.asarray(sel.errors)
    assert errors.shape == (k_max + 1,)
    assert np.all(np.isnan(errors[: max(2, need)]))
    for k in sel.ks:
        k = int(k)
        frames = sel.keyframes(k)
        assert_valid_set(frames, k, n, pins)
        assert sel.error(k) == errors[k] == C[k]
        if B is not None:
            assert sel.error(k) == B[k], f"k={k}, pins={pins}: {sel.error(k)} != {B[k]}"
        assert naive.set_cost(E, frames) == C[k]
    for k in range(2, max(2, need)):
        with pytest.raises(ValueError):
            sel.keyframes(k)
    # pins can only make things worse
    free, _ = naive.salient_poses_dp(E, k_max)
    assert np.all(errors[max(2, need) :] >= free[max(2, need) :])
    # mirrored pins on the time-reversed table give the same C_k
    R = E[::-1, ::-1].T.copy()
    mirrored = keyposes.salient_poses(R, fixed=[n - 1 - p for p in pins], k_max=k_max)
    np.testing.assert_array_equal(mirrored.errors, errors)
    # pruning does not change the pinned result either
    unpruned = keyposes.salient_poses(E, fixed=pins, k_max=k_max, prune=False)
    np.testing.assert_array_equal(unpruned.errors, errors)
    for k in sel.ks:
        np.testing.assert_array_equal(unpruned.keyframes(int(k)), sel.keyframes(int(k)))


@given(st.one_of(tables(max_n=10), curves(max_n=10, max_spheres=1).map(_table)), st.data())
def test_fixed_keyframes_equal_brute_force(E, data):
    n = E.shape[0]
    pins = data.draw(st.lists(st.integers(1, max(1, n - 2)), max_size=3, unique=True)) if n > 2 \
        else []
    _check_fixed(E, sorted(pins))


@given(st.one_of(tables(max_n=40), curves(max_n=40, max_spheres=1).map(_table)), st.data())
def test_fixed_keyframes_equal_constrained_naive_dp(E, data):
    n = E.shape[0]
    pins = data.draw(st.lists(st.integers(1, max(1, n - 2)), max_size=5, unique=True)) if n > 2 \
        else []
    _check_fixed(E, pins)  # unsorted on purpose


def test_fixed_keyframes_with_k_max(rng):
    X = np.cumsum(rng.normal(size=(30, 4)), axis=0)
    E = keyposes.error_table(X)
    _check_fixed(E, [7, 20], k_max=12)


def test_fixed_beats_or_matches_greedy_allocation():
    # three segments with very different difficulty: optimal allocation puts the extra
    # keyframes where they pay; any allocation must reach the brute-force optimum
    rng = np.random.default_rng(5)
    X = np.concatenate([np.zeros((4, 1)), rng.normal(size=(5, 1)) * 10, np.zeros((1, 1))])
    E = keyposes.error_table(X)
    _check_fixed(E, [3, 6])


def test_pinning_the_ends_changes_nothing(rng):
    X = np.cumsum(rng.normal(size=(15, 3)), axis=0)
    E = keyposes.error_table(X)
    a = keyposes.salient_poses(E)
    b = keyposes.salient_poses(E, fixed=[0, 14])
    np.testing.assert_array_equal(a.errors, b.errors)


def test_fixed_as_numpy_array(rng):
    X = np.cumsum(rng.normal(size=(15, 3)), axis=0)
    E = keyposes.error_table(X)
    a = keyposes.salient_poses(E, fixed=np.array([4, 9]))
    b = keyposes.salient_poses(E, fixed=[4, 9])
    np.testing.assert_array_equal(a.errors, b.errors)
    assert set(np.asarray(a.fixed).tolist()) >= {4, 9}


# ----------------------------------------------------------------------------------------------
# tie rule where pruning is valid: tables that obey the inclusion bound, with many exact ties
# ----------------------------------------------------------------------------------------------


@st.composite
def bounded_tables(draw):
    """E[i][j] = c(j - i) * max(v[i+1:j]) with integer v >= 0 and c = factor for short
    intervals, 1 otherwise. With factor <= 2, E[a][b] <= 2 E[i][j] for i <= a < b <= j (equality
    reachable at 2) and ties everywhere: a pruned DP may use the bound and must still follow the
    tie rule. Factors just above 2 break the bound by a hair, larger ones grossly."""
    n = draw(st.integers(2, 40))
    v = np.array(draw(st.lists(st.integers(0, 3), min_size=n, max_size=n)), dtype=np.float64)
    short = draw(st.integers(2, 5))
    factor = draw(st.sampled_from([1.0, 2.0, 2.0, 2.0 * (1 + 2.0**-45), 2.5, 4.0]))
    E = np.zeros((n, n))
    for i in range(n):
        for j in range(i + 2, n):
            E[i, j] = v[i + 1 : j].max() * (factor if j - i <= short else 1.0)
    return E


@given(bounded_tables())
def test_tie_rule_kept_under_pruning(E):
    assert_matches_naive_dp(E, keyposes.salient_poses(E))
    assert_matches_naive_dp(E, keyposes.salient_poses(E, prune=False))


def test_larger_smooth_curve_matches_naive_dp_for_small_k(rng):
    # N = 300: pruning cuts most of the scan here; compare every k <= 25 with the naive DP
    n = 300
    t = np.linspace(0, 5 * np.pi, n)[:, None]
    X = np.hstack([np.sin(t), np.cos(1.3 * t), 0.2 * t]) + 1e-3 * rng.normal(size=(n, 3))
    E = keyposes.error_table(X)
    C, sets = naive.salient_poses_dp(E, 25)
    for sel in (keyposes.salient_poses(E, k_max=25), keyposes.salient_poses(E)):
        np.testing.assert_array_equal(sel.errors[2:26], C[2:])
        for k in range(2, 26):
            assert_valid_set(sel.keyframes(k), k, n)
            assert sel.keyframes(k).tolist() == sets[k]


def test_larger_integer_curve_with_ties_matches_naive_dp(rng):
    # long constant runs and integer steps: many exactly-zero and tied errors at N = 200
    steps = rng.integers(-1, 2, size=(40, 2))
    X = np.repeat(np.cumsum(steps, axis=0), 5, axis=0)
    E = keyposes.error_table(X)
    C, sets = naive.salient_poses_dp(E, 30)
    sel = keyposes.salient_poses(E)
    np.testing.assert_array_equal(sel.errors[2:31], C[2:])
    for k in range(2, 31):
        assert sel.keyframes(k).tolist() == sets[k]


def test_only_the_strict_upper_triangle_is_read(rng):
    E = np.triu(rng.random((12, 12)), 2)
    G = E + np.tril(rng.random((12, 12)) * 100.0)  # garbage on and below the diagonal
    a, b = keyposes.salient_poses(E), keyposes.salient_poses(G)
    np.testing.assert_array_equal(a.errors, b.errors)
    for k in a.ks:
        np.testing.assert_array_equal(a.keyframes(k), b.keyframes(k))


def test_float32_table_is_accepted_and_ties_kept(rng):
    X = rng.integers(-2, 3, size=(25, 2))
    E32 = keyposes.error_table(X).astype(np.float32)
    assert_matches_naive_dp(E32.astype(np.float64), keyposes.salient_poses(E32))


def test_every_frame_pinned(rng):
    E = np.triu(rng.random((6, 6)), 2)
    sel = keyposes.salient_poses(E, fixed=[4, 1, 3, 2])
    np.testing.assert_array_equal(sel.ks, [6])
    assert sel.keyframes(6).tolist() == list(range(6))
    assert sel.error(6) == 0.0
    diag = keyposes.saliency_diagram(sel, sigma=0.0)
    np.testing.assert_allclose(diag.raw, np.full(6, 1 / 6), rtol=1e-14)


def _sine_table(n=50):
    t = np.linspace(0, 4 * np.pi, n)
    return keyposes.error_table(np.column_stack([t, np.sin(t), 0.3 * np.cos(3 * t)]))


@pytest.mark.parametrize(("i", "j", "value"), [(0, 49, -5.0), (10, 12, -1e-300), (0, 1, -2.0),
                                               (20, 49, -np.inf)])
def test_negative_entries_above_the_diagonal_are_refused(i, j, value):
    # error tables are distances: a negative entry would silently win every minimax
    E = _sine_table()
    E[i, j] = value
    E[30, 40] = -7.0  # a later offender: the first in row-major order is named
    what = "finite" if np.isinf(value) else "non-negative"
    with pytest.raises(ValueError, match=rf"E must be {what} above the diagonal.*E\[{i}, {j}\]"):
        keyposes.salient_poses(E)


def test_negative_entries_on_or_below_the_diagonal_are_ignored():
    E = _sine_table()
    F = E.copy()
    F[np.tril_indices(50)] = -3.0
    F[5, 2] = np.nan
    np.testing.assert_array_equal(keyposes.salient_poses(F).errors,
                                  keyposes.salient_poses(E).errors)
    G = E.copy()
    G[0, -1] = -0.0  # a negative zero is a zero
    assert keyposes.salient_poses(G).error(2) == 0.0


def test_k_out_of_range_hints_only_what_helps():
    E = _sine_table()
    pins = list(range(0, 50, 3))  # 17 pins; with the last frame 18 keyframes
    sel = keyposes.salient_poses(E, fixed=pins)
    with pytest.raises(ValueError, match=r"between 18 and 50 with 17 pinned frames, got 2; "
                       r"the 17 pinned frames and both ends are 18 keyframes$"):
        sel.keyframes(2)
    sel = keyposes.salient_poses(E, k_max=10)
    with pytest.raises(ValueError, match=r"between 2 and 10, got 11; pass a larger k_max "
                       r"\(now 10\) for larger k$"):
        sel.error(11)
    with pytest.raises(ValueError, match=r"between 2 and 10, got 1$"):
        sel.keyframes(1)
    sel = keyposes.salient_poses(E)
    with pytest.raises(ValueError, match=r"got 51; a take of 50 frames has at most 50$"):
        sel.keyframes(51)
    for s in (sel, keyposes.salient_poses(E, k_max=10)):
        with pytest.raises(ValueError) as info:
            s.keyframes(0)
        assert "salient_poses()" not in str(info.value)  # long-take results share the check


# --- k_for: the fewest keyframes within a tolerance ------------------------------------------


def _k_for_naive(errors, tol):
    for k, c in enumerate(errors):
        if np.isfinite(c) and c <= tol:
            return k
    return None


@given(tables(), st.floats(0, 10, allow_nan=False))
def test_k_for_is_the_first_k_within_the_tolerance(E, tol):
    sel = keyposes.salient_poses(E)
    expected = _k_for_naive(sel.errors, tol)
    if expected is None:  # a synthetic table need not have E[i, i + 1] = 0, so C_N = 0
        with pytest.raises(ValueError, match="is below every computed C_k"):
            sel.k_for(tol)
        return
    k = sel.k_for(tol)
    assert k == expected
    assert sel.error(k) <= tol
    assert all(not sel.errors[m] <= tol for m in range(2, k))


def test_k_for_exact_values_and_non_monotone_errors(rng):
    t = np.linspace(0, 2 * np.pi, 50)
    sel = keyposes.salient_poses(keyposes.error_table(np.column_stack([t, np.sin(t)])))
    assert sel.error(3) > sel.error(2)  # the case a bisection would get wrong
    assert sel.k_for(sel.error(2)) == 2
    for k in sel.ks:  # a tolerance equal to C_k gives k or an earlier k with C <= C_k
        assert sel.k_for(sel.error(k)) == _k_for_naive(sel.errors, sel.error(k)) <= k
    assert sel.k_for(0) == 50 and sel.k_for(np.float32(0.5)) == sel.k_for(0.5)
    assert sel.k_for(np.array(1e9)) == 2


def test_k_for_with_pins_starts_at_the_pinned_count(rng):
    X = rng.standard_normal((20, 3))
    sel = keyposes.salient_poses(keyposes.error_table(X), fixed=[5, 9])
    assert sel.k_for(1e9) == 4


@pytest.mark.parametrize("bad", [-1e-12, -1, float("nan"), float("inf"), -float("inf")])
def test_k_for_refuses_negative_and_non_finite_tolerances(bad):
    sel = keyposes.salient_poses(keyposes.error_table(np.arange(10.0)[:, None] ** 2))
    with pytest.raises(ValueError, match="max_error must be a finite number >= 0"):
        sel.k_for(bad)


@pytest.mark.parametrize("bad", ["0.1", None, True, [0.1]])
def test_k_for_refuses_non_numbers(bad):
    sel = keyposes.salient_poses(keyposes.error_table(np.arange(10.0)[:, None] ** 2))
    with pytest.raises(TypeError, match="max_error must be a real number"):
        sel.k_for(bad)


def test_k_for_out_of_reach_of_k_max_says_what_to_do(rng):
    X = rng.standard_normal((30, 2))
    sel = keyposes.salient_poses(keyposes.error_table(X), k_max=5)
    with pytest.raises(ValueError, match=r"below every computed C_k \(k = 2\.\.5\).*"
                                         r"pass a larger k_max \(up to 30\)"):
        sel.k_for(0.0)
    full = keyposes.salient_poses(keyposes.error_table(X))
    assert full.k_for(0.0) <= 30


def _fw_selections():
    t = np.linspace(0, 4 * np.pi, 60)
    X = np.column_stack([t, np.sin(t), 0.3 * np.cos(3 * t)])
    plain = keyposes.salient_poses(keyposes.error_table(X))
    pinned = keyposes.salient_poses(keyposes.error_table(X), fixed=[10], k_max=8)
    banded = keyposes.banded(X, band=10)
    return plain, pinned, banded


# The k without a result: 1 (below every set), 61 (above N = 60), one far past the DP's
# arrays (100_000 read outside them: a segmentation fault before the check), 0 and -5
# (inf and negative weights), and 9 past k_max of the pinned run.
@pytest.mark.parametrize("bad", [[1], [61], [0], [-5], [3, 100_000], range(2, 10**12)])
def test_frame_weights_refuses_k_without_a_result(bad):
    for sel in _fw_selections():
        with pytest.raises(ValueError, match=r"ks holds k=-?\d+, which has no result"):
            sel.frame_weights(bad)
    with pytest.raises(ValueError, match="ks holds k=9, which has no result"):
        _fw_selections()[1].frame_weights([3, 9])


@pytest.mark.parametrize("bad", [[2.7], ["3"], [True], 4, "34"])
def test_frame_weights_refuses_non_integer_ks(bad):
    with pytest.raises(TypeError, match="ks must be"):
        _fw_selections()[0].frame_weights(bad)


def test_frame_weights_accepts_any_integer_sequence_of_computed_k():
    plain, pinned, banded = _fw_selections()
    ref = plain.frame_weights(np.array([2, 3, 5]))
    for ks in ([2, 3, 5], (5, 3, 2), np.array([2, 3, 5], np.int32), [np.int64(2), 3, 5]):
        np.testing.assert_array_equal(plain.frame_weights(ks), ref)
    assert plain.frame_weights(range(5, 1, -1)).sum() == pytest.approx(4.0)
    assert plain.frame_weights([3, 3]).sum() == pytest.approx(2.0)  # repeats count twice
    assert plain.frame_weights([]).sum() == 0.0
    assert pinned.frame_weights(pinned.ks).sum() == pytest.approx(pinned.ks.size)
    assert banded.frame_weights(banded.ks[:3]).sum() == pytest.approx(3.0, abs=1e-9)
