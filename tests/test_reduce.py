"""keyposes.reduce: fitted channels, the motion they give back through forward kinematics, and
honest errors, on the bundled clip and on small synthetic takes built as BVH text."""

import warnings

import numpy as np
import pytest

import keyposes
from keyposes.io.bvh import parse_bvh
from keyposes.reduction import GimbalLockWarning, Reduction

# The bundled clip passes near gimbal lock at the hips (test_gimbal_lock_is_reported checks
# the warning itself, which pytest.warns sees whatever the filters).
pytestmark = pytest.mark.filterwarnings("ignore::keyposes.GimbalLockWarning")

CHAIN = """HIERARCHY
ROOT Hips
{{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition {root}
  JOINT Spine
  {{
    OFFSET 0 5 0
    CHANNELS 3 {spine}
    JOINT Head
    {{
      OFFSET 0 4 1
      CHANNELS 3 Zrotation Xrotation Yrotation
      End Site
      {{
        OFFSET 0 2 0
      }}
    }}
  }}
}}
MOTION
Frames: {n}
Frame Time: {ft}
"""


def chain(motion, *, frame_time=1 / 30, root="Zrotation Xrotation Yrotation",
          spine="Zrotation Xrotation Yrotation"):
    """A 3-joint chain animation from a (N, 12) motion array."""
    text = CHAIN.format(n=len(motion), ft=frame_time, root=root, spine=spine)
    text += "\n".join(" ".join(repr(float(v)) for v in row) for row in motion) + "\n"
    return parse_bvh(text.encode())


def smooth_motion(n, rng):
    f = np.arange(n)[:, None]
    freq = rng.uniform(0.01, 0.05, 12)
    phase = rng.uniform(0, 2 * np.pi, 12)
    amp = np.array([10, 3, 10] + [40] * 9)
    return amp * np.sin(freq * f + phase)


@pytest.fixture(scope="module")
def jumps():
    return keyposes.sample("jumps")


def test_every_frame_a_key_gives_the_take_back(jumps):
    anim = jumps.with_motion(jumps.motion[:300])
    red = keyposes.reduce(anim, np.arange(300))
    assert isinstance(red, Reduction)
    assert red.max_error < 1e-9 and red.linear_max_error == 0.0
    assert red.breakdowns.size == 0 and red.keyframes.tolist() == list(range(300))


def local_fk(anim, motion, quaternions):
    """Global joint positions from position channels in `motion` and each joint's local
    rotation: quaternions[j] (M, 4) where given, else scipy's reading of its Euler channels
    (an independent forward kinematics: scipy Rotations down the tree)."""
    from scipy.spatial.transform import Rotation

    m = motion.shape[0]
    pos = np.zeros((m, anim.n_joints, 3))
    glob = [None] * anim.n_joints
    col = 0
    for j, chans in enumerate(anim.channels):
        off = np.tile(anim.offsets[j], (m, 1))
        axes, cols = "", []
        for c in chans:
            if c.endswith("position"):
                off[:, "XYZ".index(c[0])] = motion[:, col]
            else:
                axes += c[0]
                cols.append(col)
            col += 1
        if j in quaternions:
            local = Rotation.from_quat(quaternions[j])
        elif cols:
            local = Rotation.from_euler(axes, motion[:, cols], degrees=True)
        else:
            local = Rotation.identity(m)
        p = anim.parents[j]
        pos[:, j] = off if p < 0 else pos[:, p] + glob[p].apply(off)
        glob[j] = local if p < 0 else glob[p] * local
    return pos


