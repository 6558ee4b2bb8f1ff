"""The refined method: every k on a long take, each C_k the true error of its set."""

import numpy as np
import pytest

import keyposes
import naive
from keyposes import _defaults, methods
from keyposes.methods import refined as refined_method
from keyposes.methods import refinement

N = 400


def smooth(n=N, d=9, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 60.0 * 2 * np.pi
    X = np.zeros((n, d))
    for h in (1, 2, 3):
        X += rng.normal(size=d) / h * np.sin(np.outer(t, rng.uniform(0.5, 1.5, d) * h)
                                             + rng.uniform(0, 2 * np.pi, d))
    return 10.0 * X


@pytest.fixture
def limits(monkeypatch):
    """A take of N = 400 frames is 'long': auto limit 150, subsample of 60, small k to 8."""
    monkeypatch.setattr(_defaults, "AUTO_EXACT_MAX", 150)
    monkeypatch.setattr(_defaults, "REFINE_FRAMES", 60)
    monkeypatch.setattr(_defaults, "REFINE_K", 8)


@pytest.fixture(scope="module")
def take():
    X = smooth()
    return X, keyposes.salient_poses(keyposes.error_table(X))


def _check_sets(sel, exact, X, ks, fixed=(), spheres=None):
    for k in ks:
        f = sel.keyframes(k)
        assert f.size == k and f[0] == 0 and f[-1] == X.shape[0] - 1
        assert np.all(np.diff(f) > 0) and np.isin(fixed, f).all()
        true = naive.curve_set_cost(X, f, spheres)
        assert sel.error(k) == pytest.approx(true, rel=1e-9, abs=1e-12)
        assert sel.error(k) >= exact.error(k) * (1 - 1e-9)
        assert sel.status(k) in ("approximate", "certified", "exact")
        if sel.status(k) != "approximate":
            assert sel.error(k) == pytest.approx(exact.error(k), rel=1e-9)


def test_auto_beyond_the_limit_gives_every_k(limits, take):
    X, exact = take
    res = keyposes.analyze(X, window=80)
    sel = res.selections
    assert res.method == "refined" == sel.method
    assert sel.ks.tolist() == list(range(2, N + 1))
    p = sel.parameters
    assert p["step"] == 7 and p["refined_k"][0] == 2 and p["window"] == 80
    assert p["segmented_k"][0] <= p["refined_k"][1] + 1  # no k is left out
    _check_sets(sel, exact, X, [*range(2, 13), 30, 100, 250, N - 1, N])
    assert {"refined", "segmented", "banded"} >= set(sel.source[2:])
    assert (sel.source[2:9] == "refined").all()
    assert res.status(3) == "approximate" and res.status(2) == "exact"  # the only 2-set
    if sel.certified.any():
        k = int(np.flatnonzero(sel.certified)[0])
        assert res.status(k) == "certified" and sel.source[k] == "banded"


def test_small_k_close_to_the_optimum(limits, take):
    X, exact = take
    sel = keyposes.analyze(X, k_max=8).selections
    r = sel.errors[2:9] / exact.errors[2:9]
    # a coarse subsample here (every 7th frame of a 60-frame cycle; 1.03 and 1.05
    # measured); at 10,000 frames and every 4th, median 1.000 and worst 1.01 (bench_smallk)
    assert np.median(r) <= 1.05 and r.max() <= 1.15, r


def test_small_k_max_runs_the_refinement_only(limits, take):
    X, exact = take
    sel = keyposes.analyze(X, k_max=5).selections
    assert sel.ks.tolist() == [2, 3, 4, 5]
    assert sel.parameters == {"step": 7, "refine_window": 7, "refined_k": [2, 5]}
    _check_sets(sel, exact, X, [2, 3, 4, 5])


def test_pins_are_kept(limits):
    X = smooth(seed=1)
    fixed = (97, 250)
    exact = keyposes.salient_poses(keyposes.error_table(X), fixed=fixed)
    sel = keyposes.analyze(X, fixed=fixed, window=80).selections
    assert sel.ks[0] == 4 and sel.ks[-1] == N
    _check_sets(sel, exact, X, [4, 5, 6, 9, 40, 300], fixed)
    assert sel.status(4) == "exact" and sel.status(5) != "exact"  # 4: ends and pins only
    with pytest.raises(ValueError, match="k must be between 4 and"):
        sel.keyframes(3)


def test_sphere_parts_nothing_certified(limits):
    X = smooth(n=240, d=3, seed=2)
    rng = np.random.default_rng(3)
    u = np.cumsum(rng.normal(scale=0.05, size=(240, 3)), axis=0) + [1.0, 0.0, 0.0]
    u *= 2.0 / np.linalg.norm(u, axis=1, keepdims=True)
    exact = keyposes.salient_poses(keyposes.error_table(X, [u]))
    sel = keyposes.analyze(X, [u], window=60, band=30, certify=True).selections
    assert sel.method == "refined" and not sel.certified.any()
    assert "banded" not in sel.parameters
    _check_sets(sel, exact, X, [2, 3, 5, 8, 20], spheres=[u])


def test_diagram_counts_every_set(limits, take):
    X, _ = take
    sel = keyposes.analyze(X, window=80, band=40, certify=True).selections
    ks = [k for k in range(2, 60) if sel.source[k] != "segmented"]  # its cuts are estimated
    assert len(ks) > 10
    ref = naive.saliency_raw({k: sel.keyframes(k).tolist() for k in ks}, ks, N) * len(ks)
    assert sel.frame_weights(ks) == pytest.approx(ref, abs=1e-12)
    assert keyposes.saliency_diagram(sel).raw.shape == (N,)


def test_short_take_runs_the_exact_method():
    X = smooth(n=120)
    with pytest.warns(UserWarning, match="running the exact method"):
        sel = keyposes.refined(X)
    exact = keyposes.salient_poses(keyposes.error_table(X))
    assert sel.method == "exact" and sel.status(3) == "exact"
    assert np.array_equal(sel.errors, exact.errors, equal_nan=True)


def test_resolve_and_cost():
    assert methods.resolve("auto", _defaults.AUTO_EXACT_MAX + 1) == "refined"
    assert methods.resolve("refined", 10) == "refined"
    assert methods.cost("refined", 100_000) < methods.cost("exact", 100_000)
    assert refined_method.subsample_step(30_000) == 11
    assert refined_method.subsample_step(3_001) == 2
    assert refined_method.subsample_step(3_000) == 1


@pytest.mark.parametrize("kw, exc, match", [
    ({"window": 2}, ValueError, "window"),
    ({"band": 1}, ValueError, "band"),
    ({"k_max": 1}, ValueError, "k_max"),
    ({"fixed": [500]}, ValueError, "fixed"),
    ({"threshold": 0}, ValueError, "threshold"),
    ({"refine_k": -1}, ValueError, "refine_k must be an integer >= 0, got -1"),
    ({"refine_k": 2.5}, TypeError, "refine_k must be an integer, got float"),
    ({"refine_k": True}, TypeError, "refine_k must be an integer"),
    ({"certify": "yes"}, TypeError, "certify must be True or False, got 'yes'"),
    ({"certify": 1}, TypeError, "certify must be True or False"),
])
def test_bad_parameters(limits, kw, exc, match):
    with pytest.raises(exc, match=match):
        keyposes.refined(smooth(), **kw)


def test_banded_part_shorter_than_k_max(limits, take, monkeypatch):
    import keyposes.methods.banded as banded_module

    monkeypatch.setattr(banded_module, "BANDED_K_MAX", 60)
    X, exact = take
    sel = keyposes.analyze(X, window=80, band=40, certify=True).selections
    assert sel.ks.tolist() == list(range(2, N + 1))
    cert = np.flatnonzero(sel.certified)
    top = 6 * (-(-(N - 1) // 40) + 1)  # the banded DP's k range: max(60, 6 k_min) = 66
    assert cert.size and cert[-1] <= top and sel.parameters["certified_k"][1] <= top
    _check_sets(sel, exact, X, [int(cert[0]), top, top + 1, N])


def test_cost_of_a_fractional_take():
    """The command line's --step auto asks for the cost of n / step frames."""
    assert methods.cost("exact", 1000 / 3) == methods.cost("exact", 334)
    assert methods.cost("refined", 40_000 / 3) > 0


def test_certify_off_by_default_labels_stay_true(limits, take):
    """Without certify (the default) nothing is "certified" and no banded part runs; with
    it, every "certified" k is the exact optimum (C_k and the set's true error)."""
    X, exact = take
    off = keyposes.analyze(X, window=80).selections
    assert _defaults.REFINE_CERTIFY is False
    assert not off.certified.any() and "banded" not in off.parameters
    assert "banded" not in set(off.source) and "certified_k" not in off.parameters
    assert {off.status(k) for k in off.ks} <= {"exact", "approximate"}
    on = keyposes.analyze(X, window=80, band=40, certify=True).selections
    cert = np.flatnonzero(on.certified)
    assert cert.size and on.parameters["certified_k"] == [int(cert[0]), int(cert[-1])]
    _check_sets(on, exact, X, cert[:: max(1, cert.size // 12)].tolist())
    for k in cert:
        assert on.status(k) == "certified" and on.source[k] == "banded"
        assert on.error(k) == pytest.approx(exact.error(k), rel=1e-9)
    # the banded part can only lower C_k, never raise it
    assert np.all(on.errors[2:] <= off.errors[2:] * (1 + 1e-12))


def _subsample_sets(X, pins=()):
    from keyposes._prepared import prepare
    from keyposes.methods import exact as exact_method

    parts = prepare(X)
    step = refined_method.subsample_step(X.shape[0])
    idx, sub, sub_pins = refined_method._subsample(parts, np.asarray(pins, dtype=np.int64),
                                                   step)
    return idx, exact_method.run(sub, fixed=sub_pins).selections


def test_refine_k_refines_only_up_to_it(limits, take):
    X, exact = take
    idx, sub = _subsample_sets(X)
    full = keyposes.analyze(X, window=40).selections  # segmented from k >= 12
    some = keyposes.analyze(X, window=40, refine_k=4).selections
    none = keyposes.analyze(X, window=40, refine_k=0).selections
    top = full.parameters["subsample_k"][1]  # the segmented variant's smallest k
    assert top == full.parameters["segmented_k"][0] >= 12
    assert full.parameters["refined_k"] == [2, 8] and full.parameters["subsample_k"][0] == 9
    assert some.parameters["refined_k"] == [2, 4]
    assert some.parameters["subsample_k"] == [5, top]
    assert "refined_k" not in none.parameters and none.parameters["subsample_k"] == [2, top]
    for k in range(2, top + 1):
        plain = idx[sub.keyframes(k)]
        for sel, refined in ((full, k <= 8), (some, k <= 4), (none, False)):
            if sel.source[k] != "refined":
                continue  # the segmented variant's set was better
            if refined:  # refined at full resolution: never worse than the subsample's set
                assert sel.error(k) <= naive.curve_set_cost(X, plain) * (1 + 1e-9)
            else:
                assert sel.keyframes(k).tolist() == plain.tolist()
    for sel in (some, none):
        _check_sets(sel, exact, X, [2, 3, 5, 8, 20, N])
    assert np.all(full.errors[2:5] == some.errors[2:5])  # the same refinement for k <= 4


def test_refine_k_large_refines_every_subsample_k(limits, take):
    X, exact = take
    sel = keyposes.analyze(X, window=40, refine_k=N).selections
    top = sel.parameters["refined_k"][1]
    assert top > 8 and "subsample_k" not in sel.parameters
    _check_sets(sel, exact, X, [2, 9, top])


def test_progress_covers_every_part(limits, take):
    X, _ = take
    calls = []
    keyposes.analyze(X, window=80, band=40, certify=True,
                     progress=lambda done, total: calls.append((done, total)))
    done = [d for d, _ in calls]
    total = {t for _, t in calls}
    assert len(total) == 1 and calls[0][0] == 0 and done[-1] == total.pop()
    assert done == sorted(done) and len(set(done)) > 10  # the parts report as they go
    # the segmented variant's windows report before the refinement's k: its share comes first
    seg = keyposes.segmented(X, window=80)
    assert len(seg.cuts) > 3


def test_refined_k_max_below_the_segmented_range_skips_it(limits, take, monkeypatch):
    """A k_max the segmented variant cannot reach (fewer than its windows' count + 2) runs
    no segmented part."""
    from keyposes.methods import segmented as segmented_module

    def never(*args, **kwargs):
        raise AssertionError("the segmented variant ran")

    X, exact = take
    monkeypatch.setattr(segmented_module, "run", never)
    sel = keyposes.analyze(X, window=40, k_max=9).selections  # 11 windows at least
    assert sel.ks.tolist() == list(range(2, 10)) and "segmented_k" not in sel.parameters
    assert sel.parameters["refined_k"] == [2, 8] and sel.parameters["subsample_k"] == [9, 9]
    _check_sets(sel, exact, X, [2, 9])


def test_window_chain_is_the_best_chain_in_its_windows():
    """The refinement's kernel against every chain of the windows (brute force): its value
    is the smallest largest error, and its chain has that value."""
    import itertools

    from keyposes._kernels.refine import chain_sq, window_chain
    from keyposes._prepared import prepare

    rng = np.random.default_rng(5)
    for trial in range(6):
        X = smooth(n=90, d=4, seed=trial) + rng.normal(scale=0.3, size=(90, 4))
        parts = prepare(X)
        ctr = np.array([0, 20, 41, 66, 89], dtype=np.int64)
        stride, J = (1, 2) if trial % 2 else (2, 2)
        lo = ctr - stride * J
        hi = ctr + stride * J
        lo[[0, -1]] = ctr[[0, -1]]
        hi[[0, -1]] = ctr[[0, -1]]
        XT = refinement.transposed(parts) if trial < 4 else np.empty((0, 0))
        out = np.empty_like(ctr)
        v = window_chain(parts.X, XT, 1, parts.wp, parts.P, parts.wr, parts.line, lo, hi,
                         ctr, stride, J, np.inf, out)
        offsets = [range(-J, J + 1)] * 3
        best = min(naive.curve_set_cost(X, [0, *(ctr[1:4] + stride * np.array(q)), 89])
                   for q in itertools.product(*offsets))
        got = float(parts.unscale(np.sqrt(np.array([v])))[0])
        assert got == pytest.approx(best, rel=1e-9)
        assert naive.curve_set_cost(X, out) == pytest.approx(best, rel=1e-9)
        sq = chain_sq(parts.X, XT, 1, parts.wp, parts.P, parts.wr, parts.line, out, np.inf)
        assert sq == pytest.approx(v, rel=1e-12)


@pytest.mark.parametrize(("seed", "bump", "spike"),
                         [(0, 0.0, 0.0), (1, 0.5, 0.0), (2, 1.0, 0.0), (3, 2.0, 0.0),
                          (4, 40.0, 0.0), (5, 1.0, 1.0), (6, 2.0, 3.0), (7, 3.0, 2.0)])
def test_window_chain_free_predecessors_keep_the_windows_optimum(seed, bump, spike):
    """An error early in the chain as large as the later ones, or larger, makes later
    intervals provably smaller than the chain's value so far (the kernel then takes them
    without a scan), some only just (the bound's own slack decides); spikes one frame off
    the keyframes put window positions far from the outer chord (the bound's end terms).
    The value is still the windows' minimax optimum (a DP over the error table) and the
    scalar path's (no transposed positions: nothing is taken unscanned)."""
    from keyposes._kernels.refine import window_chain
    from keyposes._prepared import prepare

    rng = np.random.default_rng(seed)
    n = 260
    X = smooth(n=n, d=5, seed=seed) + rng.normal(scale=0.05, size=(n, 5))
    X[8:14] += bump * rng.normal(size=5)  # the first interval's error
    ctr = np.linspace(0, n - 1, 14).round().astype(np.int64)
    X[ctr[1:-1] + 1] += spike * rng.normal(size=(12, 5))
    E = keyposes.error_table(X)
    parts = prepare(X)
    stride, J = 1, 2
    lo, hi = refinement.windows(ctr, np.isin(np.arange(14), [0, 13]), stride * J)
    vals = []
    for XT in (refinement.transposed(parts), np.empty((0, 0))):
        out = np.empty_like(ctr)
        v = window_chain(parts.X, XT, 1, parts.wp, parts.P, parts.wr, parts.line, lo, hi,
                         ctr, stride, J, np.inf, out)
        vals.append(float(parts.unscale(np.sqrt(np.array([v])))[0]))
        assert naive.curve_set_cost(X, out) == pytest.approx(vals[-1], rel=1e-9)
    best = {int(ctr[0]): 0.0}  # the windowed DP on the table
    for i in range(1, ctr.size):
        best = {b: min(max(c, E[a, b]) for a, c in best.items())
                for b in range(int(lo[i]), int(hi[i]) + 1)}
    assert vals[0] == pytest.approx(best[int(ctr[-1])], rel=1e-9)
    assert vals[0] == pytest.approx(vals[1], rel=1e-12)


def test_band_without_certify_is_said_to_be_ignored(limits, take):
    X, _ = take
    with pytest.warns(UserWarning, match=r"band=40 is a setting of the refined method's "
                      r"certificate \(certify=True\); it is ignored"):
        sel = keyposes.analyze(X, window=80, band=40).selections
    assert "band" not in sel.parameters


def test_workers_hold_at_most_their_cores():
    """The refined method's pool: jobs compute in at most ``cores`` slots at once (the
    caller may hold one: the segmented variant's own core), a job that only waits takes
    none."""
    import threading

    lock = threading.Lock()
    state = {"now": 0, "most": 0}
    release = threading.Event()

    def job():
        with lock:
            state["now"] += 1
            state["most"] = max(state["most"], state["now"])
        release.wait(0.3)  # the others start meanwhile, if they may
        with lock:
            state["now"] -= 1

    with refined_method._Workers(2) as pool:
        with pool.slot:  # this thread computes: one slot left for the jobs
            jobs = [pool.submit(job) for _ in range(3)]
            waiter = pool.submit(lambda: [j.result() for j in jobs], slot=False)
            release.wait(0.5)
            assert state["most"] == 1
        release.set()
        waiter.result()
    assert state["most"] <= 2
