"""The Reduce operator in Blender: a reduction checked against the fit, reduced again, to
quaternion curves against keyposes' Reduction, saved and opened again. Run through
in_blender.py (``reduce``)."""

from pathlib import Path

import numpy as np
from blender_scene import import_take, markers, register

try:
    import bpy
except ImportError:  # imported by pytest's doctest collection in the main environment
    bpy = None


def reduce(bvh, k):
    """Analyze, select k keyframes, reduce; compare the new action with the fit."""
    from bpy_extras import anim_utils

    import keyposes

    register()
    k = int(k)
    obj, scene, first_key, last_key = import_take(bvh)
    scene.frame_end = last_key
    original = obj.animation_data.action
    bag = anim_utils.action_get_channelbag_for_slot(original, obj.animation_data.action_slot)
    original_keys = [len(fc.keyframe_points) for fc in bag.fcurves]
    noise = bag.fcurves[0].modifiers.new("NOISE")  # baked into the reduced curve, once
    noise.scale, noise.strength = 20.0, 2.0
    bpy.ops.keyposes.analyze(step=4)
    bpy.ops.keyposes.select_keyframes(k=k)
    keyframes = [m[1] for m in markers(scene, "KF")]
    first, last = keyframes[0], keyframes[-1]
    frames = np.arange(first, last + 1)
    values = np.array([[fc.evaluate(f) for fc in bag.fcurves] for f in frames])
    expected = keyposes.fit_keys(values, np.asarray(keyframes) - first,
                                 first_frame=first).evaluate(frames)
    bpy.ops.keyposes.reduce(tangents="CONTINUOUS", rotations="EULER")

    new = obj.animation_data.action
    new_bag = anim_utils.action_get_channelbag_for_slot(new, obj.animation_data.action_slot)
    played = np.array([[fc.evaluate(f) for fc in new_bag.fcurves] for f in frames])
    # Blender's own evaluation of the object (depsgraph), every 7th frame.
    sampled = frames[::7]
    evaluated = np.empty((sampled.size, len(new_bag.fcurves)))
    for i, f in enumerate(sampled):
        scene.frame_set(int(f))
        ev = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
        for c, fc in enumerate(new_bag.fcurves):
            evaluated[i, c] = ev.path_resolve(fc.data_path)[fc.array_index]
    # Relative to each channel's range, floored at 1e-3 (radians or scene units): channels
    # that hardly move compare at float32 rounding, not at that of their tiny range.
    scale = np.maximum(np.ptp(values, axis=0), 1e-3)
    worst = int(np.argmax((np.abs(played - expected) / scale).max(axis=0)))
    out = {
        "keyframes": keyframes,
        "original_name": original.name,
        "new_name": new.name,
        "original_still_there": original.name in bpy.data.actions,
        "original_keys_before": original_keys,
        "original_keys_after": [len(fc.keyframe_points) for fc in bag.fcurves],
        "n_channels": [len(bag.fcurves), len(new_bag.fcurves)],
        "new_keys": [len(fc.keyframe_points) for fc in new_bag.fcurves],
        "new_key_frames": sorted({round(p.co[0], 3) for fc in new_bag.fcurves
                                  for p in fc.keyframe_points}),
        "modifiers": [len(bag.fcurves[0].modifiers),
                      sum(len(fc.modifiers) for fc in new_bag.fcurves)],
        "interpolation": sorted({p.interpolation for fc in new_bag.fcurves
                                 for p in fc.keyframe_points}),
        "worst_channel": [new_bag.fcurves[worst].data_path, new_bag.fcurves[worst].array_index,
                          float(np.ptp(values[:, worst]))],
        "fcurve_vs_fit": float((np.abs(played - expected) / scale).max()),
        "depsgraph_vs_fit": float((np.abs(evaluated - expected[::7]) / scale).max()),
        "fit_vs_original": float((np.abs(expected - values) / scale).max()),
    }
    return out | _reduce_again_save_and_reopen(obj, scene, bag, k + 4)


