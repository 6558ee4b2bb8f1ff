"""keyposes.analyze_many / salient_poses_many: every window as analyze / salient_poses give
it alone, the additive objective, ragged lists, skeleton windows, and bad input."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import keyposes
import naive

PARENTS = np.array([-1, 0, 1, 2, 1, 4])


def _walks(rng, b=6, n=25, d=4):
    return np.cumsum(rng.standard_normal((b, n, d)), axis=1)


def _skeleton_windows(rng, b=4, n=14, n_j=6):
    q = np.cumsum(0.2 * rng.standard_normal((b, n, n_j, 4)), axis=1) + [0, 0, 0, 1.0]
    q *= rng.choice([-1.0, 1.0], size=(b, n, n_j, 1))  # either sign, any length
    root = np.cumsum(rng.standard_normal((b, n, 3)), axis=1)
    off = rng.standard_normal((n_j, 3))
    return q, root, off


def _assert_like_one(res, b, sel, diag=None):
    """Window b of res against one window's Selections (and diagram)."""
    n = sel.n_frames
    assert res.lengths[b] == n
    np.testing.assert_allclose(res.errors[b, 2 : n + 1], sel.errors[2:], rtol=1e-12, atol=0)
    assert np.isnan(res.errors[b, :2]).all() and np.isnan(res.errors[b, n + 1 :]).all()
    for k in res.ks:
        got = res.keyframes(k)[b].tolist()
        assert got == (sel.keyframes(k).tolist() if k <= n else [-1] * k), (b, k)
    _assert_same_counts(res, b, sel, diag)


