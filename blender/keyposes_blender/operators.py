"""The add-on's operators: analyse, select keyframes, reduce, jump to a key pose, clear.

Each reports what it did in Blender's status bar and any failure as an error report (never a
traceback): the reasons keyposes gives (ValueError, TypeError) are shown as they are, an
unexpected failure says so and leaves the details in the console.
"""

from __future__ import annotations

import traceback

import bpy
from bpy.props import EnumProperty, FloatProperty, IntProperty, StringProperty

from . import display, run

MODES = (
    ("TRANSLATION", "Translation", "Joint positions in world space"),
    ("ROTATION", "Rotation", "Rotation locators: points that turn with each chosen bone"),
    ("BOTH", "Both", "Joint positions and rotation locators"),
)
ERRORS = (
    ("INTERP", "Interpolation", "Distance to the time-matched interpolation between keyframes"),
    ("LINE", "Line", "Distance to the straight line between two keyframes (translation only)"),
)
METHODS = (
    ("AUTO", "Auto", "Exact up to 20,000 analysed frames, refined beyond"),
    ("EXACT", "Exact", "The optimum for every k; memory grows with the square of the frames"),
    ("SEGMENTED", "Segmented", "Long takes: a sliding window, linear in the frames"),
    ("BANDED", "Banded", "Long takes: intervals up to 300 frames, certified where exact"),
)
TANGENTS = (
    ("CONTINUOUS", "Continuous", "One tangent per key (aligned handles): a smooth curve"),
    ("BROKEN", "Broken", "In and out tangents fitted apart (free handles): closer, with kinks"),
)


def _failed(op, e):
    """Report an exception as an error in Blender's UI; CANCELLED."""
    if isinstance(e, ValueError | TypeError | ArithmeticError | MemoryError):
        op.report({"ERROR"}, str(e))
    elif isinstance(e, ImportError):
        op.report({"ERROR"}, f"keyposes could not be imported ({e}): reinstall the extension")
    else:
        traceback.print_exc()
        op.report({"ERROR"}, f"keyposes failed unexpectedly ({type(e).__name__}: {e}); "
                  "details in the system console")
    return {"CANCELLED"}


class KEYPOSES_OT_analyze(bpy.types.Operator):
    """Find the key poses of the active object's motion over the scene's frame range"""

    bl_idname = "keyposes.analyze"
    bl_label = "Analyse Key Poses"
    bl_options = {"REGISTER", "UNDO"}

    mode: EnumProperty(name="Mode", items=MODES, default="TRANSLATION")
    bones: StringProperty(
        name="Bones", description="Comma-separated bones whose heads form the positions "
        "(empty: all bones)")
    rotation_bones: StringProperty(
        name="Rotation Bones", description="Comma-separated bones that carry rotation "
        "locators, if not the same as Bones (locators are costly: a few keep it quick)")
    step: IntProperty(
        name="Step", description="Analyse every N-th frame (the exact method's time grows "
        "with the cube of the analysed frames)", default=1, min=1, soft_max=10)
    sigma: FloatProperty(
        name="Sigma", description="Gaussian blur of the diagram, in analysed frames",
        default=2.0, min=1e-3, soft_max=10.0)
    n_poses: IntProperty(name="Key Poses", description="Number of key poses to mark",
                         default=10, min=1, soft_max=50)
    error: EnumProperty(name="Error", items=ERRORS, default="INTERP")
    method: EnumProperty(name="Method", items=METHODS, default="AUTO")

    @classmethod
    def poll(cls, context):
        return context.scene is not None

    def invoke(self, context, event):
        return context.window_manager.invoke_props_dialog(self, width=360)

    def execute(self, context):
        obj = context.active_object
        settings = run.Settings(
            mode=self.mode, bones=self.bones, rotation_bones=self.rotation_bones,
            step=self.step, sigma=self.sigma, n_poses=self.n_poses, error=self.error,
            method=self.method)
        try:
            result, warned = run.analyse(context, obj, settings, wm=context.window_manager)
        except Exception as e:  # every failure becomes a report
            return _failed(self, e)
        for message in warned:
            self.report({"WARNING"}, f"keyposes: {message}")
        n = len(context.scene.keyposes.poses)
        self.report({"INFO"}, f"keyposes: {n} key poses of {obj.name!r} over "
                    f"{len(result.frames)} frames ({result.analysis.method} method)")
        return {"FINISHED"}


