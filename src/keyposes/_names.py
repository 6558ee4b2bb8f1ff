"""Joint names across the usual naming schemes: which side of the body a joint is on, and
which joints are the feet and hands.

One place for the conventions, read by the events (feet, hands) and the pictures (left and
right): CMU's ``LeftToeBase``, Mixamo's ``mixamorig:LeftToeBase``, ``LeftToes``, Blender's
``foot.L``, Unreal's ``ball_l``, ``l_ankle``, ``LHipJoint``.
"""

from __future__ import annotations

import re

# A side at the start of the name, after any namespace ("mixamorig:", "Armature|"):
# "LeftArm", "LHipJoint", "l_wrist", "mixamorig:LeftHand"; not "LowerBack" or "Root".
LEFT = re.compile(r"^(?:.*[:_|])?(?:[Ll]eft|LEFT|L(?=[A-Z_.])|l_)")
RIGHT = re.compile(r"^(?:.*[:_|])?(?:[Rr]ight|RIGHT|R(?=[A-Z_.])|r_)")
# ... or at its end: "foot.L", "ball_l", "Hand_Left", "toe-R".
LEFT_END = re.compile(r"[._\- ](?:[Ll]|[Ll]eft|LEFT)$")
RIGHT_END = re.compile(r"[._\- ](?:[Rr]|[Rr]ight|RIGHT)$")
_SIDE_START = re.compile(r"^(?:[Ll]eft|[Rr]ight|LEFT|RIGHT|[LR](?=[A-Z_.])|[lr]_)[_.\- ]?")
_SIDE_END = re.compile(r"[._\- ](?:[LlRr]|[Ll]eft|[Rr]ight|LEFT|RIGHT)$")

# The body parts the events look for, each as families in order of preference (the first
# family with a joint on either side wins): the toes, else the feet or ankles; the hands,
# else the wrists. Matched against the name without namespace and side, ignoring case.
PARTS = {
    "feet": (("toebase", "toes", "toe", "ball"), ("foot", "ankle")),
    "hands": (("hand",), ("wrist",)),
}


def side(name: str) -> str | None:
    """``"left"``, ``"right"`` or None, from the name's start or end."""
    name = str(name)
    if LEFT.match(name) or LEFT_END.search(name):
        return "left"
    if RIGHT.match(name) or RIGHT_END.search(name):
        return "right"
    return None


def part(name: str) -> str:
    """The name without namespace and side, lower case: "mixamorig:LeftToeBase" ->
    "toebase", "foot.L" -> "foot", "l_ankle" -> "ankle"."""
    bare = re.split(r"[:|]", str(name))[-1]
    bare = _SIDE_END.sub("", _SIDE_START.sub("", bare))
    return bare.strip("_.- ").lower()


def body_part_joints(names, what: str) -> list[str]:
    """The left and right joints of a body part (``"feet"`` or ``"hands"``), by name: the
    first family of :data:`PARTS` present, one joint per side (the first in file order),
    left first; ``[]`` when the names have none."""
    names = [str(n) for n in names]
    for family in PARTS[what]:
        found = {}
        for n in names:
            s = side(n)
            if s is not None and s not in found and part(n) in family:
                found[s] = n
        if found:
            return [found[s] for s in ("left", "right") if s in found]
    return []


def looked_for(what: str) -> str:
    """The names :func:`body_part_joints` accepts, in words (for a warning)."""
    words = " or ".join("/".join(f) for f in PARTS[what])
    return (f"left and right {words} joints (e.g. LeftToeBase, mixamorig:LeftFoot, foot.L, "
            "l_ankle)" if what == "feet" else
            f"left and right {words} joints (e.g. LeftHand, mixamorig:RightHand, hand.L, "
            "r_wrist)")