@pytest.mark.parametrize("rotations", ["quaternion", "euler"])
def test_errors_are_those_of_the_reconstructed_motion(jumps, rng, rotations):
    keys = np.unique(np.concatenate([[0, 2751], rng.choice(2752, 60, replace=False)]))
    red = keyposes.reduce(jumps, keys, rotations=rotations)
    assert red.rotations == rotations
    # Independently: evaluate the curves (quaternions normalised), run a forward kinematics
    # of our own.
    f = np.arange(2752)
    motion = red.curves.evaluate(f)
    quats = {}
    for j, qc in red.quaternions.items():
        q = qc.evaluate(f)
        quats[j] = q / np.linalg.norm(q, axis=1, keepdims=True)
    assert (len(quats) == jumps.n_joints) == (rotations == "quaternion")
    pos = local_fk(jumps, motion, quats)
    err = np.linalg.norm(pos - jumps.positions, axis=-1)
    np.testing.assert_allclose(red.errors, err, rtol=0, atol=1e-9)
    assert red.max_error == pytest.approx(err.max())
    assert red.mean_error == pytest.approx(err.mean())
    np.testing.assert_allclose(red.reconstructed.positions, pos, rtol=0, atol=1e-9)
    assert red.errors.shape == (2752, jumps.n_joints)
    assert red.frame_errors.shape == (2752,) and red.joint_errors.shape == (jumps.n_joints,)
    assert red.worst_joint == jumps.names[int(np.argmax(err.max(axis=0)))]
    assert red.percent(red.max_error) == pytest.approx(100 * err.max() / jumps.size())
    # The keys are the take's own poses.
    np.testing.assert_allclose(red.errors[keys], 0.0, atol=1e-9)
    assert red.reconstructed.frame_time == jumps.frame_time
    assert "keys of 2752 frames" in red.summary()


def test_linear_errors_match_a_naive_loop(rng):
    anim = chain(smooth_motion(40, rng))
    keys = [0, 7, 19, 39]
    red = keyposes.reduce(anim, keys)
    X = anim.positions
    ref = np.zeros((40, 3))
    for a, b in zip(keys[:-1], keys[1:], strict=True):
        for f in range(a, b + 1):
            t = (f - a) / (b - a)
            ref[f] = np.linalg.norm(X[f] - ((1 - t) * X[a] + t * X[b]), axis=-1)
    np.testing.assert_allclose(red.linear_errors, ref, atol=1e-12)


def test_piecewise_cubic_channels_are_reconstructed_exactly(rng):
    keys = np.array([0, 12, 30, 31, 55, 80])
    vals = rng.normal(0, 30, (keys.size, 12))
    slopes = rng.normal(0, 2, (keys.size, 12))
    from keyposes.reduction import KeyCurves

    truth = KeyCurves(keys.astype(float), vals, slopes, slopes, "continuous")
    anim = chain(truth.evaluate(np.arange(81)))
    red = keyposes.reduce(anim, keys, rotations="euler")
    assert red.max_error < 1e-9


@pytest.mark.parametrize("tangents", ["continuous", "broken"])
def test_quaternion_curves_are_fitted_to_the_takes_own_rotations(jumps, tangents):
    # Independently: scipy's local rotations of the file's Euler channels, one hemisphere,
    # fitted by fit_keys. Keys: the take's own rotations; tangents: that least squares.
    from scipy.spatial.transform import Rotation

    keys = np.linspace(0, 2751, 30).astype(int)
    red = keyposes.reduce(jumps, keys, tangents=tangents)
    col = 0
    for j, chans in enumerate(jumps.channels):
        cols = [col + i for i, c in enumerate(chans) if c.endswith("rotation")]
        axes = "".join(c[0] for c in chans if c.endswith("rotation"))
        col += len(chans)
        q = Rotation.from_euler(axes, jumps.motion[:, cols], degrees=True).as_quat()
        for f in range(1, len(q)):
            q[f] *= 1.0 if q[f] @ q[f - 1] >= 0 else -1.0
        mine = red.quaternions[j]
        sign = np.sign(mine.values[0] @ q[keys[0]])
        np.testing.assert_allclose(mine.values, sign * q[keys], atol=1e-12)
        ref = keyposes.fit_keys(sign * q, keys, tangents=tangents)
        np.testing.assert_allclose(mine.in_slopes, ref.in_slopes, atol=1e-9)
        np.testing.assert_allclose(mine.out_slopes, ref.out_slopes, atol=1e-9)
        assert mine.tangents == tangents and mine.frames.tolist() == keys.tolist()


