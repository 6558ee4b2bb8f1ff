"""The add-on's operators: analyze, select keyframes, reduce, jump to a key pose, clear.

Each reports what it did in Blender's status bar and any failure as an error report (never a
traceback): the reasons keyposes gives (ValueError, TypeError) are shown as they are, an
unexpected failure says so and leaves the details in the console.
"""

from __future__ import annotations

import traceback
import warnings

import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, StringProperty

from keyposes import _defaults

from . import display, job, run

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
    ("AUTO", "Auto", f"Exact up to {_defaults.AUTO_EXACT_MAX:,} analyzed frames (while the "
     "memory allows), refined beyond"),
    ("EXACT", "Exact", "The optimum for every k; memory grows with the square of the frames"),
    ("REFINED", "Refined", "Long takes, linear in the frames: small k from the exact method "
     "on a subsample, refined at full resolution; larger k from the segmented method"),
    ("SEGMENTED", "Segmented", "Long takes: a sliding window, linear in the frames"),
    ("BANDED", "Banded", f"Long takes: intervals up to {_defaults.BAND} frames, certified "
     "where exact"),
)
ROTATIONS = (
    ("QUATERNION", "Quaternion", "An armature's keyed bones get quaternion curves fitted by "
     "keyposes.reduce (their rotation mode switched to Quaternion): no gimbal lock"),
    ("EULER", "Euler", "Every F-curve fitted on its own; the bones keep their rotation modes "
     "(a rig animated in Euler angles)"),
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
    bl_label = "Analyze Key Poses"
    bl_options = {"REGISTER", "UNDO"}

    mode: EnumProperty(name="Mode", items=MODES, default="TRANSLATION")
    bones: StringProperty(
        name="Bones", description="Comma-separated bones whose heads form the positions "
        "(empty: all bones)")
    rotation_bones: StringProperty(
        name="Rotation Bones", description="Comma-separated bones that carry rotation "
        "locators, if not the same as Bones (locators are costly: a few keep it quick)")
    step: IntProperty(
        name="Step", description="Analyze every N-th frame; 0: automatic (as the command "
        "line's --step auto: the smallest step whose estimated work stays within a few "
        "seconds; the exact method's time grows with the cube of the analyzed frames, and "
        "rotation locators multiply it)", default=0, min=0, soft_max=10)
    sigma: FloatProperty(
        name="Sigma", description="Gaussian blur of the diagram, in analyzed frames",
        default=_defaults.SIGMA, min=1e-3, soft_max=10.0)
    n_poses: IntProperty(name="Key Poses", description="Number of key poses to mark",
                         default=10, min=1, soft_max=50)
    error: EnumProperty(name="Error", items=ERRORS, default="INTERP")
    method: EnumProperty(name="Method", items=METHODS, default="AUTO")
    background: BoolProperty(
        name="In the Background", description="Run as a job: the interface stays alive, "
        "the status bar shows progress, Esc cancels (set when invoked from the interface; "
        "a script's call runs to the end before it returns)", default=False,
        options={"HIDDEN", "SKIP_SAVE"})

    @classmethod
    def poll(cls, context):
        return context.scene is not None

    def invoke(self, context, event):
        self.background = True
        return context.window_manager.invoke_props_dialog(self, width=360)

    def execute(self, context):
        settings = run.Settings(
            mode=self.mode, bones=self.bones, rotation_bones=self.rotation_bones,
            step=self.step, sigma=self.sigma, n_poses=self.n_poses, error=self.error,
            method=self.method)
        try:
            self._job = job.AnalysisJob(context, context.active_object, settings)
        except Exception as e:  # every failure becomes a report
            return _failed(self, e)
        self._timer = None
        # A script's call, the Adjust Last Operation panel's redo and a Blender without a
        # window run it all here; a call from the interface runs the job.
        if (not self.background or self.options.is_repeat or context.window is None
                or bpy.app.background):
            try:
                self._job.run(context)
            except Exception as e:
                self._job.cancel(context)
                return _failed(self, e)
            return analysis_done(self, context, self._job)
        wm = context.window_manager
        self._timer = wm.event_timer_add(TICK, window=context.window)
        wm.modal_handler_add(self)
        wm.progress_begin(0, 100)
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        return modal_step(self, context, event.type)

    def cancel(self, context):
        """Blender ends the job (a file loaded, the window closed): as Esc, without a report."""
        self._job.cancel(context)
        _end_modal(self, context)


#: Seconds between two timer events of a running analysis.
TICK = 0.1


def modal_step(op, context, event_type: str) -> set[str]:
    """The analysis operator's response to one event (``op._job`` runs): Esc cancels, a
    timer event does the next step; others are swallowed while it runs."""
    work = op._job
    if event_type == "ESC":
        work.cancel(context)
        _end_modal(op, context)
        op.report({"WARNING"}, "keyposes: analysis cancelled; the scene is as it was")
        return {"CANCELLED"}
    if event_type != "TIMER":
        return {"RUNNING_MODAL"}
    try:
        finished = work.step(context)
    except Exception as e:
        work.cancel(context)
        _end_modal(op, context)
        return _failed(op, e)
    if not finished:
        context.window_manager.progress_update(100 * work.progress)
        if context.workspace is not None:
            context.workspace.status_text_set(work.status())
        return {"RUNNING_MODAL"}
    _end_modal(op, context)
    return analysis_done(op, context, work)


def _end_modal(op, context):
    wm = context.window_manager
    if op._timer is not None:
        wm.event_timer_remove(op._timer)
        op._timer = None
    wm.progress_end()
    if context.workspace is not None:
        context.workspace.status_text_set(None)


def analysis_done(op, context, work) -> set[str]:
    """Show the finished analysis and report it (with the warnings keyposes gave)."""
    try:
        result = work.finish(context)
    except Exception as e:
        return _failed(op, e)
    if work.note() is not None:
        op.report({"INFO"}, f"keyposes: {work.note()}")
    for message in work.warnings:
        op.report({"WARNING"}, f"keyposes: {message}")
    n = len(context.scene.keyposes.poses)
    op.report({"INFO"}, f"keyposes: {n} key poses of {work.object_name!r} over "
              f"{len(result.frames)} frames ({result.analysis.method} method)")
    return {"FINISHED"}


class KEYPOSES_OT_select_keyframes(bpy.types.Operator):
    """Mark the optimal keyframes of the last analysis (by count or by tolerance)"""

    bl_idname = "keyposes.select_keyframes"
    bl_label = "Select Keyframes"
    bl_options = {"REGISTER", "UNDO"}

    k: IntProperty(name="Keyframes", description="Number of keyframes (not given: as the "
                   "panel says)", default=2, soft_min=2)
    max_error: FloatProperty(
        name="Tolerance", description="Fewest keyframes whose largest error is at most "
        "this, in scene units (not given: as the panel says)", default=0.0, soft_min=0.0,
        precision=4)

    def execute(self, context):
        scene = context.scene
        state = scene.keyposes
        given = {name for name in ("k", "max_error") if self.properties.is_property_set(name)}
        try:
            if given == {"k", "max_error"}:
                raise ValueError(f"give k or max_error, not both (got k={self.k}, "
                                 f"max_error={self.max_error:g})")
            if not given:
                given = {"max_error" if state.select_by == "TOLERANCE" else "k"}
                k, max_error = state.k, state.max_error
            else:
                k, max_error = self.k, self.max_error
            frames = run.select_keyframes(
                scene, context.active_object, k=k if "k" in given else None,
                max_error=max_error if "max_error" in given else None)
        except Exception as e:
            return _failed(self, e)
        self.report({"INFO"}, f"keyposes: {len(frames)} keyframes, largest error "
                    f"{state.keyframes_error:.4g}")
        return {"FINISHED"}


class KEYPOSES_OT_reduce(bpy.types.Operator):
    """Key a copy of the analyzed action at the selected keyframes only, with fitted Bezier
    handles (the original and any earlier reduction are kept, with a fake user)"""

    bl_idname = "keyposes.reduce"
    bl_label = "Reduce to Keyframes"
    bl_options = {"REGISTER", "UNDO"}

    tangents: EnumProperty(name="Tangents", items=TANGENTS,
                           default=_defaults.REDUCE_TANGENTS.upper())  # keyposes.reduce's
    rotations: EnumProperty(name="Rotations", items=ROTATIONS, default="QUATERNION")
    refine: IntProperty(
        name="Refine", default=_defaults.REDUCE_REFINE, min=0,
        description="Move each inner key up to this many frames to where the bones play "
                    "closest (broken tangents, quaternion bones; as keyposes reduce); 0 keeps "
                    "the selected frames")

    def execute(self, context):
        from . import reduction

        obj = context.active_object
        state = context.scene.keyposes
        try:
            if obj is None or obj.name != state.object_name:
                raise ValueError("select keyframes for the active object first")
            frames = [item.frame for item in state.keyframes]
            render = context.scene.render
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                new, _, red = reduction.reduce_action(
                    obj, frames, tangents=self.tangents, rotations=self.rotations,
                    source=state.action, fps=render.fps / render.fps_base, refine=self.refine)
        except Exception as e:
            return _failed(self, e)
        for w in caught:
            self.report({"WARNING"}, f"keyposes: {w.message}")
        source = f"action {state.action.name!r}" if state.action is not None else "its action"
        played = ""
        if red is not None:
            share = red.percent_text(red.max_error)
            played = (f"; bones as quaternion curves, largest joint error {red.max_error:.4g}"
                      + (f" ({share} of the figure's height)" if share else ""))
            if red.moved:
                played += (f"; {red.moved} of {len(frames)} keys moved by up to {red.refined} "
                           "frames to lower it")
        self.report({"INFO"}, f"keyposes: {obj.name!r} now plays {new.name!r}: {source} "
                    f"keyed at {len(frames)} frames{played} (the original is kept)")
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
