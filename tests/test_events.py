"""detect_events on synthetic motion with known events; event_scores and speed_minima."""

from types import SimpleNamespace

import numpy as np
import pytest

import keyposes


def _take(P, names, fps=60.0, size=10.0):
    return SimpleNamespace(positions=P, names=tuple(names), frame_time=1.0 / fps,
                           size=lambda: size)


def test_contacts_and_liftoffs_of_a_stepping_foot():
    fps = 60
    t = np.arange(240) / fps
    # the foot is down for 0.5 s, lifts off for a 0.5 s swing (a half sine, 3 high), repeat
    phase = t % 1.0
    up = np.where(phase >= 0.5, 3.0 * np.sin(np.pi * (phase - 0.5) / 0.5), 0.0)
    x = np.where(phase >= 0.5, 5 * (phase - 0.5) / 0.5, 0.0) + 5 * np.floor(t)
    foot = np.column_stack([x, up, 0 * t])
    root = foot + [0.0, 8.0, 0.0]
    hand = root + [0, 2, 0]
    take = _take(np.stack([root, foot, hand], axis=1), ["Hips", "LeftFoot", "LeftHand"])
    ev = keyposes.detect_events(take, feet=["LeftFoot"], hands=["LeftHand"])
    assert np.all(np.abs(ev["liftoff"] - np.array([30, 90, 150, 210])[:, None]).min(1) <= 3)
    assert np.all(np.abs(ev["contact"] - np.array([60, 120, 180])[:, None]).min(1) <= 3)
    assert ev["liftoff"].size == 4 and ev["contact"].size == 3
    # the root follows the foot: apexes mid-swing
    assert np.all(np.abs(ev["apex"] - np.array([45, 105, 165, 225])[:, None]).min(1) <= 2)
    assert set(ev) == {"contact", "liftoff", "apex", "lowest", "hand_stop", "all"}


def test_detect_events_bad_joint_names():
    anim = keyposes.sample("jumps")
    with pytest.raises(ValueError, match="feet must name a joint of the animation, got 'LeftFot'"):
        keyposes.detect_events(anim, feet=["LeftFot"])
    with pytest.raises(ValueError, match="hands must be joint indices in 0..30, got 99"):
        keyposes.detect_events(anim, hands=[99])
    with pytest.raises(ValueError, match="up must be 0, 1 or 2"):
        keyposes.detect_events(anim, up=3)


def test_event_scores():
    assert keyposes.event_scores([10, 50, 90], [12, 48, 200, 300], 3) == (2 / 3, 0.5)
    # one-to-one: two frames near one event count once
    assert keyposes.event_scores([10, 11], [10], 2) == (0.5, 1.0)
    # as many pairs as possible: 10-11 and 12-13, not 12-11 alone
    assert keyposes.event_scores([10, 12], [11, 13], 1) == (1.0, 1.0)
    assert keyposes.event_scores([5], [9], 4) == (1.0, 1.0)
    assert keyposes.event_scores([5], [10], 4) == (0.0, 0.0)
    with pytest.raises(ValueError, match="must not be empty"):
        keyposes.event_scores([], [1], 2)
    with pytest.raises(ValueError, match="tolerance must be a finite number"):
        keyposes.event_scores([1], [1], -1)


def test_speed_minima():
    t = np.linspace(0, 4 * np.pi, 200)
    X = np.column_stack([np.sin(t), 0 * t])
    assert sorted(keyposes.speed_minima(X, 4).tolist()) == [25, 75, 124, 174]
    with pytest.raises(ValueError, match="positions must be a 2-D array"):
        keyposes.speed_minima(t)


@pytest.mark.parametrize("kw, error, words", [
    ({"n": -1}, ValueError, "n must be an integer >= 0, got -1"),  # was: all but the last
    ({"n": 2.0}, TypeError, "n must be an integer"),
    ({"smooth": -3.0}, ValueError, "smooth must be a finite number >= 0"),
    ({"smooth": float("nan")}, ValueError, "smooth must be a finite number >= 0"),
    ({"smooth": float("inf")}, ValueError, "smooth must be a finite number >= 0"),
    ({"smooth": "1"}, TypeError, "smooth must be a real number"),
    ({"positions": np.full((20, 2), np.nan)}, ValueError, "positions must be finite"),  # was []
    ({"positions": np.zeros((1, 2))}, ValueError, "positions must have at least 2 frames"),
    ({"positions": np.zeros((0, 2))}, ValueError, "positions is empty"),
])
def test_speed_minima_refuses_bad_arguments_by_name(kw, error, words):
    t = np.linspace(0, 4 * np.pi, 60)
    kw = {"positions": np.column_stack([np.sin(t), t]), **kw}
    with pytest.raises(error, match=words):
        keyposes.speed_minima(**kw)
    assert keyposes.speed_minima(np.column_stack([np.sin(t), t]), 0).size == 0


