"""error="cubic": the table against tests/naive.py, its short intervals, its metamorphic
properties, the exact method (bitwise the DP on the table) and where the value function is
refused."""

import warnings

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import keyposes
import naive
from keyposes import values
from keyposes._kernels.cubic import LANES, cubic_table_direct
from keyposes._prepared import prepare
from keyposes.methods import auto_choice, exact_needs, resolve
from strategies import assert_table_close, interp_atol, position_curves


def _curve(X):
    return {"positions": X, "spheres": [], "weights": None}


def _atol(X):
    return interp_atol(_curve(X))


def _wavy(n, d=3, seed=0, noise=0.05):
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 40.0
    X = np.column_stack([np.sin(t * (1 + q)) + 0.3 * np.cos(3 * t + q) for q in range(d)])
    return X + noise * rng.normal(size=X.shape)


# ----------------------------------------------------------------------------------------------
# the table == naive's least squares per interval
# ----------------------------------------------------------------------------------------------


@given(position_curves(max_n=24))
def test_table_matches_naive(X):
    assert_table_close(keyposes.error_table(X, error="cubic"), naive.cubic_table(X), _atol(X))


@given(position_curves(max_n=14), st.sampled_from([0.0, 0.5, 3.0]))
def test_weight_scales_the_table(X, w):
    E = keyposes.error_table(X, weights=[w], error="cubic")
    assert_table_close(E, naive.error_table(X, weights=[w], error="cubic"), w * _atol(X))


@pytest.mark.parametrize("n", [LANES - 1, LANES + 5, 2 * LANES + 7, 3 * LANES])
def test_several_blocks_of_lanes_match_naive(n):
    # rows in full blocks of LANES vector lanes, and a last partial block row by row
    X = _wavy(n, d=4, seed=n)
    assert_table_close(keyposes.error_table(X, error="cubic"), naive.cubic_table(X), _atol(X))


def test_long_take_matches_the_direct_kernel():
    # 400 frames: short intervals below the Gram form's threshold are recomputed directly,
    # the rest from the Gram form; both against the O(N^3 D) kernel (itself checked above
    # through the public table on small N)
    X = _wavy(400, d=6, seed=4, noise=0.01)
    E = keyposes.error_table(X, error="cubic")
    p = prepare(X, error="cubic")
    ref = cubic_table_direct(p.X, p.wp * p.scale)
    extent = float(np.linalg.norm(np.ptp(X, axis=0)))
    assert np.abs(E - ref).max() <= 1e-9 * extent


def test_direct_kernel_matches_naive():
    X = _wavy(30, d=3, seed=2)
    p = prepare(X, error="cubic")
    assert_table_close(cubic_table_direct(p.X, p.wp * p.scale), naive.cubic_table(X), _atol(X))


# ----------------------------------------------------------------------------------------------
# short intervals, exact cubics
# ----------------------------------------------------------------------------------------------


def test_intervals_of_two_and_three_frames_fit_exactly(rng):
    X = rng.normal(size=(12, 3))
    E = keyposes.error_table(X, error="cubic")
    n = X.shape[0]
    for i in range(n - 2):
        assert E[i, i + 2] == 0.0  # one frame, two slopes: the minimum-norm fit passes it
        if i + 3 < n:
            assert E[i, i + 3] == 0.0  # two frames, two slopes: interpolated
        if i + 4 < n:
            assert E[i, i + 4] > 0.1  # three frames: random data is no cubic
    # the oracle's minimum-norm least squares (numpy's lstsq) agrees: it passes the frame
    _, fit = naive.cubic_fit(X, 3, 5)
    np.testing.assert_allclose(fit[0], X[4], atol=1e-12)


def test_a_cubic_in_time_has_no_error():
    t = np.linspace(-1.0, 2.0, 60)
    X = np.column_stack([t**3 - 2 * t, 0.5 * t**2 + 1.0, -t**3 + 4.0])
    E = keyposes.error_table(X, error="cubic")
    assert E.max() < 1e-9
    # a quartic is not one, and straight interpolation misses the cubic
    Xq = np.column_stack([t**4, t])
    assert keyposes.error_table(Xq, error="cubic")[0, -1] > 0.1
    assert keyposes.error_table(X)[0, -1] > 1.0


