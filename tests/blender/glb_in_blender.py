"""Import a .glb with Blender's own glTF importer and record its bones' world positions.

    python glb_in_blender.py FILE.glb FPS N_FRAMES OUT.npz

Run by test_blender_glb.py with the bpy test environment's Python. The scene's frame rate is
set to the take's before importing, so that glTF time t lands on frame t * FPS. Writes the
bone names and their heads (N_FRAMES, J, 3) in Blender's world frame (Z up). Ends with
``os._exit`` as in_blender.py does (a headless bpy can hang in its teardown).
"""

import os
import sys
import traceback

import numpy as np

try:
    import bpy
except ImportError:  # imported by pytest's doctest collection in the main environment
    bpy = None


def heads(glb, fps, n_frames):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.fps = int(fps)
    scene.render.fps_base = int(fps) / float(fps)
    bpy.ops.import_scene.gltf(filepath=glb)
    arm = next(o for o in bpy.data.objects if o.type == "ARMATURE")
    names = [b.name for b in arm.pose.bones]
    out = np.zeros((n_frames, len(names), 3))
    for f in range(n_frames):
        scene.frame_set(f)
        ev = arm.evaluated_get(bpy.context.evaluated_depsgraph_get())
        for i, b in enumerate(ev.pose.bones):
            out[f, i] = (ev.matrix_world @ b.head)[:]
    return names, out


if __name__ == "__main__":
    code = 0
    try:
        glb, fps, n, dest = sys.argv[1:5]
        names, pos = heads(glb, float(fps), int(n))
        np.savez(dest, names=np.array(names), heads=pos)
    except Exception:
        traceback.print_exc()
        code = 1
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