class KEYPOSES_OT_select_keyframes(bpy.types.Operator):
    """Mark the optimal keyframes of the last analysis (by count or by tolerance)"""

    bl_idname = "keyposes.select_keyframes"
    bl_label = "Select Keyframes"
    bl_options = {"REGISTER", "UNDO"}

    k: IntProperty(name="Keyframes", description="Number of keyframes (0: use Tolerance)",
                   default=0, min=0)
    max_error: FloatProperty(
        name="Tolerance", description="Fewest keyframes whose largest error is at most "
        "this, in scene units (used when Keyframes is 0)", default=-1.0, min=-1.0,
        precision=4)

    def execute(self, context):
        scene = context.scene
        state = scene.keyposes
        k, max_error = self.k or None, None
        if k is None:
            if self.max_error >= 0:
                max_error = self.max_error
            elif state.select_by == "TOLERANCE":
                max_error = state.max_error
            else:
                k = state.k
        try:
            frames = run.select_keyframes(scene, context.active_object, k=k,
                                          max_error=max_error)
        except Exception as e:
            return _failed(self, e)
        self.report({"INFO"}, f"keyposes: {len(frames)} keyframes, largest error "
                    f"{state.keyframes_error:.4g}")
        return {"FINISHED"}


class KEYPOSES_OT_reduce(bpy.types.Operator):
    """Key a copy of the active object's action at the selected keyframes only, with fitted
    Bezier handles (the original action is kept)"""

    bl_idname = "keyposes.reduce"
    bl_label = "Reduce to Keyframes"
    bl_options = {"REGISTER", "UNDO"}

    tangents: EnumProperty(name="Tangents", items=TANGENTS, default="CONTINUOUS")

    def execute(self, context):
        from . import reduction

        obj = context.active_object
        state = context.scene.keyposes
        try:
            if obj is None or obj.name != state.object_name:
                raise ValueError("select keyframes for the active object first")
            frames = [item.frame for item in state.keyframes]
            new, _ = reduction.reduce_action(obj, frames, tangents=self.tangents)
        except Exception as e:
            return _failed(self, e)
        self.report({"INFO"}, f"keyposes: {obj.name!r} now plays {new.name!r}, keyed at "
                    f"{len(frames)} frames")
        return {"FINISHED"}


class KEYPOSES_OT_jump(bpy.types.Operator):
    """Go to this key pose's frame"""

    bl_idname = "keyposes.jump"
    bl_label = "Jump to Key Pose"

    frame: IntProperty(name="Frame")

    def execute(self, context):
        context.scene.frame_set(self.frame)
        return {"FINISHED"}


class KEYPOSES_OT_clear(bpy.types.Operator):
    """Remove the key-pose and keyframe markers and the list"""

    bl_idname = "keyposes.clear"
    bl_label = "Clear Key Poses"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        scene = context.scene
        for prefix in (display.KEYPOSE_PREFIX, display.KEYFRAME_PREFIX):
            display.replace_markers(scene, prefix, ())
        scene.keyposes.poses.clear()
        scene.keyposes.keyframes.clear()
        run.RESULTS.pop(scene.name, None)
        return {"FINISHED"}


CLASSES = (KEYPOSES_OT_analyze, KEYPOSES_OT_select_keyframes, KEYPOSES_OT_reduce,
           KEYPOSES_OT_jump, KEYPOSES_OT_clear)