def test_adding_a_cubic_in_time_keeps_the_table(rng):
    # h spans every cubic through the two ends: a cubic added to all frames changes nothing
    X = np.cumsum(rng.normal(size=(40, 2)), axis=0)
    t = np.arange(40.0)[:, None]
    Y = X + 1e-4 * t**3 - 0.02 * t**2 + 0.3 * t + 5.0
    assert_table_close(keyposes.error_table(Y, error="cubic"),
                       keyposes.error_table(X, error="cubic"), 1e-8 * np.abs(Y).max())


def test_fewer_than_five_frames_give_zeros():
    for n in (2, 3, 4):
        E = keyposes.error_table(np.arange(n * 2.0).reshape(n, 2) ** 2, error="cubic")
        assert E.shape == (n, n) and not E.any()


def test_zero_position_weight_gives_zeros(rng):
    assert not keyposes.error_table(rng.normal(size=(20, 2)), weights=[0.0], error="cubic").any()


# ----------------------------------------------------------------------------------------------
# metamorphic properties
# ----------------------------------------------------------------------------------------------


@given(position_curves(min_n=5, max_n=30, near_duplicates=False))
def test_time_reversal_transposes_the_table(X):
    E = keyposes.error_table(X, error="cubic")
    R = keyposes.error_table(X[::-1], error="cubic")
    assert_table_close(R, E[::-1, ::-1].T, _atol(X))


@given(position_curves(min_n=5, max_n=30, max_d=3, near_duplicates=False), st.data())
def test_rigid_motion_keeps_the_table(X, data):
    d = X.shape[1]
    q = np.linalg.qr(np.random.default_rng(data.draw(st.integers(0, 99))).normal(size=(d, d)))[0]
    shift = data.draw(st.sampled_from([0.0, 1e3, -7.5]))
    Y = X @ q.T + shift
    assert_table_close(keyposes.error_table(Y, error="cubic"),
                       keyposes.error_table(X, error="cubic"), _atol(X) + _atol(Y))


@given(position_curves(min_n=5, max_n=30), st.sampled_from([1e-3, 0.5, 3.0, 1e4]))
def test_scaling_scales_the_table(X, s):
    E = keyposes.error_table(X, error="cubic")
    assert_table_close(keyposes.error_table(s * X, error="cubic"), s * E, s * _atol(X))


@pytest.mark.filterwarnings("ignore:every C_k is 0")
def test_time_reversal_keeps_every_c_k():
    X = _wavy(60, seed=3)
    a = keyposes.analyze(X, error="cubic").selections
    b = keyposes.analyze(X[::-1], error="cubic").selections
    np.testing.assert_allclose(a.errors[2:], b.errors[2:], rtol=1e-9, atol=1e-12)


# ----------------------------------------------------------------------------------------------
# selection: C_k against the oracle's DP and brute force, the tie rule
# ----------------------------------------------------------------------------------------------


@pytest.mark.filterwarnings("ignore:every C_k is 0")
@given(position_curves(min_n=3, max_n=9, max_d=2))
def test_c_k_matches_brute_force(X):
    sel = keyposes.analyze(X, error="cubic").selections
    ref = naive.brute_force(naive.cubic_table(X))
    tol = 1e-9 * (1.0 + np.abs(X).max())
    for k in range(2, X.shape[0] + 1):
        assert abs(sel.error(k) - ref[k]) <= tol


@pytest.mark.filterwarnings("ignore:every C_k is 0")
@given(position_curves(min_n=3, max_n=16, max_d=3))
def test_c_k_matches_the_oracle_dp(X):
    sel = keyposes.analyze(X, error="cubic").selections
    ref_errors, _ = naive.salient_poses_dp(naive.cubic_table(X))
    tol = 1e-9 * (1.0 + np.abs(X).max())
    np.testing.assert_allclose(sel.errors[2:], ref_errors[2:], atol=tol, rtol=0)