def _assert_same_counts(res, b, sel, diag):
    n = sel.n_frames
    counts = np.zeros(n, dtype=np.int64)
    for k in sel.ks:
        counts[sel.keyframes(k)] += 1
    np.testing.assert_array_equal(res.counts[b, :n], counts)
    if diag is not None:
        np.testing.assert_allclose(res.raw[b, :n], diag.raw, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(res.saliency[b, :n], diag.values, rtol=1e-9, atol=1e-15)


@pytest.mark.parametrize("objective", ["max", "sum"])
def test_positions_as_analyze_gives_them(rng, objective):
    X = _walks(rng)
    res = keyposes.analyze_many(X, ks=[2, 3, 7, 25], objective=objective)
    assert res.errors.shape == (6, 26) and res.counts.shape == (6, 25)
    for b in range(6):
        one = keyposes.analyze(X[b], objective=objective)
        _assert_like_one(res, b, one.selections, one.diagram)


def test_interval_mean_against_naive(rng):
    X = _walks(rng, b=3, n=12, d=3)
    res = keyposes.analyze_many(X, interval="mean", objective="sum", ks=[4])
    for b in range(3):
        E = naive.mean_error_table(X[b])
        C, sets = naive.salient_poses_dp(E, objective="sum")
        np.testing.assert_allclose(res.errors[b, 2:], C[2:], rtol=1e-10)
        assert res.keyframes(4)[b].tolist() == sets[4]
        one = keyposes.analyze(X[b], interval="mean", objective="sum")
        np.testing.assert_allclose(one.selections.errors[2:], C[2:], rtol=1e-10)


def test_ragged_list_and_padded_holds(rng):
    """Windows of different lengths; a window padded by repeating its last frame (a hold)
    is analysed as analyze analyses it."""
    X = _walks(rng, b=3, n=30, d=3)
    padded = np.concatenate([X[2, :18], np.repeat(X[2, 17:18], 12, axis=0)])
    windows = [X[0], X[1, :9], padded, X[1, :3]]
    res = keyposes.analyze_many(windows, ks=[3, 20])
    assert res.lengths.tolist() == [30, 9, 30, 3]
    for b in (0, 1):
        one = keyposes.analyze(windows[b])
        _assert_like_one(res, b, one.selections, one.diagram)
    # The hold: from k = 19 on every C_k is rounding (~1e-16); the sets there tie up to it,
    # so each chosen set is checked by its cost on the naive table, not frame for frame.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        one = keyposes.analyze(padded)
    E = naive.error_table(padded)
    C, _ = naive.salient_poses_dp(E)
    tol = 1e-12 * C[2]
    np.testing.assert_allclose(res.errors[2, 2:], one.selections.errors[2:], rtol=1e-12,
                               atol=tol)
    np.testing.assert_allclose(res.errors[2, 2:], C[2:], rtol=1e-10, atol=tol)
    for k in (3, 20):
        assert abs(naive.set_cost(E, res.keyframes(k)[2]) - C[k]) <= tol
    assert res.counts[2, :18].sum() > res.counts[2, 18:].sum()  # the hold adds little
    assert res.keyframes(3)[3].tolist() == [0, 1, 2]
    assert np.isnan(res.saliency[1, 9:]).all() and (res.counts[1, 9:] == 0).all()


def test_tables_bitwise_as_salient_poses(rng):
    E = np.triu(rng.integers(0, 3, (8, 10, 10)).astype(float), 2)  # exact ties
    for objective in ("max", "sum"):
        res = keyposes.salient_poses_many(E, objective=objective, ks=range(2, 11))
        for b in range(8):
            sel = keyposes.salient_poses(E[b], objective=objective)
            np.testing.assert_array_equal(res.errors[b, 2:], sel.errors[2:])
            for k in range(2, 11):
                assert res.keyframes(k)[b].tolist() == sel.keyframes(k).tolist()
    lists = keyposes.salient_poses_many([E[0], E[1, :6, :6]], ks=[3])
    assert lists.keyframes(3)[1].tolist() == keyposes.salient_poses(E[1, :6, :6]).keyframes(3)\
        .tolist()


def test_skeleton_windows_as_the_table_gives_them(rng):
    q, root, off = _skeleton_windows(rng)
    res = keyposes.analyze_many(q, error="skeleton", offsets=off, parents=PARENTS,
                                root_positions=root, ks=[4], objective="sum",
                                interval="mean", joints="sum")
    for b in range(4):
        E = naive.skeleton_error_table(q[b], root[b], off, PARENTS, interval="mean",
                                       joints="sum")
        C, sets = naive.salient_poses_dp(E, objective="sum")
        np.testing.assert_allclose(res.errors[b, 2:], C[2:], rtol=1e-10)
        assert res.keyframes(4)[b].tolist() == sets[4]
    ragged = keyposes.analyze_many([q[0], q[1, :7]], error="skeleton", offsets=off,
                                   parents=PARENTS, root_positions=[root[0], root[1, :7]])
    sel = keyposes.salient_poses(keyposes.skeleton_error_table(q[1, :7], root[1, :7], off,
                                                               PARENTS))
    np.testing.assert_allclose(ragged.errors[1, 2:8], sel.errors[2:], rtol=1e-12)


def _table_path(q, root, off, interval, joints, **kw):
    """salient_poses_many on the windows' whole skeleton tables (the table path)."""
    E = np.stack([keyposes.skeleton_error_table(q[b], root[b], off, PARENTS,
                                                interval=interval, joints=joints)
                  for b in range(q.shape[0])])
    return E, keyposes.salient_poses_many(E, objective="sum", **kw)


def _assert_same(a, b):
    """The same results; C_k to rounding (the two paths normalise the quaternions apart)."""
    np.testing.assert_allclose(a.errors, b.errors, rtol=1e-12, atol=1e-300)
    np.testing.assert_array_equal(a.counts, b.counts)
    for k in a.ks:
        np.testing.assert_array_equal(a.keyframes(k), b.keyframes(k), err_msg=str(k))


def _tie_windows(rng, b=3, n=24):
    """Identity rotations and a still root rebuild every pose exactly: an interval spanning
    no bump has error exactly 0, so most sets tie (window 0 has no bump at all)."""
    q, root, off = _skeleton_windows(rng, b=b, n=n)
    q[:] = [0, 0, 0, 1.0]
    root[:] = 0.0
    q[1, 9:12, 2] = [0, np.sin(0.4), 0, np.cos(0.4)]  # window 1: a bump at frames 9..11
    q[2, 5, 1] = [np.sin(0.3), 0, 0, np.cos(0.3)]  # window 2: frames 5 and 17
    q[2, 17, 3] = [0, 0, np.sin(0.2), np.cos(0.2)]
    return q, root, off


@pytest.mark.parametrize("joints", ["norm", "mean", "sum"])
@pytest.mark.parametrize("k_max", [None, 6])
@pytest.mark.parametrize("data", ["random", "ties"])
@pytest.mark.parametrize("additive", [True, False])
def test_lazy_skeleton_dp_bitwise_as_the_table(rng, joints, k_max, data, additive):
    """The lazy DP (_kernels/skeleton_dp.py, interval="max") gives C_k and back-pointers
    bitwise those of the DP (additive or minimax) on the whole skeleton table, evaluating
    fewer frames."""
    from keyposes._kernels.dp import minimax_dp
    from keyposes._kernels.skeleton import FRAME_MAX, scratch, skeleton_table
    from keyposes._kernels.skeleton_dp import lazy_dp
    from keyposes.skeleton import JOINTS

    q, root, off = (_skeleton_windows(rng, b=3, n=40) if data == "random"
                    else _tie_windows(rng, n=40))
    for b in range(q.shape[0]):
        lq = q[b] / np.linalg.norm(q[b], axis=-1, keepdims=True)
        n = lq.shape[0]
        k = n if k_max is None else k_max
        work = scratch(n, lq.shape[1])
        off1 = np.zeros((k + 1, n), dtype=np.uint16)
        C1, frames, _ = lazy_dp(lq, root[b], off, PARENTS, JOINTS[joints], FRAME_MAX, k,
                                off1, work, additive)
        E = np.zeros((n, n))
        skeleton_table(lq, root[b], off, PARENTS, JOINTS[joints], FRAME_MAX, E, work, True)
        off2 = np.zeros((k + 1, n), dtype=np.uint16)
        C2, _ = minimax_dp(E.reshape(-1), np.zeros(n, dtype=np.bool_), n, k, False, off2,
                           additive, n)
        np.testing.assert_array_equal(C1, C2)
        np.testing.assert_array_equal(off1, off2)
        if data == "random" and additive:  # (minimax: most entries can matter)
            assert frames < sum((g - 1) * (n - g) for g in range(2, n))  # some skipped


@pytest.mark.parametrize("joints", ["norm", "sum"])
def test_skeleton_sum_max_as_the_table_path(rng, joints):
    """analyze_many(objective="sum", interval="max") on skeleton windows (the lazy DP) gives
    the table path's and the brute force's results."""
    q, root, off = _skeleton_windows(rng, b=5, n=31)
    kw = dict(ks=[3, 6])
    res = keyposes.analyze_many(q, error="skeleton", offsets=off, parents=PARENTS,
                                root_positions=root, objective="sum", interval="max",
                                joints=joints, **kw)
    E, ref = _table_path(q, root, off, "max", joints, **kw)
    _assert_same(res, ref)
    C, sets = naive.salient_poses_dp(E[2], objective="sum")
    np.testing.assert_allclose(res.errors[2, 2:], C[2:], rtol=1e-12)
    assert res.keyframes(6)[2].tolist() == sets[6]


def test_skeleton_sum_max_keeps_exact_ties(rng):
    """On exact ties the smallest predecessor wins, as in the table path and the brute
    force."""
    q, root, off = _tie_windows(rng)
    res = keyposes.analyze_many(q, error="skeleton", offsets=off, parents=PARENTS,
                                root_positions=root, objective="sum", interval="max",
                                ks=[4, 8])
    E, ref = _table_path(q, root, off, "max", "norm", ks=[4, 8])
    assert (E[0] == 0).all() and (E[1] == 0).sum() > 100
    _assert_same(res, ref)
    assert res.keyframes(4)[0].tolist() == [0, 1, 2, 23]  # all tie: smallest predecessors
    for b in (1, 2):
        C, sets = naive.salient_poses_dp(E[b], objective="sum")
        assert res.keyframes(8)[b].tolist() == sets[8]
        assert res.keyframes(4)[b].tolist() == sets[4]


def test_counts_over_a_k_range(rng):
    """long-mib's scores: counts over k = 3..T (one to T - 2 inner keys) divided by T - 2."""
    X = _walks(rng, b=2, n=15)
    res = keyposes.analyze_many(X, k_range=range(3, 16), objective="sum")
    sel = keyposes.analyze(X[1], objective="sum").selections
    counts = np.zeros(15, dtype=np.int64)
    for k in range(3, 16):
        counts[sel.keyframes(k)] += 1
    np.testing.assert_array_equal(res.counts[1], counts)
    assert res.counts[1, 0] == 13


class _Tensor:
    """Anything with __array__ (as a torch tensor has)."""

    def __init__(self, a):
        self._a = a

    def __array__(self, dtype=None, copy=None):
        return self._a if dtype is None else self._a.astype(dtype)


def test_array_likes(rng):
    X = _walks(rng, b=2).astype(np.float32)
    a = keyposes.analyze_many(_Tensor(X), ks=[3])
    b = keyposes.analyze_many(X.astype(np.float64), ks=[3])
    np.testing.assert_array_equal(a.errors, b.errors)


def test_nan_window_is_named_and_the_others_computed(rng):
    X = _walks(rng)
    clean = keyposes.analyze_many(X, ks=[3])
    X[4, 7, 1] = np.nan
    with pytest.warns(UserWarning, match=r"1 of 6 windows left out: window 4 holds NaN"):
        res = keyposes.analyze_many(X, ks=[3])
    assert list(res.failures) == [4] and "frame 7" in res.failures[4]
    assert np.isnan(res.errors[4]).all() and (res.keyframes(3)[4] == -1).all()
    keep = [0, 1, 2, 3, 5]
    np.testing.assert_array_equal(res.errors[keep], clean.errors[keep])
    np.testing.assert_array_equal(res.counts[keep], clean.counts[keep])


def test_bad_input(rng):
    X = _walks(rng)
    with pytest.raises(ValueError, match=r"windows\[1\] must be one window .*a stack of windows"):
        keyposes.analyze_many([X[0], X[1:3]])
    with pytest.raises(ValueError, match="same number of columns"):
        keyposes.analyze_many([X[0], X[1, :, :2]])
    with pytest.raises(ValueError, match="at least 3 frames.*window 1 has 2"):
        keyposes.analyze_many([X[0], X[1, :2]])
    with pytest.raises(ValueError, match="at least 3 frames"):
        keyposes.analyze_many(X[:, :2])
    with pytest.raises(ValueError, match=r"shape \(B, T, D\)"):
        keyposes.analyze_many(X[0])
    with pytest.raises(ValueError, match="objective must be one of"):
        keyposes.analyze_many(X, objective="mean")
    with pytest.raises(ValueError, match="was not kept"):
        keyposes.analyze_many(X, ks=[3]).keyframes(4)
    with pytest.raises(ValueError, match="ks must hold"):
        keyposes.analyze_many([X[0], X[1, :5]], ks=[26])
    with pytest.raises(TypeError, match="real numbers"):
        keyposes.analyze_many(X.astype(complex))
    with pytest.raises(ValueError, match="offsets is for error='skeleton'"):
        keyposes.analyze_many(X, offsets=np.zeros((6, 3)))
    with pytest.raises(ValueError, match="interval='mean' works on position parts"):
        keyposes.analyze(X[0], error="line", interval="mean")
    with pytest.raises(ValueError, match="resolves to method='segmented'"):
        keyposes.analyze(np.cumsum(rng.standard_normal((40, 2)), axis=0), method="segmented",
                         window=10, objective="sum")


def test_bad_skeleton_input(rng):
    q, root, off = _skeleton_windows(rng)
    kw = dict(error="skeleton", offsets=off, root_positions=root)
    q[2, 5, 3] = 0
    with pytest.raises(ValueError, match="window 2, frame 5, joint 3 has length 0"):
        keyposes.analyze_many(q, parents=PARENTS, **kw)
    q[2, 5, 3] = [0, 0, 0, 1]
    with pytest.raises(ValueError, match="joint 4's parent is 5, a later joint"):
        keyposes.analyze_many(q, parents=[-1, 0, 1, 2, 5, 4], **kw)
    with pytest.raises(ValueError, match="4 values per joint"):
        keyposes.analyze_many(q[..., :3], parents=PARENTS, **kw)
    q[1, 2, 0, 0] = np.inf
    with warnings.catch_warnings(record=True) as said:
        warnings.simplefilter("always")
        res = keyposes.analyze_many(q, parents=PARENTS, **kw)
    assert list(res.failures) == [1] and "window 1" in str(said[0].message)
    assert np.isfinite(res.errors[0, 2:]).all()
