"""Reduce an object's action to the chosen keyframes, as a new action with fitted Bezier keys.

Each F-curve of the object's action (its assigned slot) is sampled at every frame of the
analyzed range, ``keyposes.fit_keys`` fits a cubic through the samples at the keyframes with
least-squares tangents, and the copy of the action gets exactly those keys: Bezier, with
handles at a third of the neighbouring interval (a Hermite segment with slopes m_a, m_b is
the Bezier with inner points (a + h/3, y_a + m_a h/3), (b - h/3, y_b - m_b h/3)), so Blender
plays back the fitted curve itself. F-curve modifiers are baked in: the samples include
them, so the copy's curves have none.

The object gets the copy; the action it played before gets a fake user, and so does the
action reduced (the one the analysis saw), so that neither is lost when the file is saved
(Blender does not save an action without users) and each stays in the Action editor's list.
Reducing again fits the analyzed action again (not the previous reduction) and keeps the
previous reduction the same way.
"""

from __future__ import annotations

import numpy as np

SUFFIX = ".keyposes"
TANGENTS = ("CONTINUOUS", "BROKEN")
ROTATIONS = ("QUATERNION", "EULER")


def object_fcurves(obj, action=None):
    """The action to reduce (`action`, else the object's assigned one), the slot of it the
    object plays (by identifier), and that slot's F-curves; ValueError if there are none."""
    from bpy_extras import anim_utils

    ad = obj.animation_data
    if action is None:
        action = None if ad is None else ad.action
    if action is None or ad is None:
        raise ValueError(f"{obj.name!r} has no action to reduce (constraints, drivers and "
                         "NLA strips are analyzed, but only an assigned action is reduced)")
    slot = ad.action_slot if ad.action is action else None
    if slot is None:
        identifier = None if ad.action_slot is None else ad.action_slot.identifier
        slot = action.slots.get(identifier) if identifier else None
        if slot is None and len(action.slots) == 1:
            slot = action.slots[0]
    bag = None if slot is None else anim_utils.action_get_channelbag_for_slot(action, slot)
    if bag is None or len(bag.fcurves) == 0:
        raise ValueError(f"action {action.name!r} has no F-curves for {obj.name!r}")
    return action, slot, bag.fcurves


def sample_fcurves(fcurves, first: int, last: int) -> np.ndarray:
    """Values (N, C) of each F-curve at the frames first..last (modifiers included)."""
    frames = range(first, last + 1)
    return np.array([[fc.evaluate(f) for fc in fcurves] for f in frames], dtype=np.float64)


def reduce_action(obj, keyframes, *, tangents="BROKEN", rotations="QUATERNION",
                  source=None, fps=24.0, refine=0):
    """Give `obj` a new action keyed at `keyframes` (scene frames, increasing): `source` (the
    analyzed action; default the object's own) fitted at them. Returns (new action, the
    KeyCurves of its F-curves, the keyposes Reduction or None). The source and the action
    the object played stay in the file, unchanged, each with a fake user.

    ``rotations="QUATERNION"`` (an armature): ``keyposes.reduce`` fits the keyed bones'
    rotations as quaternion curves and their locations (``skeleton.Rig``), the bones switch
    to QUATERNION mode and get rotation_quaternion F-curves in place of their Euler ones;
    every other F-curve is fitted on its own. ``"EULER"``: every F-curve on its own, the
    bones' rotation modes as they were.

    ``refine`` > 0 (quaternion bones, broken tangents; ``keyposes.reduce``'s ``refine``):
    each inner key may move up to that many frames to where the bones play closest, as
    ``keyposes reduce`` does by default; every F-curve is then keyed at the moved frames.
    """
    import keyposes

    if tangents not in TANGENTS:
        raise ValueError(f"tangents must be one of {', '.join(TANGENTS)}, got {tangents!r}")
    if rotations not in ROTATIONS:
        raise ValueError(f"rotations must be one of {', '.join(ROTATIONS)}, got {rotations!r}")
    keyframes = np.asarray(keyframes, dtype=np.int64)
    if keyframes.size < 2:
        raise ValueError(f"keyframes must be at least 2, got {keyframes.size}: select "
                         "keyframes first")
    action, slot, fcurves = object_fcurves(obj, source)
    first, last = int(keyframes[0]), int(keyframes[-1])
    values = sample_fcurves(fcurves, first, last)
    reduction, rig = None, None
    if rotations == "QUATERNION" and obj.type == "ARMATURE":
        from . import skeleton

        rig = skeleton.Rig(obj, fcurves)
        if rig.turned:
            reduction = keyposes.reduce(rig.animation(values, fps), keyframes - first,
                                        tangents=tangents.lower(), rotations="quaternion",
                                        refine=refine if tangents == "BROKEN" else 0)
            keyframes = reduction.keyframes + first  # where the refinement moved them
    fit = keyposes.fit_keys(values, keyframes - first, tangents=tangents.lower(),
                            first_frame=first)
    curves = {(fc.data_path, fc.array_index): _channel(fit, c) for c, fc in enumerate(fcurves)}
    if reduction is not None:
        for path in rig.replaced_paths():
            curves.pop(path, None)
        curves.update(rig.keyed_curves(reduction, first))
    new = _write(obj, action, slot, curves, tangents)
    if reduction is not None:
        for j in rig.turned:
            rig.bones[j].rotation_mode = "QUATERNION"
    return new, curves, reduction