@pytest.mark.filterwarnings("ignore:every C_k is 0")
@given(position_curves(min_n=3, max_n=16, max_d=2), st.data())
def test_tie_rule_on_the_kernel_table(X, data):
    # held poses and the zero entries of short intervals tie exactly: on the kernel's own
    # table the oracle's DP (smallest predecessor wins) picks the very sets analyze does
    hold = data.draw(st.booleans())
    if hold:  # piecewise constant: many entries exactly 0
        X = np.repeat(X[: max(2, X.shape[0] // 3)], 3, axis=0)
    res = keyposes.analyze(X, error="cubic")
    E = keyposes.error_table(X, error="cubic")
    ref_errors, ref_sets = naive.salient_poses_dp(E)
    for k in range(2, X.shape[0] + 1):
        assert res.selections.error(k) == ref_errors[k]
        np.testing.assert_array_equal(res.selections.keyframes(k), ref_sets[k])


def test_sets_are_valid_and_zero_from_a_third_of_the_frames():
    X = _wavy(40, seed=5)
    sel = keyposes.analyze(X, error="cubic").selections
    for k in range(2, 41):
        s = sel.keyframes(k)
        assert s.size == k and s[0] == 0 and s[-1] == 39 and (np.diff(s) > 0).all()
        assert sel.error(k) == naive.set_cost(naive.cubic_table(X), s) or abs(
            sel.error(k) - naive.set_cost(naive.cubic_table(X), s)) < 1e-9
    # keys at most 3 frames apart fit exactly: k = 14 covers 40 frames
    assert sel.error(14) == 0.0 and sel.error(13) > 0.0


# ----------------------------------------------------------------------------------------------
# the exact method, the other methods, and refusals
# ----------------------------------------------------------------------------------------------


def test_analyze_builds_no_table_and_equals_salient_poses():
    X = _wavy(90, seed=6)
    res = keyposes.analyze(X, error="cubic", k_max=30, fixed=[45])
    assert res.method == "exact" and res.table is None
    E = keyposes.error_table(X, error="cubic")
    ref = keyposes.salient_poses(E, k_max=30, fixed=[45])
    np.testing.assert_array_equal(res.selections.errors, ref.errors)
    for k in ref.ks:
        np.testing.assert_array_equal(res.selections.keyframes(k), ref.keyframes(k))
    # the cubic keys differ from the straight-line ones, and score better by their own error
    lin = keyposes.analyze(X, k_max=30, fixed=[45]).selections
    assert naive.set_cost(E, res.selections.keyframes(8)) <= naive.set_cost(E, lin.keyframes(8))


def test_fma_rounds_once_in_scalar_and_vectorised_code():
    # frame_term's bits rest on lazy_ops.fma: a * b + c rounded once, in a loop too
    from numba import njit

    from keyposes._kernels.lazy_ops import fma

    @njit
    def one(a, b, c):
        return fma(a, b, c)

    @njit
    def many(a, b, c, out):
        for q in range(a.shape[0]):
            out[q] = fma(a[q], b[q], c[q])

    # 0.1 * 10 is 1 + 2^-54 before rounding: fused, 2^-54 survives; unfused it is 0
    assert one(0.1, 10.0, -1.0) == 2.0**-54 and 0.1 * 10.0 - 1.0 == 0.0
    rng = np.random.default_rng(3)
    a, b, c = rng.normal(size=(3, 1001))
    out = np.empty(1001)
    many(a, b, c, out)
    np.testing.assert_array_equal(out, [one(x, y, z) for x, y, z in zip(a, b, c, strict=True)])


def _cases():
    walk = np.cumsum(np.random.default_rng(11).normal(size=(150, 4)), axis=0)
    held = np.repeat(_wavy(50, seed=12), 3, axis=0)  # runs of equal frames: entries 0
    rounded = np.round(_wavy(120, seed=13), 1)  # ties between equal entries
    still = np.vstack([_wavy(40, seed=14), np.ones((60, 3)), _wavy(40, seed=15)])
    return {"wavy": _wavy(130, seed=10), "walk": walk, "held": held, "rounded": rounded,
            "still": still}


@pytest.mark.parametrize("case", ["wavy", "walk", "held", "rounded", "still"])
def test_the_exact_method_is_bitwise_the_dp_on_the_table(case):
    # the table-free DP evaluates the table's own frame values: every C_k, every set, the
    # tie rule, whatever it leaves out
    X = _cases()[case]
    n = X.shape[0]
    E = keyposes.error_table(X, error="cubic")
    for kw in ({}, {"k_max": 9}, {"fixed": [n // 3, n // 2]}):
        ref = keyposes.salient_poses(E, **kw)
        sel = keyposes.analyze(X, error="cubic", method="exact", **kw).selections
        np.testing.assert_array_equal(sel.errors, ref.errors)
        for k in ref.ks:
            np.testing.assert_array_equal(sel.keyframes(k), ref.keyframes(k))


@pytest.mark.parametrize("case", ["wavy", "still"])
def test_the_two_thread_kernel_and_the_direct_fits_match_the_table(case):
    from keyposes._lazy import lazy_salient_poses

    X = _cases()[case]
    ref = keyposes.salient_poses(keyposes.error_table(X, error="cubic"))
    for parallel_min in (0, None):  # two threads (where Numba has them), one
        sel = lazy_salient_poses(prepare(X, error="cubic"), parallel_min=parallel_min)
        np.testing.assert_array_equal(sel.errors, ref.errors)
        np.testing.assert_array_equal(sel.segments[0].offsets, ref.segments[0].offsets)
        # the entries inside the still run are recomputed directly from X, as the table does
        assert (sel.stats["direct"] > 0) == (case == "still")
        assert sel.stats["touched"] < X.shape[0] ** 2 / 2  # (not every entry)


@pytest.mark.parametrize("n", range(2, 9))  # (one frame is refused, as by every error)
def test_short_takes_match_the_table(n):
    X = _wavy(n, seed=n)
    ref = keyposes.salient_poses(keyposes.error_table(X, error="cubic"))
    sel = keyposes.analyze(X, error="cubic").selections
    np.testing.assert_array_equal(sel.errors, ref.errors)


def test_gain_weighting_reads_the_cubic_table_or_the_cubic_intervals():
    X = _wavy(80, seed=7)
    res = keyposes.analyze(X, error="cubic", weighting="gain")
    from_table = keyposes.saliency_diagram(res.selections, weighting="gain",
                                           table=keyposes.error_table(X, error="cubic"))
    np.testing.assert_allclose(res.diagram.values, from_table.values)
    from_curve = keyposes.saliency_diagram(res.selections, weighting="gain",
                                           curve=prepare(X, error="cubic"))
    np.testing.assert_allclose(from_curve.values, from_table.values, atol=1e-12)


def test_prepared_intervals_equal_the_table():
    X = _wavy(50, seed=8)
    p = prepare(X, error="cubic")
    E = p.table()
    a = np.array([0, 3, 10, 7, 0])
    b = np.array([49, 8, 14, 9, 4])
    np.testing.assert_allclose(p.intervals(a, b), E[a, b], rtol=1e-9, atol=1e-12)


def test_segmented_runs_window_tables_of_the_cubic():
    X = _wavy(260, seed=9)
    sel = keyposes.segmented(X, error="cubic", window=100)
    E = keyposes.error_table(X, error="cubic")
    for k in (sel.ks[0], 20, 60):
        s = sel.keyframes(k)
        assert abs(sel.error(k) - naive.set_cost(E, s)) < 1e-9
        assert sel.error(k) >= keyposes.salient_poses(E, k_max=60).error(k) - 1e-12


def test_banded_and_refined_refuse_the_cubic():
    X = _wavy(40)
    for call in (lambda: keyposes.banded(X, error="cubic", band=10),
                 lambda: keyposes.analyze(X, error="cubic", method="refined"),
                 lambda: keyposes.analyze(X, error="cubic", method="banded")):
        with pytest.raises(ValueError, match="does not run error='cubic'"):
            call()


def test_objectives_take_the_cubic_table_and_the_mean_refuses_it():
    X = _wavy(40)
    E = keyposes.error_table(X, error="cubic")
    res = keyposes.analyze(X, error="cubic", objective="sum")
    ref = keyposes.salient_poses(E, objective="sum")
    np.testing.assert_array_equal(res.selections.errors, ref.errors)
    with pytest.raises(ValueError, match="got error='cubic'"):
        keyposes.analyze(X, error="cubic", interval="mean")


def test_auto_runs_the_exact_method_then_segmented():
    assert resolve("auto", 1000, "cubic") == "exact"
    method, why = auto_choice(50_000, "cubic")
    assert method == "segmented" and "limit" in why
    assert resolve("auto", 50_000) == "refined"  # interp: the table-free DP's choice


def test_exact_needs_says_what_the_fits_take():
    nbytes, seconds = exact_needs(5000, error="cubic")
    lazy_bytes, lazy_seconds = exact_needs(5000)
    assert nbytes >= lazy_bytes + 52 * 5000**2  # the frames' moments and every fit
    assert seconds > lazy_seconds
    with pytest.raises(ValueError, match="keeps every interval's fit"):
        keyposes.methods.exact.check_fits(2_000_000, error="cubic")


def test_sphere_parts_time_weight_and_unknown_names_are_refused(rng):
    X = rng.normal(size=(20, 3))
    u = rng.normal(size=(20, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    with pytest.raises(ValueError, match="error='cubic' works on position parts only"):
        keyposes.error_table(X, [u], error="cubic")
    with pytest.raises(ValueError, match="time_weight applies to error='line' only"):
        keyposes.error_table(X, error="cubic", time_weight=1.0)
    with pytest.raises(ValueError, match=r"error must be one of \('interp', 'line', 'cubic'\)"):
        keyposes.error_table(X, error="cubic spline")
    with pytest.raises(ValueError, match="error must be one of"):
        keyposes.error_table(X, error=None)


def test_joint_shares_refuse_a_cubic_curve():
    X = _wavy(40, d=6)
    res = keyposes.analyze(X, error="cubic")
    with pytest.raises(ValueError, match="got error='cubic'"):
        keyposes.joint_shares(res.selections, prepare(X, error="cubic"), [10])


def test_registry_lists_every_value_function_once():
    assert values.ERRORS == tuple(values.REGISTRY) == ("interp", "line", "cubic")
    for vf in values.REGISTRY.values():
        assert callable(vf.entry("table")) and callable(vf.entry("intervals"))
        assert "exact" in vf.methods
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert prepare(np.ones((5, 2)), error="cubic").error == "cubic"


# ----------------------------------------------------------------------------------------------
# the command line's --error cubic
# ----------------------------------------------------------------------------------------------


def test_command_line_selects_with_the_cubic_error(tmp_path, capsys):
    import json

    from test_cli import run_main, tiny_bvh_text

    path = tmp_path / "tiny.bvh"
    path.write_text(tiny_bvh_text())
    out_json = tmp_path / "s.json"
    code, _, err = run_main(["select", path, "--error", "cubic", "--step", "1", "-k", "5",
                             "--json", out_json, "-q"], capsys)
    assert code == 0, err
    data = json.loads(out_json.read_text())
    anim = keyposes.load_bvh(path)
    res = keyposes.analyze(keyposes.curve_from_animation(anim, mode="translation"),
                           error="cubic", k_max=5)
    frames = [kf["frame"] for kf in data["selections"][0]["keyframes"]]
    assert frames == res.keyframes(5).tolist()
    assert data["settings"]["error"] == "cubic"
    # joint positions only: rotation modes are refused with the reason
    code, _, err = run_main(["select", path, "--error", "cubic", "-m", "rotation", "-k", "5"],
                            capsys)
    assert code == 2 and "--error cubic works on joint positions only" in err


@pytest.mark.parametrize("n", [2, 3, 4, 5, 17, 64, 1001])
def test_basis_sums_closed_forms_are_the_sums(n):
    # the table's normal-equation sums in closed form against the sums they stand for
    from keyposes._kernels.cubic import basis_sums

    s = np.arange(1, n) / n
    p1 = s * (1 - s)
    p2 = p1 * (2 * s - 1)
    got = [x[n] for x in basis_sums(n + 1)]
    ref = [np.sum(p1**2), np.sum(p2**2), np.sum(p1), np.sum(p2 * s)]
    np.testing.assert_allclose(got, ref, rtol=1e-13, atol=1e-300)
    assert [x[:2].tolist() for x in basis_sums(n + 1)] == [[0.0, 0.0]] * 4
