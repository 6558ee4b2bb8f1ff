"""The table-free exact DP: bitwise the table path's result for every option of the exact method.

"Bitwise" here: C_k for every k and the back-pointers of every state (m, j) equal to
``salient_poses(error_table(...))``'s, and so every set the tie rule picks.
"""

import contextlib

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import keyposes
from keyposes._lazy import lazy_salient_poses
from keyposes._prepared import prepare
from strategies import curves, position_curves


def _assert_same(curve, k_max=None, fixed=(), **kw):
    positions = curve.get("positions")
    spheres = curve.get("spheres")
    weights = curve.get("weights")
    E = keyposes.error_table(positions, spheres, weights=weights, **kw)
    ref = keyposes.salient_poses(E, k_max=k_max, fixed=fixed)
    sel = lazy_salient_poses(prepare(positions, spheres, weights, **kw), k_max=k_max,
                             fixed=fixed)
    np.testing.assert_array_equal(sel.errors, ref.errors)
    assert len(sel._segments) == len(ref._segments)
    for a, b in zip(sel._segments, ref._segments, strict=True):
        assert (a.start, a.stop) == (b.start, b.stop)
        np.testing.assert_array_equal(a.errors, b.errors)
        assert a.offsets.dtype == b.offsets.dtype
        np.testing.assert_array_equal(a.offsets, b.offsets)  # every state, not only the sets
    for k in ref.ks:
        np.testing.assert_array_equal(sel.keyframes(k), ref.keyframes(k))
    return sel


def _pins(data, n):
    if n < 4 or not data.draw(st.booleans()):
        return ()
    return sorted(data.draw(st.sets(st.integers(1, n - 2), max_size=3)))


@given(curve=curves(max_n=30, max_spheres=0), data=st.data())
def test_positions_interp(curve, data):
    n = curve["positions"].shape[0]
    pins = _pins(data, n)
    need = len(pins) + 2
    k_max = data.draw(st.none() | st.integers(min(need, n), n))
    _assert_same(curve, k_max=k_max, fixed=pins)


@given(X=position_curves(max_n=30), time_weight=st.sampled_from([0.0, 0.0, 0.5, 3.0]),
       data=st.data())
def test_line_error(X, time_weight, data):
    pins = _pins(data, X.shape[0])
    _assert_same({"positions": X}, fixed=pins, error="line", time_weight=time_weight)


@given(curve=curves(max_n=20, max_spheres=2))
def test_spheres_and_weights(curve):
    _assert_same(curve)


@given(curve=curves(max_n=20, max_spheres=2, positions=False))
def test_spheres_only(curve):
    _assert_same(curve)


@given(X=position_curves(max_n=30, max_d=3), error=st.sampled_from(["interp", "line"]))
def test_integer_data_ties(X, error):
    # integer coordinates: many bitwise-equal entries, where only the tie rule decides
    _assert_same({"positions": np.round(X / max(1.0, np.abs(X).max()) * 3.0)}, error=error)


@pytest.mark.parametrize("error", ["interp", "line"])
def test_held_poses_and_repeats(rng, error):
    # held poses (exact repeats) give entries below the table's direct-recompute threshold
    base = rng.integers(-2, 3, size=(12, 3)).astype(float)
    X = np.repeat(base, rng.integers(1, 6, size=12), axis=0)
    _assert_same({"positions": X}, error=error)
    _assert_same({"positions": X + 1e-9 * rng.normal(size=X.shape)}, error=error)
    _assert_same({"positions": np.zeros((9, 2))}, error=error)


def test_zero_weight_gives_zero_table(rng):
    X = rng.normal(size=(15, 2))
    _assert_same({"positions": X, "weights": [0.0]})


@pytest.mark.parametrize(("n", "kind"), [(400, "walk"), (300, "integer"), (250, "spheres"),
                                         (400, "line")])