def _channel(curves, c):
    """Channel `c` of KeyCurves `curves`, as KeyCurves of one channel."""
    from keyposes import KeyCurves

    return KeyCurves(curves.frames, curves.values[:, c:c + 1], curves.in_slopes[:, c:c + 1],
                     curves.out_slopes[:, c:c + 1], curves.tangents)


def _write(obj, action, slot, curves, tangents):
    """A copy of `action` whose F-curves of `slot` are exactly `curves` ((data_path, index)
    -> KeyCurves of one channel), assigned to `obj`; the replaced actions get a fake user."""
    from bpy_extras import anim_utils

    ad = obj.animation_data
    new = action.copy()
    new.name = _free_name(action.name)
    slot = new.slots.get(slot.identifier)
    bag = anim_utils.action_get_channelbag_for_slot(new, slot)
    handle = "ALIGNED" if tangents == "CONTINUOUS" else "FREE"
    for fc in list(bag.fcurves):
        if (fc.data_path, fc.array_index) not in curves:
            bag.fcurves.remove(fc)
    have = {(fc.data_path, fc.array_index): fc for fc in bag.fcurves}
    for (path, index), curve in curves.items():
        fc = have.get((path, index))
        if fc is None:
            fc = bag.fcurves.new(path, index=index)
            group = path.split('"')[1] if path.startswith('pose.bones["') else None
            if group is not None:
                fc.group = bag.groups.get(group) or bag.groups.new(group)
        for modifier in list(fc.modifiers):  # the samples, hence the fit, include them
            fc.modifiers.remove(modifier)
        _key(fc, curve, handle)
    for kept in (action, ad.action):
        if kept is not None:
            kept.use_fake_user = True
    ad.action = new
    ad.action_slot = slot
    return new


def _key(fc, curve, handle):
    """Key F-curve `fc` with the one-channel KeyCurves `curve`: Bezier keys, handles at a
    third of the neighbouring interval."""
    left, right = curve.bezier_handles()
    fc.keyframe_points.clear()
    fc.keyframe_points.add(curve.n_keys)
    for p in fc.keyframe_points:
        p.interpolation = "BEZIER"
        p.handle_left_type = p.handle_right_type = handle
    co = np.column_stack([curve.frames, curve.values[:, 0]])
    fc.keyframe_points.foreach_set("co", co.astype(np.float32).ravel())
    fc.keyframe_points.foreach_set("handle_left", left[:, 0].astype(np.float32).ravel())
    fc.keyframe_points.foreach_set("handle_right", right[:, 0].astype(np.float32).ravel())
    fc.update()


def _free_name(name: str) -> str:
    import bpy

    base = name if name.endswith(SUFFIX) else name + SUFFIX
    candidate, i = base, 1
    while candidate in bpy.data.actions:
        i += 1
        candidate = f"{base}.{i}"
    return candidate
