"""Near-holds (a held pose with noise far below the data's size): the table recomputes their
entries directly from the frames; the table-free exact DP bounds them by a Gram matrix of the
run's own frames (``keyposes._quiet``, ``_kernels/quiet.py``) and stays bitwise
``salient_poses(error_table(X))`` (issue 26)."""

import numpy as np
import pytest

from keyposes._kernels.quiet import DG, DV, GAM, quiet_cut, quiet_low
from keyposes._kernels.table import interp_sq_direct
from keyposes._lazy import gram, lazy_salient_poses
from keyposes._prepared import prepare
from keyposes._quiet import quiet_runs
from test_holds import _held, _walk
from test_lazy import _assert_same, _on_two_threads

LAYOUTS = {
    "start": [("h", 60), ("m", 40)],
    "middle": [("m", 30), ("h", 50), ("m", 30)],
    "end": [("m", 40), ("h", 60)],
    "several": [("h", 40), ("m", 10), ("h", 36), ("m", 3), ("h", 5), ("m", 8), ("h", 45)],
    "still": [("h", 70)],
}


def _noisy(rng, layout, noise, d=6):
    """A walk with holds (test_holds._held), scaled to ~100, noise on the held frames."""
    X = _held(rng, layout, d) * 100.0
    at = 0
    for kind, n in layout:
        if kind == "h":
            X[at:at + n] += noise * rng.normal(size=(n, d))
        at += n
    return X


@pytest.mark.parametrize("layout", list(LAYOUTS))
@pytest.mark.parametrize("noise", [1e-5, 1e-11])
def test_noisy_holds_bitwise(rng, layout, noise):
    # 1e-11: the runs' bounds are as wide as the noise (their rounding allowance), so most
    # of their entries are computed directly, frame by frame, as before
    X = _noisy(rng, LAYOUTS[layout], noise)
    _assert_same({"positions": X})
    _assert_same({"positions": X}, fixed=[X.shape[0] // 2], k_max=X.shape[0] - 3)
    with _on_two_threads():
        _assert_same({"positions": X})


def test_noisy_holds_with_a_line_in_time_bitwise(rng):
    # a held pose drifting at a constant speed (a line in time: interpolation error is 0
    # there but for the noise) is as quiet as a hold
    X = _noisy(rng, [("m", 30), ("h", 60), ("m", 30)], 1e-5)
    X[30:90] += np.linspace(0.0, 50.0, 60)[:, None]
    parts = prepare(X)
    assert (quiet_runs(parts.X, gram(parts)[2], parts.holds())[0] == 0).sum() >= 50
    _assert_same({"positions": X})


def test_a_noisy_hold_is_bounded_by_its_own_gram():
    # 300 held frames with noise, then 200 moving ones: main's code computed ~5e6 frames of
    # the hold's entries directly, O(D) each (and counted them twice as triples); here about
    # one frame per completed entry is computed directly, and the triples are those of the
    # same hold with noise the Gram form resolves (1e-3: bitwise the same DP decisions)
    rng = np.random.default_rng(3)
    base = _walk(rng, 200) * 10.0
    noise = rng.normal(size=(300, 6))
    stats = {}
    for level in (1e-7, 1e-3):
        X = np.concatenate([base[0] + level * noise, base])
        stats[level] = lazy_salient_poses(prepare(X)).stats
    quiet, resolved = stats[1e-7], stats[1e-3]
    assert quiet["direct"] <= 2 * quiet["entries"]
    assert quiet["triples"] <= 1.05 * resolved["triples"]


@pytest.mark.parametrize("noise", [1e-5, 1e-9, 1e-13])
@pytest.mark.parametrize("offset", [0.0, 1e4])
def test_the_bounds_hold_for_every_frame(rng, noise, offset):
    # for every interval (i, j) of a quiet run and frame f between, the direct value d
    # (as the table computes it) lies within the bounds of the run's Gram value g:
    # quiet_low(g) <= d, and g >= quiet_cut(d) (a frame below the cut cannot reach d)
    n, d = 48, 5
    X = np.concatenate([offset + noise * rng.normal(size=(n, d)) + np.arange(n)[:, None] * 0.01,
                        offset + 300.0 * rng.normal(size=(4, d))])
    parts = prepare(X)
    qid, qrow, qc, GQ, gq = quiet_runs(parts.X, gram(parts)[2], parts.holds())
    s, L = 0, int((qid == 0).sum())
    assert qid[0] == 0 and L >= n - 2
    G = np.array([[GQ[qrow[a] + b] for b in range(L)] for a in range(L)])
    dv, dg, gam = qc[0, DV], qc[0, DG], qc[0, GAM]
    Xp = parts.X
    out = np.zeros(Xp.shape[0])
    checked = 0
    for i in range(s, s + L):
        for j in range(i + 2, s + L):
            interp_sq_direct(Xp, i, j, out)
            inv = 1.0 / (j - i)
            a, b = i - s, j - s
            gij = G[a, b]
            c1, c2 = 2.0 * gij - 2.0 * gq[i], gq[i] + gq[j] - 2.0 * gij
            for f in range(i + 1, j):
                t = (f - i) * inv
                gif = G[a, f - s]
                g = gq[f] - 2.0 * gif + gq[i] + t * (2.0 * gif - 2.0 * G[b, f - s] + c1 + t * c2)
                assert quiet_low(g, dv, dg, gam) <= out[f], (i, j, f)
                assert g >= quiet_cut(out[f], dv, dg, gam), (i, j, f)
                checked += 1
    assert checked == L * (L - 1) * (L - 2) // 6


def test_a_noisy_hold_after_motion_is_one_candidate():
    # 200 moving frames, then 300 held with noise: the hold's DP values are nearly equal
    # (the motion's error dominates them), and main's code visited each of its frames as a
    # candidate at every level of every column (9.6e6 visits against 9.9e5 for 500 moving
    # frames); now the run enters a level as one candidate while its least DP value is above
    # every entry inside it (6.6e5)
    rng = np.random.default_rng(4)
    base = _walk(rng, 200) * 10.0
    X = np.concatenate([base, base[-1] + 1e-7 * rng.normal(size=(300, 6))])
    held = _assert_same({"positions": X}).stats
    moving = lazy_salient_poses(prepare(_walk(np.random.default_rng(1), 500) * 10.0)).stats
    assert held["visits"] <= 1.25 * moving["visits"]