def test_larger_cases(rng, n, kind):
    X = np.cumsum(rng.normal(size=(n, 6)), axis=0)
    if kind == "integer":
        _assert_same({"positions": np.round(X)}, k_max=120, fixed=[n // 3])
    elif kind == "spheres":
        U = rng.normal(size=(n, 3)) * 0.05 + np.array([0.0, 0.0, 1.0])
        U = np.cumsum(U, axis=0)
        U /= np.linalg.norm(U, axis=1)[:, None]
        _assert_same({"positions": X, "spheres": [2.0 * U], "weights": [1.0, 3.0]})
    elif kind == "line":
        _assert_same({"positions": X}, error="line", time_weight=0.2)
    else:
        sel = _assert_same({"positions": X})
        # the point of it: a small share of the N^3 / 6 interval-frame triples
        assert sel.stats["triples"] < 0.5 * n**3 / 6


def test_tie_rule_smallest_predecessor():
    # a held pose: every entry is exactly 0, so every predecessor ties and the smallest
    # must win at every state
    sel = _assert_same({"positions": np.full((20, 2), 4.0)})
    for k in range(2, 21):
        np.testing.assert_array_equal(sel.keyframes(k), [*range(k - 1), 19])


def test_rough_curves_exercise_the_redo(rng, monkeypatch):
    # C_k is not monotone in k: on rough curves a later level's best reaches a candidate
    # dropped at an earlier level, and that level is redone over the dropped ones, by the full
    # kernel from the column where the kernel without the rare steps stopped (a run without
    # a redo calls only that one)
    import keyposes._kernels.lazy as kernels
    import keyposes._lazy as lazy

    calls = []
    monkeypatch.setattr(lazy, "lazy_dp", lambda mode, threads, full=False, **kw:
                        calls.append(full) or kernels.lazy_dp(mode, threads, full, **kw))
    redos = redos_two = 0
    for n in range(8, 60):  # (a redo is only needed where a dropped candidate can win,
        # ties by frame included: a few of these sizes on two threads)
        X = rng.normal(size=(n, 2)) * rng.choice([0.01, 1.0, 100.0], size=(n, 1))
        for error in ("interp", "line"):
            calls.clear()
            r = _assert_same({"positions": np.round(X)}, error=error).stats["redos"]
            assert calls == ([False, True] if r else [False])
            redos += r
        if n > 20:  # two threads: the other one waits while one hands over
            with _on_two_threads():
                redos_two += _assert_same({"positions": np.round(X)}).stats["redos"]
    assert redos > 0 and redos_two > 0


def test_needs_estimates_memory_and_time():
    from keyposes.methods.exact import needs

    b1, s1 = needs(10_000)
    assert 8e8 < b1 < 2e9  # the Gram matrix (8 N^2 bytes) and the DP values
    b2, s2 = needs(20_000)
    assert 3.9 < b2 / b1 < 4.1 and s2 > 4 * s1
    b3, s3 = needs(10_000, k_max=100, d=300)
    assert b3 < b1 and s3 < s1
    assert needs(10_000, d=300)[1] > s1  # the Gram product grows with d
    assert needs(3)[0] > 0
    with pytest.raises(ValueError, match="k_max"):
        needs(100, k_max=101)
    with pytest.raises(TypeError, match="n must be an integer"):
        needs(10.5)


def test_exact_refuses_what_does_not_fit(monkeypatch):
    from keyposes.methods import exact

    monkeypatch.setattr(exact, "available_memory", lambda: 1e6)
    with pytest.raises(ValueError, match=r"needs about .* GiB of memory .* is available"):
        keyposes.analyze(np.arange(2000.0), method="exact")


def test_progress_from_inside_the_kernel(rng):
    # the kernel reports its columns itself (atomic stores read by this thread); the result
    # is the same with or without a hook, and the last report is the whole work
    X = np.cumsum(rng.normal(size=(300, 4)), axis=0)
    seen = []
    sel = lazy_salient_poses(prepare(X), fixed=[100], progress=lambda d, t: seen.append((d, t)))
    ref = lazy_salient_poses(prepare(X), fixed=[100])
    np.testing.assert_array_equal(sel.errors, ref.errors)
    assert seen and seen[-1] == (seen[-1][1], 100 * 101 // 2 + 199 * 200 // 2)
    done = [d for d, _ in seen]
    assert done == sorted(done)


def test_progress_hook_that_raises_stops_the_kernel(rng):
    X = np.cumsum(rng.normal(size=(200, 3)), axis=0)

    def hook(done, total):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        lazy_salient_poses(prepare(X), progress=hook)
    _assert_same({"positions": X})  # nothing left behind


def test_progress_is_reported_at_the_end_when_the_kernel_beats_the_first_tick():
    from keyposes._lazy import run_polled

    cells = np.array([0, 7, 0], dtype=np.int64)

    def kernel(x):
        cells[0] = 7
        return x + 1

    seen = []
    assert run_polled(kernel, [(1,), (2,)], cells, lambda d, t: seen.append((d, t)),
                      tick=60.0) == [2, 3]
    assert seen == [(7, 7)]  # once, at the end (a hook that raises then stops the call)


@contextlib.contextmanager
def _on_two_threads():
    """Every segment on two threads (columns by parity), whatever the machine."""
    import keyposes._lazy as lazy

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(lazy, "PARALLEL_MIN", 2)
        mp.setattr(lazy, "MAX_THREADS", 2)
        mp.setattr(lazy, "machine_load", lambda: 0.0)
        mp.setattr(lazy, "n_threads", lambda: 2)
        yield


@pytest.fixture
def two_threads():
    with _on_two_threads():
        yield


@given(curve=curves(max_n=30, max_spheres=1), error=st.sampled_from(["interp", "line"]),
       data=st.data())
def test_two_threads_same_result(curve, error, data):
    # the pipeline's waits and the shared ring of DP values change nothing: bitwise the table's
    n = (curve["positions"] if curve["positions"] is not None else curve["spheres"][0]).shape[0]
    pins = _pins(data, n)
    kw = {"error": error} if curve["positions"] is not None and not curve["spheres"] else {}
    with _on_two_threads():
        _assert_same(curve, fixed=pins, **kw)


@pytest.mark.parametrize("kind", ["walk", "integer", "held"])
def test_two_threads_larger(two_threads, rng, kind):
    n = 700  # several blocks of the ring (RING = 64 columns) and of V's flushes
    X = np.cumsum(rng.normal(size=(n, 5)), axis=0)
    if kind == "integer":
        X = np.round(X / 4.0)
    elif kind == "held":
        X = np.repeat(np.round(X[: n // 5]), 5, axis=0)
    _assert_same({"positions": X}, k_max=300 if kind == "integer" else None)
    _assert_same({"positions": X}, fixed=[n // 2], error="line")


def test_two_threads_progress_and_stop(two_threads, rng):
    X = np.cumsum(rng.normal(size=(600, 3)), axis=0)
    seen = []
    sel = lazy_salient_poses(prepare(X), progress=lambda d, t: seen.append((d, t)))
    assert seen[-1] == (599 * 600 // 2, 599 * 600 // 2)
    assert [d for d, _ in seen] == sorted(d for d, _ in seen)
    ref = keyposes.salient_poses(keyposes.error_table(X))
    np.testing.assert_array_equal(sel.errors, ref.errors)

    def hook(done, total):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        lazy_salient_poses(prepare(X), progress=hook)


def test_threads_only_with_a_core_to_spare(monkeypatch):
    import keyposes._lazy as lazy

    monkeypatch.setattr(lazy, "n_threads", lambda: 2)
    monkeypatch.setattr(lazy.os, "cpu_count", lambda: 2)
    monkeypatch.setattr(lazy, "machine_load", lambda: 0.8)
    assert lazy.kernel_threads() == 2
    monkeypatch.setattr(lazy, "machine_load", lambda: 1.9)  # the other core busy
    assert lazy.kernel_threads() == 1
    monkeypatch.setattr(lazy, "n_threads", lambda: 1)  # NUMBA_NUM_THREADS=1
    monkeypatch.setattr(lazy, "machine_load", lambda: 0.0)
    assert lazy.kernel_threads() == 1


def test_busy_machine_runs_the_same_kernel_on_one_thread(monkeypatch):
    # on a busy machine the two-thread kernel runs as one call (nth = 1): the same compiled
    # variant (no second compilation), and the same result as the table path, pins included
    import keyposes._kernels.lazy as kernels
    import keyposes._lazy as lazy

    monkeypatch.setattr(lazy, "PARALLEL_MIN", 2)
    monkeypatch.setattr(lazy, "MAX_THREADS", 2)
    monkeypatch.setattr(lazy, "n_threads", lambda: 2)
    monkeypatch.setattr(lazy.os, "cpu_count", lambda: 2)
    monkeypatch.setattr(lazy, "machine_load", lambda: 5.0)
    built = []
    real = kernels.lazy_dp
    monkeypatch.setattr(lazy, "lazy_dp", lambda mode, threads, **kw: built.append(threads)
                        or real(mode, threads, **kw))
    X = np.random.default_rng(7).standard_normal((120, 3)).cumsum(axis=0)
    sel = _assert_same({"positions": X}, fixed=(40,))
    assert built == [2, 2]  # both segments: the kernel built for two threads
    assert sel.stats["waits"] == 0  # and no call waited for another