def _renamed(anim, rename):
    import dataclasses

    return dataclasses.replace(anim, names=tuple(rename.get(n, n) for n in anim.names))


@pytest.mark.parametrize(("scheme", "rename"), [
    ("mixamo", lambda n: f"mixamorig:{n}"),
    ("toes", lambda n: n.replace("ToeBase", "Toes")),
    ("blender", lambda n: (n[4:].lower() + ".L" if n.startswith("Left") else
                           n[5:].lower() + ".R" if n.startswith("Right") else n)),
    ("unreal", lambda n: (n.replace("ToeBase", "ball")[4:].lower() + "_l"
                          if n.startswith("Left") else
                          n.replace("ToeBase", "ball")[5:].lower() + "_r"
                          if n.startswith("Right") else n)),
])
def test_default_feet_and_hands_in_other_naming_schemes(scheme, rename):
    """Mixamo's mixamorig:LeftToeBase, LeftToes, Blender's foot.L, Unreal's ball_l find the
    same contacts and hand stops as CMU's names (main found none, without a word)."""
    import warnings

    anim = keyposes.sample("jumps")
    cmu = keyposes.detect_events(anim)
    assert cmu["contact"].size and cmu["hand_stop"].size
    other = _renamed(anim, {n: rename(n) for n in anim.names})
    assert set(other.names) != set(anim.names)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ev = keyposes.detect_events(other)
    for kind in cmu:
        np.testing.assert_array_equal(ev[kind], cmu[kind], err_msg=f"{scheme}: {kind}")


def test_default_feet_are_the_ankles_when_there_are_no_toes():
    anim = keyposes.sample("jumps")
    ankles = _renamed(anim, {"LeftFoot": "l_ankle", "RightFoot": "r_ankle",
                             "LeftToeBase": "LeftTip", "RightToeBase": "RightTip"})
    ev = keyposes.detect_events(ankles)
    by_hand = keyposes.detect_events(anim, feet=["LeftFoot", "RightFoot"])
    assert ev["contact"].size
    np.testing.assert_array_equal(ev["contact"], by_hand["contact"])
    np.testing.assert_array_equal(ev["liftoff"], by_hand["liftoff"])


def test_no_feet_or_hands_found_is_said():
    anim = keyposes.sample("jumps")
    blank = _renamed(anim, {n: f"joint{i}" for i, n in enumerate(anim.names)})
    import warnings

    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        ev = keyposes.detect_events(blank)
    said = sorted(str(w.message) for w in rec)
    assert len(said) == 2
    assert said[0].startswith("detect_events found no feet: it looked for left and right "
                              "toebase/toes/toe/ball or foot/ankle joints")
    assert said[1].startswith("detect_events found no hands: it looked for left and right "
                              "hand or wrist joints")
    assert "'joint0', 'joint1'" in said[0] and "pass feet=[...]" in said[0]
    assert ev["contact"].size == 0 and ev["hand_stop"].size == 0
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        keyposes.detect_events(blank, feet=[], hands=[])  # none asked for: no warning


@pytest.mark.parametrize("bad", [np.zeros((10, 3)), None, "walk.bvh"])
def test_detect_events_on_what_is_not_an_animation(bad):
    with pytest.raises(TypeError, match=r"anim must be an Animation \(from keyposes.load_bvh\)"):
        keyposes.detect_events(bad)


def test_detect_events_on_positions_of_the_wrong_shape():
    take = _take(np.zeros((10, 2, 2)), ["Hips", "LeftFoot"])
    with pytest.raises(ValueError, match=r"anim.positions must have shape \(N, 2, 3\)"):
        keyposes.detect_events(take)


@pytest.mark.parametrize(("names", "feet", "hands"), [
    (["Hips", "LeftFoot", "LeftToeBase", "RightFoot", "RightToeBase", "LeftHand",
      "LeftHandIndex1", "RightHand"], ["LeftToeBase", "RightToeBase"], ["LeftHand", "RightHand"]),
    (["mixamorig:Hips", "mixamorig:LeftFoot", "mixamorig:LeftToeBase", "mixamorig:LeftToe_End",
      "mixamorig:RightHand"], ["mixamorig:LeftToeBase"], ["mixamorig:RightHand"]),
    (["root", "foot.L", "foot.R", "hand.L", "hand.R", "toe.R"], ["toe.R"], ["hand.L", "hand.R"]),
    (["pelvis", "l_ankle", "r_ankle", "l_wrist", "r_wrist"], ["l_ankle", "r_ankle"],
     ["l_wrist", "r_wrist"]),
    (["Root", "LowerBack", "Spine", "Head", "Leftover"], [], []),
])
def test_body_part_joints_by_name(names, feet, hands):
    from keyposes._names import body_part_joints

    assert body_part_joints(names, "feet") == feet
    assert body_part_joints(names, "hands") == hands