def test_unwrapping_removes_the_360_jumps(rng):
    n = 120
    motion = np.zeros((n, 12))
    motion[:, 3] = np.arange(n) * 7.0  # the root spins about z, 7 degrees a frame
    wrapped = motion.copy()
    wrapped[:, 3] = (wrapped[:, 3] + 180.0) % 360.0 - 180.0  # as exporters write it
    anim = chain(wrapped)
    red = keyposes.reduce(anim, [0, 40, 80, 119], rotations="euler")
    assert red.max_error < 1e-9  # a straight ramp: nothing to miss once unwrapped
    wrong = anim.with_motion(keyposes.fit_keys(wrapped, [0, 40, 80, 119]).evaluate(np.arange(n)))
    assert np.abs(wrong.positions - anim.positions).max() > 1.0  # what unwrapping prevents
    assert red.curves.values[-1, 3] == pytest.approx(119 * 7.0)
    # The quaternion fit's Euler view and its rebuilt channels are unwrapped as well.
    quat = keyposes.reduce(anim, [0, 40, 80, 119])
    assert quat.curves.values[-1, 3] == pytest.approx(119 * 7.0)
    assert np.abs(np.diff(quat.reconstructed.motion[:, 3])).max() < 10


def test_channels_that_never_move_stay_still(rng):
    motion = smooth_motion(50, rng)
    motion[:, [0, 5, 9]] = [[1.5, -20.0, 33.0]]
    red = keyposes.reduce(chain(motion), [0, 10, 33, 49], tangents="broken",
                          rotations="euler")
    still = red.reconstructed.motion[:, [0, 5, 9]]
    assert np.array_equal(still, np.broadcast_to([1.5, -20.0, 33.0], still.shape))
    # Quaternions: a position channel stays bit-for-bit, a joint that never turns to rounding.
    motion[:, 9:] = [[33.0, -12.0, 140.0]]
    quat = keyposes.reduce(chain(motion), [0, 10, 33, 49], tangents="broken")
    assert np.array_equal(quat.reconstructed.motion[:, 0], np.full(50, 1.5))
    np.testing.assert_allclose(quat.reconstructed.motion[:, 9:],
                               np.broadcast_to([33.0, -12.0, 140.0], (50, 3)), atol=1e-9)


def test_keys_inside_the_take_reduce_that_stretch(rng):
    anim = chain(smooth_motion(100, rng), frame_time=1 / 120)
    red = keyposes.reduce(anim, [10, 30, 55, 70])
    assert red.frames[0] == 10 and red.frames[-1] == 70 and red.frames.size == 61
    assert red.reconstructed.n_frames == 61 and red.reconstructed.fps == pytest.approx(120)
    np.testing.assert_allclose(red.reconstructed.positions[[0, 20, 45, 60]],
                               anim.positions[[10, 30, 55, 70]], atol=1e-9)
    assert red.curves.frames.tolist() == [10, 30, 55, 70]


def test_breakdowns_meet_the_tolerance_and_keep_the_keys(jumps):
    keys = np.linspace(0, 2751, 12).astype(int)
    plain = keyposes.reduce(jumps, keys)
    tol = plain.max_error / 5
    more = keyposes.reduce(jumps, keys, breakdowns=tol)
    assert more.max_error <= tol < plain.max_error
    assert set(keys) <= set(more.keyframes.tolist())
    assert np.array_equal(np.union1d(keys, more.breakdowns), more.keyframes)
    assert more.breakdowns.size > 0 and "breakdowns" in more.summary()
    assert keyposes.reduce(jumps, keys, breakdowns=1e9).breakdowns.size == 0