def _reduce_again_save_and_reopen(obj, scene, bag, k):
    """A second reduction (k keys), then the file saved and opened again: what it holds."""
    from bpy_extras import anim_utils

    first_reduction = obj.animation_data.action
    bpy.ops.keyposes.select_keyframes(k=k)
    frames = [item.frame for item in scene.keyposes.keyframes]
    bpy.ops.keyposes.reduce(tangents="BROKEN", rotations="EULER")
    second = obj.animation_data.action
    second_bag = anim_utils.action_get_channelbag_for_slot(second,
                                                           obj.animation_data.action_slot)
    first_bag = anim_utils.action_get_channelbag_for_slot(first_reduction,
                                                          obj.animation_data.action_slot)
    # The keys' values: the original's (the analyzed action), not the first reduction's.
    keyed = np.array([[p.co[1] for p in fc.keyframe_points] for fc in second_bag.fcurves])
    original = np.array([[fc.evaluate(f) for f in frames] for fc in bag.fcurves])
    first = np.array([[fc.evaluate(f) for f in frames] for fc in first_bag.fcurves])
    scale = np.maximum(np.ptp(original, axis=1, keepdims=True), 1e-3)
    out = _reduce_to_quaternions(obj, scene, bag, k + 2)
    name, names = obj.name, (first_reduction.name, second.name, out["third_name"])
    path = str(Path.cwd() / "reduced.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.open_mainfile(filepath=path)
    reopened = {}
    for action in bpy.data.actions:
        slot = action.slots[0]
        fcurves = anim_utils.action_get_channelbag_for_slot(action, slot).fcurves
        reopened[action.name] = {"keys": sorted({len(fc.keyframe_points) for fc in fcurves}),
                                 "users": action.users, "fake_user": action.use_fake_user}
    played = bpy.data.objects[name].animation_data.action.name
    return out | {"second_keyframes": frames, "second_name": names[1],
            "first_reduction_name": names[0],
            "second_vs_original": float((np.abs(keyed - original) / scale).max()),
            "second_vs_first_reduction": float((np.abs(keyed - first) / scale).max()),
            "reopened": reopened, "reopened_plays": played}


def _heads(obj, scene, frames):
    """(M, J, 3): the pose bones' heads (armature space) at `frames`, as Blender plays them."""
    out = np.empty((len(frames), len(obj.pose.bones), 3))
    heads = np.empty(len(obj.pose.bones) * 3, dtype=np.float32)
    for i, f in enumerate(frames):
        scene.frame_set(int(f))
        obj.pose.bones.foreach_get("head", heads)
        out[i] = heads.reshape(-1, 3)
    return out


def _reduce_to_quaternions(obj, scene, bag, k):
    """Reduce to k keys with quaternion rotations: Blender's bones against keyposes'
    Reduction (of the armature as a keyposes Animation), frame by frame."""
    from bpy_extras import anim_utils
    from keyposes_blender import reduction, skeleton

    import keyposes
    from keyposes import _defaults

    bpy.ops.keyposes.select_keyframes(k=k)
    keys = np.array([item.frame for item in scene.keyposes.keyframes])
    first, last = int(keys[0]), int(keys[-1])
    rig = skeleton.Rig(obj, bag.fcurves)
    values = reduction.sample_fcurves(bag.fcurves, first, last)
    anim = rig.animation(values, scene.render.fps)
    frames = np.arange(first, last + 1, 3)
    order = [obj.pose.bones.find(name) for name in rig.names]
    playing = obj.animation_data.action
    obj.animation_data.action = scene.keyposes.action  # the original, for a moment
    original = _heads(obj, scene, frames)[:, order]
    obj.animation_data.action = playing
    bpy.ops.keyposes.reduce(rotations="QUATERNION")  # refines by default, as the CLI
    played = _heads(obj, scene, frames)[:, order]
    red = keyposes.reduce(anim, keys - first, rotations="quaternion",
                          refine=_defaults.REDUCE_REFINE)
    new = obj.animation_data.action
    new_bag = anim_utils.action_get_channelbag_for_slot(new, obj.animation_data.action_slot)
    size = anim.size()
    turned = [rig.names[j] for j in rig.turned]
    paths = {(fc.data_path.split('"')[1], fc.data_path.rsplit(".", 1)[1])
             for fc in new_bag.fcurves}
    return {
        "third_name": new.name,
        "third_keyframes": keys.tolist(),
        "n_turned": len(turned), "n_bones": len(rig.names),
        "modes": sorted({obj.pose.bones[n].rotation_mode for n in turned}),
        "euler_left": sorted(n for n in turned if (n, "rotation_euler") in paths),
        "quaternion_keys": sorted({len(fc.keyframe_points) for fc in new_bag.fcurves
                                   if fc.data_path.endswith("rotation_quaternion")}),
        "refined_keyframes": (red.keyframes + first).tolist(), "moved": red.moved,
        "third_key_frames": sorted({round(p.co[0]) for fc in new_bag.fcurves
                                    for p in fc.keyframe_points}),
        "n_quaternion_curves": sum(fc.data_path.endswith("rotation_quaternion")
                                   for fc in new_bag.fcurves),
        # relative to the figure's height
        "animation_vs_blender": float(np.abs(anim.positions[frames - first] - original).max()
                                      / size),
        "played_vs_reduction": float(np.abs(red.reconstructed.positions[frames - first]
                                            - played).max() / size),
        "played_vs_original": float(np.abs(played - original).max() / size),
        "reduction_max_error": red.max_error / size,
    }
