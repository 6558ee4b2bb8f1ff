"""Blender's Decimate on a take's action, measured like bench_reduce (benchmark only).

    /path/to/bpy-python benchmarks/peer_decimate.py TAKE.bvh OUT.npz [KEEP ...]
    /path/to/bpy-python benchmarks/peer_decimate.py TAKE.bvh OUT.npz --error [ERROR ...]

Runs inside the bpy 4.5 module (not keyposes' environment): imports the BVH with Blender's
importer, records every bone head at every frame (the original), then for each ratio
restores the action, runs ``bpy.ops.graph.decimate(mode="RATIO", factor=1 - KEEP)`` (the
factor is the fraction of keys to remove; KEEP defaults to 2, 5, 10, 20%), or with
``--error`` ``mode="ERROR", remove_error_margin=ERROR`` (each F-curve's own tolerance, in
its units: degrees and file units; defaults 0.003, 0.01, 0.03, 0.1), on all its
F-curves (headless: a window area switched to the Graph Editor, ``temp_override``,
``dopesheet.show_only_selected = False``) and records the heads again and the keys left
(summed over F-curves). bench_reduce.py --decimate reads OUT.npz. Distances do not depend on
Blender's axes, so its errors compare with keyposes' in file units.
"""

import os
import sys
import traceback

import numpy as np

try:
    import bpy
except ImportError:  # collected by pytest's doctests in keyposes' environment
    bpy = None


def heads(arm, scene, frames):
    out = np.zeros((len(frames), len(arm.pose.bones), 3))
    for i, f in enumerate(frames):
        scene.frame_set(int(f))
        ev = arm.evaluated_get(bpy.context.evaluated_depsgraph_get())
        for j, b in enumerate(ev.pose.bones):
            out[i, j] = (ev.matrix_world @ b.head)[:]
    return out


def main(bvh, dest, ratios, mode="RATIO"):
    bpy.ops.wm.read_factory_settings(use_empty=False)
    scene = bpy.context.scene
    bpy.ops.import_anim.bvh(filepath=bvh, update_scene_duration=True, update_scene_fps=True)
    arm = bpy.context.active_object
    action = arm.animation_data.action
    first, last = (int(x) for x in action.frame_range)
    frames = np.arange(first, last + 1)
    original = heads(arm, scene, frames)
    window = bpy.context.window_manager.windows[0]
    area = next(a for a in window.screen.areas if a.type == "DOPESHEET_EDITOR")
    area.type = "GRAPH_EDITOR"
    region = next(r for r in area.regions if r.type == "WINDOW")
    area.spaces.active.dopesheet.show_only_selected = False
    results = []
    for ratio in ratios:
        work = action.copy()
        arm.animation_data.action = work
        for fc in work.fcurves:
            fc.select = True
            for kp in fc.keyframe_points:
                kp.select_control_point = True
        with bpy.context.temp_override(window=window, area=area, region=region,
                                       active_object=arm, object=arm):
            if mode == "RATIO":
                bpy.ops.graph.decimate(mode="RATIO", factor=1.0 - float(ratio))
            else:
                bpy.ops.graph.decimate(mode="ERROR", remove_error_margin=float(ratio))
        keys = sum(len(fc.keyframe_points) for fc in work.fcurves)
        results.append((ratio, keys, len(work.fcurves), heads(arm, scene, frames)))
        arm.animation_data.action = action
        bpy.data.actions.remove(work)
    np.savez(dest, mode=mode, names=np.array([b.name for b in arm.pose.bones]), original=original,
             ratios=np.array([r[0] for r in results]), keys=np.array([r[1] for r in results]),
             n_fcurves=np.array([r[2] for r in results]),
             decimated=np.stack([r[3] for r in results]))


if __name__ == "__main__":
    code = 0
    try:
        error = "--error" in sys.argv[3:]
        values = [float(r) for r in sys.argv[3:] if r != "--error"]
        defaults = [0.003, 0.01, 0.03, 0.1] if error else [0.02, 0.05, 0.1, 0.2]
        main(sys.argv[1], sys.argv[2], values or defaults, "ERROR" if error else "RATIO")
    except Exception:
        traceback.print_exc()
        code = 1
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