def test_broken_tangents_fit_at_least_as_well_on_the_channels(jumps):
    keys = np.linspace(0, 2751, 40).astype(int)
    cont = keyposes.reduce(jumps, keys, rotations="euler")
    brok = keyposes.reduce(jumps, keys, tangents="broken", rotations="euler")
    values = cont.animation.motion.copy()
    from keyposes.reduction.rotations import euler_filter, rotation_columns

    for _j, cols, axes in rotation_columns(jumps):
        values[:, cols] = euler_filter(axes, jumps.motion[:, cols])
    # Least squares per segment can only lower the channel misfit (not always pose error).
    miss_c = ((cont.reconstructed.motion - values) ** 2).sum()
    miss_b = ((brok.reconstructed.motion - values) ** 2).sum()
    assert miss_b <= miss_c * (1 + 1e-9)


def test_gimbal_lock_is_reported(rng):
    n = 60
    motion = smooth_motion(n, rng) * 0.2
    # The spine's middle (X) angle sweeps through 90 degrees while Z and Y swing fast.
    motion[:, 7] = np.linspace(60, 120, n)
    motion[:, 6] = 80 * np.sin(np.arange(n) * 0.4)
    motion[:, 8] = -80 * np.sin(np.arange(n) * 0.4)
    anim = chain(motion)
    with pytest.warns(GimbalLockWarning, match="joint 'Spine': its ZXY Euler channels are "
                                               "within 10 degrees of gimbal lock"):
        red = keyposes.reduce(anim, [0, 30, 59], rotations="euler")
    names = [g[0] for g in red.gimbal]
    assert names == ["Spine"]
    assert red.gimbal[0][1].min() >= 20 and red.gimbal[0][1].max() <= 40
    with warnings.catch_warnings():  # every frame a key: nothing missed, nothing said
        warnings.simplefilter("error", GimbalLockWarning)
        keyposes.reduce(anim, np.arange(n), rotations="euler")
        # Quaternion curves (the default) do not lock: nothing to say, and a closer fit.
        quat = keyposes.reduce(anim, [0, 30, 59])
    assert quat.gimbal == () and quat.max_error < red.max_error


@pytest.mark.parametrize(("keys", "error", "match"), [
    ([0], ValueError, "at least 2 frames"),
    ([0, 30, 20, 59], ValueError, "out of order"),
    ([0, 20, 20, 59], ValueError, "repeated"),
    ([0, 60], ValueError, r"frames of the take, 0\.\.59; got 60"),
    ([0, 1.5], ValueError, "whole frame numbers"),  # a fraction: DEVELOPING.md
])
def test_bad_keyframes(keys, error, match, rng):
    with pytest.raises(error, match=match):
        keyposes.reduce(chain(smooth_motion(60, rng)), keys)


def test_bad_arguments(rng):
    anim = chain(smooth_motion(20, rng))
    with pytest.raises(TypeError, match="animation must be an Animation"):
        keyposes.reduce(np.zeros((20, 12)), [0, 19])
    with pytest.raises(ValueError, match="tangents must be 'continuous', 'broken' or 'linear'"):
        keyposes.reduce(anim, [0, 19], tangents="auto")
    with pytest.raises(ValueError, match=r"rotations must be one of \('quaternion', "
                                         r"'euler'\), got 'matrix'"):
        keyposes.reduce(anim, [0, 19], rotations="matrix")
    with pytest.raises(ValueError, match="breakdowns must be a finite number >= 0"):
        keyposes.reduce(anim, [0, 19], breakdowns=-1.0)
    with pytest.raises(TypeError, match="breakdowns must be a real number"):
        keyposes.reduce(anim, [0, 19], breakdowns="1%")


