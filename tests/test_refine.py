"""keyposes.reduce(..., refine=W): keys moved within a corridor to lower the reduction's own
error. The interval errors against the reduction's reported errors, the corridor DP against a
brute force over the corridor scored by keyposes.reduce itself, never worse than its seed."""

import itertools

import numpy as np
import pytest

import keyposes
from keyposes.io.bvh import parse_bvh
from keyposes.reduction.refine import Playback, corridor, corridor_dp, fewest_within, refine_rows
from keyposes.reduction.rotations import filtered_channels, quaternion_joints
from test_reduce import CHAIN, chain, odd_chain, smooth_motion

pytestmark = pytest.mark.filterwarnings("ignore::keyposes.GimbalLockWarning")


def playback(anim, rotations="quaternion"):
    values = filtered_channels(anim, anim.motion)
    quats = quaternion_joints(anim, values) if rotations == "quaternion" else []
    return Playback(anim, values, quats, anim.positions)


def interior(red):
    """The reduction's errors on the frames that are not keys (a key's error is rounding)."""
    inside = np.ones(red.frames.size, dtype=bool)
    inside[red.keyframes - red.frames[0]] = False
    return red.errors[inside]


@pytest.fixture(scope="module")
def jumps_part():
    jumps = keyposes.sample("jumps")
    return jumps.with_motion(jumps.motion[400:700])


def moving_spine(n, rng):
    """chain() whose spine has position channels too (a joint that slides), 15 columns."""
    text = CHAIN.format(n=n, ft=1 / 30, root="Zrotation Xrotation Yrotation",
                        spine="Zrotation Xrotation Yrotation")
    text = text.replace("CHANNELS 3 Zrotation Xrotation Yrotation\n    JOINT Head",
                        "CHANNELS 6 Yrotation Xposition Zrotation Yposition Xrotation "
                        "Zposition\n    JOINT Head", 1)
    motion = np.column_stack([smooth_motion(n, rng), 2 * np.sin(np.arange(n)[:, None] / 9
                                                                 + [0.0, 1.0, 2.0])])
    rows = np.column_stack([motion[:, :6], motion[:, 6], motion[:, 12], motion[:, 7],
                            motion[:, 13], motion[:, 8], motion[:, 14], motion[:, 9:12]])
    text += "\n".join(" ".join(repr(float(v)) for v in row) for row in rows) + "\n"
    return parse_bvh(text.encode())


@pytest.mark.parametrize("rotations", ["quaternion", "euler"])
@pytest.mark.parametrize("take", ["chain", "odd", "sliding", "jumps"])
def test_interval_errors_are_the_reductions_errors(take, rotations, rng, jumps_part):
    # Hinge and two-channel joints (odd), three orders and root positions, position
    # channels on a child joint mixed with its rotations (sliding), a real skeleton.
    anim = {"chain": lambda: chain(smooth_motion(90, rng)),
            "odd": lambda: odd_chain(smooth_motion(90, rng)),
            "sliding": lambda: moving_spine(90, rng),
            "jumps": lambda: jumps_part}[take]()
    if take == "sliding":
        assert anim.channels[1][1] == "Xposition" and anim.n_channels == 15
    n = anim.n_frames
    play = playback(anim, rotations)
    for k in (2, 5, 12):
        keys = np.unique(np.concatenate([[0, n - 1], rng.choice(n, k, replace=False)]))
        red = keyposes.reduce(anim, keys, rotations=rotations)
        top, total = play.path(keys)
        inside = interior(red)
        assert top == pytest.approx(inside.max(), rel=1e-9, abs=1e-12)
        assert total == pytest.approx(inside.sum(), rel=1e-9)
        # adjacent keys: nothing in between
        assert play.errors(np.array([3]), np.array([4]))[0][0] == 0.0


def brute_force(anim, cands, score):
    """The smallest score(reduce(anim, keys)) over every strictly increasing key set with
    key i in cands[i], and the sets reaching it."""
    best, sets = np.inf, []
    for keys in itertools.product(*[c.tolist() for c in cands]):
        if any(b <= a for a, b in zip(keys[:-1], keys[1:], strict=True)):
            continue
        red = keyposes.reduce(anim, list(keys))
        value = score(red)
        if value < best:
            best, sets = value, [keys]
        elif value == best:
            sets.append(keys)
    return best, sets


def test_corridor_dp_is_the_brute_force_optimum(rng):
    # Scored independently: keyposes.reduce's own errors of every key set in the corridor
    # (numpy forward kinematics of the rebuilt channels), not the refinement's kernel.
    anim = chain(smooth_motion(26, rng))
    play = playback(anim)
    seed = np.array([0, 6, 13, 19, 25])
    cands = corridor(seed, 2, anim.n_frames)
    assert [c.tolist() for c in cands] == [[0], [4, 5, 6, 7, 8], [11, 12, 13, 14, 15],
                                           [17, 18, 19, 20, 21], [25]]
    keys, value = corridor_dp(play, cands, "max")
    best, sets = brute_force(anim, cands, lambda r: interior(r).max())
    assert value == pytest.approx(best, rel=1e-9)
    assert play.path(keys)[0] == value
    assert value < play.path(seed)[0]  # the corridor holds a better set than the seed
    # The additive objective under a cap on the max: the least summed error among the sets
    # within the cap (a cap between the optimum and the seed's max leaves several).
    cap = 0.5 * (value + play.path(seed)[0])
    keys, total = corridor_dp(play, cands, "sum", cap=cap)
    best, _ = brute_force(anim, cands, lambda r: interior(r).sum() if interior(r).max() <= cap
                          else np.inf)
    assert total == pytest.approx(best, rel=1e-9)
    assert play.path(keys)[0] <= cap
    assert play.path(keys)[1] == pytest.approx(total, rel=1e-12)


def test_corridor_dp_tie_rule_takes_the_smallest_predecessor():
    # A still take at rest (exact arithmetic): every interval's error is 0, all sets tie;
    # each key takes the smallest frame its corridor allows after its predecessor.
    motion = np.zeros((30, 12))
    motion[:, :3] = [2.0, 3.0, -1.0]
    play = playback(chain(motion))
    cands = corridor(np.array([0, 8, 16, 29]), 3, 30)
    keys, value = corridor_dp(play, cands, "max")
    assert value == 0.0 and keys.tolist() == [0, 5, 13, 29]


@pytest.mark.parametrize("window", [1, 4, 10])
def test_refinement_is_never_worse_than_its_seed(window, rng, jumps_part):
    n = jumps_part.n_frames
    for k in (4, 15, 40):
        seed = np.unique(np.linspace(0, n - 1, k).round().astype(int))
        seed[1:-1] += rng.integers(-2, 3, seed.size - 2)
        before = keyposes.reduce(jumps_part, seed)
        red = keyposes.reduce(jumps_part, seed, refine=window)
        assert red.max_error <= before.max_error * (1 + 1e-12)
        if red.max_error == pytest.approx(before.max_error, rel=1e-12):
            assert red.mean_error <= before.mean_error * (1 + 1e-12)
        # what it reports is what its keys play
        again = keyposes.reduce(jumps_part, red.keyframes)
        assert red.max_error == pytest.approx(again.max_error, rel=1e-12)
        np.testing.assert_array_equal(red.errors, again.errors)
        assert red.keyframes[0] == seed[0] and red.keyframes[-1] == seed[-1]
        assert red.keyframes.size == seed.size and np.all(np.diff(red.keyframes) > 0)
        assert np.abs(red.keyframes - seed).max() <= window * 100  # moved by rounds of W
        assert red.given.tolist() == seed.tolist() and red.refined == window


def test_refinement_ends_at_a_corridor_optimum(jumps_part):
    # After the rounds no set within the window of the result has a smaller max: one more
    # corridor DP around the result finds none.
    play = playback(jumps_part)
    seed = np.unique(np.linspace(0, jumps_part.n_frames - 1, 12).round().astype(int))
    out = refine_rows(play, seed, 3)
    assert out.max_error <= out.seed_max and out.rounds[0] >= 1
    _, value = corridor_dp(play, corridor(out.keys, 3, play.m), "max")
    assert value >= out.max_error
    # with the max held, no set in the window has a smaller summed error
    _, total = corridor_dp(play, corridor(out.keys, 3, play.m), "sum", cap=out.max_error)
    assert total >= out.sum_error * (1 - 1e-12)
    red = keyposes.reduce(jumps_part, out.keys, refine=0)
    assert red.max_error == pytest.approx(out.max_error, rel=1e-9)


def test_refinement_with_breakdowns_keeps_the_promise(jumps_part):
    seed = np.unique(np.linspace(0, jumps_part.n_frames - 1, 8).round().astype(int))
    tol = 0.5 * keyposes.reduce(jumps_part, seed, refine=5).max_error
    red = keyposes.reduce(jumps_part, seed, refine=5, breakdowns=tol)
    assert red.max_error <= tol and red.breakdowns.size
    assert set(red.breakdowns.tolist()) <= set(red.keyframes.tolist())
    assert red.moved <= seed.size - 2
    assert f"{red.moved} of {seed.size} keys moved by up to 5 frames" in red.fitted_as


def test_bad_refine(rng):
    anim = chain(smooth_motion(20, rng))
    with pytest.raises(TypeError, match="refine must be an integer"):
        keyposes.reduce(anim, [0, 10, 19], refine=1.5)
    with pytest.raises(TypeError, match="refine must be an integer"):
        keyposes.reduce(anim, [0, 10, 19], refine=True)
    with pytest.raises(ValueError, match="refine must be an integer >= 0, got -1"):
        keyposes.reduce(anim, [0, 10, 19], refine=-1)
    with pytest.raises(ValueError, match="refine needs tangents='broken'"):
        keyposes.reduce(anim, [0, 10, 19], refine=2, tangents="continuous")
    red = keyposes.reduce(anim, [0, 19], refine=3)  # two keys: nothing to move
    assert red.keyframes.tolist() == [0, 19] and red.moved == 0


def test_fewest_within_finds_a_k_whose_refined_keys_play_within_the_tolerance(jumps_part):
    n = jumps_part.n_frames

    def uniform(k):
        return np.unique(np.linspace(0, n - 1, k).round().astype(np.int64))

    play = Playback.of(jumps_part, 0, n - 1)
    # one round of the corridor DP at k = 12 reaches tol, so a k <= 12 does (the refined max
    # need not fall with k: the bisection may stop above the fewest)
    tol = refine_rows(play, uniform(12), 4, mean=False, rounds=1).max_error
    ks = list(range(2, 21))
    k = fewest_within(play, uniform, ks, tol, 4)
    assert k is not None and k <= 12
    assert keyposes.reduce(jumps_part, uniform(k), refine=4).max_error <= tol * (1 + 1e-12)
    # the bisection's answer: the next smaller k of the search misses (one round scores it)
    below = refine_rows(play, uniform(k - 1), 4, mean=False, rounds=1).max_error
    assert k == 2 or below > tol or k - 1 not in ks
    assert fewest_within(play, uniform, ks, 0.0, 4) is None
    assert fewest_within(play, uniform, [], tol, 4) is None