HANG = """
import sys, warnings
import numpy as np
import keyposes
sys.path.insert(0, {tests!r})
from test_reduce import chain, wrapped_spin
anim = chain(wrapped_spin(120))
for tol in (0.0, 1e-300):
    with warnings.catch_warnings(record=True) as said:
        warnings.simplefilter("always")
        red = keyposes.reduce(anim, [0, 50, 119], breakdowns=tol)
    free = np.setdiff1d(red.frames, red.keyframes) - red.frames[0]
    print(red.keyframes.size, red.max_error > tol, bool((red.frame_errors[free] <= tol).all()),
          [w.category.__name__ for w in said if "below what the arithmetic" in str(w.message)])
"""


def wrapped_spin(n):
    """Three joints spinning steadily, angles wrapped into -180..180 as exporters write them:
    forward kinematics of the unwrapped angles differs from the file's by ~1e-14."""
    motion = np.zeros((n, 12))
    motion[:, [3, 6, 9]] = np.arange(n)[:, None] * [7.0, 5.3, -9.1] + [0.3, 0.1, 0.7]
    motion[:, [3, 6, 9]] = (motion[:, [3, 6, 9]] + 180.0) % 360.0 - 180.0
    return motion


def test_a_tolerance_below_rounding_ends_with_every_frame_a_key():
    # Issue 24: breakdowns=0 (and --max-error 0) never ended: keys' own ~1e-14 residue kept
    # picking frames that were keys already. The pass now leaves keys out and says so. The
    # subprocess's timeout only guards the suite against the old hang.
    import subprocess
    import sys
    from pathlib import Path

    anim = chain(wrapped_spin(120))
    assert keyposes.reduce(anim, np.arange(120)).max_error > 0  # the residue exists here
    code = HANG.format(tests=str(Path(__file__).parent))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    # Frames rebuilt exactly need no key; all others become keys, the frames left over the
    # tolerance are keys, and the warning says so.
    for line in out.stdout.strip().splitlines():
        n_keys, rest = line.split(maxsplit=1)
        assert 100 < int(n_keys) <= 120 and rest == "True True ['BreakdownWarning']"


def test_euler_curves_do_not_flip_where_the_file_does(rng):
    # An exporter writing the other Euler solution of the same rotation on some frames
    # ((a, b, c) -> (a + 180, 180 - b, c + 180), here across b = 90): the Euler filter keeps
    # one solution, so the keys do not swing through the flip.
    n = 60
    motion = smooth_motion(n, rng) * 0.3
    motion[:, 7] = np.linspace(70, 85, n)  # the spine's middle angle, below the lock
    flipped = motion.copy()
    a, b, c = flipped[20:40, 6], flipped[20:40, 7], flipped[20:40, 8]
    flipped[20:40, 6:9] = np.column_stack([a + 180, 180 - b, c + 180])
    flipped[:, 6:9] = (flipped[:, 6:9] + 180) % 360 - 180
    smooth, jumpy = chain(motion), chain(flipped)
    np.testing.assert_allclose(jumpy.positions, smooth.positions, atol=1e-9)  # same poses
    keys = [0, 15, 30, 45, 59]
    for rotations in ("euler", "quaternion"):
        want = keyposes.reduce(smooth, keys, rotations=rotations)
        got = keyposes.reduce(jumpy, keys, rotations=rotations)
        np.testing.assert_allclose(got.errors, want.errors, atol=1e-9)
        assert np.abs(np.diff(got.curves.values[:, 6:9], axis=0)).max() < 60
    from keyposes.reduction.rotations import euler_filter

    np.testing.assert_allclose(euler_filter("ZXY", flipped[:, 6:9]), motion[:, 6:9],
                               atol=1e-9)


def test_linear_keys_play_back_what_the_skeleton_error_scores(jumps):
    # With linear tangents reduce lerps the root and slerps every joint's local rotation:
    # the playback skeleton_error_table scores. One interval's playback depends on its two
    # keys only, so the minimax DP on that table is exact for the reduction's own error:
    # the largest frame error (all joints together, as the table's joints="norm") is C_k.
    anim = jumps.with_motion(jumps.motion[300:500])
    sel = keyposes.salient_poses(keyposes.skeleton_error_table(anim))
    for k in (3, 8, 20):
        red = keyposes.reduce(anim, sel.keyframes(k), tangents="linear")
        frame_norm = np.sqrt((red.errors**2).sum(axis=1))
        assert frame_norm.max() == pytest.approx(sel.error(k), rel=1e-9, abs=1e-9)
        assert red.max_error <= sel.error(k) + 1e-9
        assert red.fitted_as == "quaternion rotations, linear tangents"
    # Any other keys play back no better than C_k (the DP's optimum).
    other = np.linspace(0, 199, 8).astype(int)
    red = keyposes.reduce(anim, other, tangents="linear")
    assert np.sqrt((red.errors**2).sum(axis=1)).max() >= sel.error(8) - 1e-9


def odd_chain(motion):
    """chain() with a one-channel spine (Xrotation, a hinge) and a two-channel head
    (Zrotation Xrotation), from a (N, 12) motion (columns 7, 9 and 10 used for them)."""
    n = len(motion)
    text = CHAIN.format(n=n, ft=1 / 30, root="Zrotation Xrotation Yrotation",
                        spine="Zrotation Xrotation Yrotation")
    text = text.replace("CHANNELS 3 Zrotation Xrotation Yrotation\n    JOINT Head",
                        "CHANNELS 1 Xrotation\n    JOINT Head", 1)
    text = text.replace("      CHANNELS 3 Zrotation Xrotation Yrotation",
                        "      CHANNELS 2 Zrotation Xrotation", 1)
    rows = np.column_stack([motion[:, :6], motion[:, 7], motion[:, 9:11]])
    text += "\n".join(" ".join(repr(float(v)) for v in row) for row in rows) + "\n"
    return parse_bvh(text.encode())


def test_rotation_orders_differ_between_joints(rng):
    # Each joint's own channel order, a hinge with one channel and a joint with two (which
    # keeps Euler curves: a quaternion between its keys may be no pose its channels hold).
    motion = smooth_motion(80, rng)
    anim = chain(motion, root="Xrotation Yrotation Zrotation", spine="Yrotation Zrotation "
                 "Xrotation")
    red = keyposes.reduce(anim, [0, 20, 45, 79])
    assert sorted(red.quaternions) == [0, 1, 2]
    f = np.arange(80)
    quats = {j: qc.evaluate(f) / np.linalg.norm(qc.evaluate(f), axis=1, keepdims=True)
             for j, qc in red.quaternions.items()}
    pos = local_fk(anim, red.curves.evaluate(f), quats)
    np.testing.assert_allclose(red.reconstructed.positions, pos, atol=1e-9)
    odd = odd_chain(motion)
    assert odd.channels[1] == ("Xrotation",) and odd.channels[2] == ("Zrotation", "Xrotation")
    red = keyposes.reduce(odd, [0, 20, 45, 79])
    assert sorted(red.quaternions) == [0, 1]  # the two-channel head keeps Euler curves
    hinge = red.reconstructed.motion[:, 6]  # the hinge's channel, rebuilt from its quaternion
    q = red.quaternions[1].evaluate(f)
    angle = 2 * np.arctan2(q[:, 0], q[:, 3])  # about x only: the hinge stays a hinge
    assert np.abs(q[:, 1:3]).max() < 1e-12
    np.testing.assert_allclose(np.cos(np.deg2rad(hinge)), np.cos(angle), atol=1e-12)
    np.testing.assert_allclose(np.sin(np.deg2rad(hinge)), np.sin(angle), atol=1e-12)
    np.testing.assert_allclose(red.reconstructed.motion[:, 7:9], red.curves.evaluate(f)[:, 7:9],
                               atol=1e-12)


def test_two_keys_next_to_each_other(rng):
    # The shortest take a reduction covers: two frames, both keys (nothing to fit between).
    anim = chain(smooth_motion(2, rng))
    red = keyposes.reduce(anim, [0, 1])
    assert red.max_error < 1e-9 and red.keyframes.tolist() == [0, 1]
