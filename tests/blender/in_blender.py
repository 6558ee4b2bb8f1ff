"""Checks that run inside Blender (the ``bpy`` module), one per process.

    python in_blender.py COMMAND OUT.json [ARGS...]

Run by test_blender.py with the bpy test environment's Python. Each command does its work in
Blender and writes what it measured to OUT.json; the assertions are made by the caller. The
process ends with ``os._exit`` (exit code 1 after a traceback), because a headless bpy can
hang in its own teardown once the work is done.
"""

import json
import os
import sys
import traceback
from pathlib import Path

import numpy as np
from blender_scene import import_take, markers, register, reported
from reduce_in_blender import reduce

try:
    import bpy
except ImportError:  # imported by pytest's doctest collection in the main environment
    bpy = None


def analyze(bvh, step, n_poses, max_error):
    """Import the take, analyze it with the add-on's defaults but step and n; markers; the
    keyframes within a tolerance; then an analysis with rotation locators."""
    register()
    obj, scene, first_key, last_key = import_take(bvh)
    out = {"scene_range": [scene.frame_start, scene.frame_end],
           "keyed_range": [first_key, last_key]}
    # The importer's update_scene_duration sets frame_end one past the take's last frame;
    # analyze the take itself, as the command line does.
    scene.frame_end = last_key
    bpy.ops.keyposes.analyze(step=int(step), n_poses=int(n_poses))
    from keyposes_blender import run

    result = run.RESULTS[scene.name]
    out.update(
        markers=markers(scene, "KP"),
        poses=[[p.rank, p.frame] for p in scene.keyposes.poses],
        frames=result.frames.tolist(),
        saliency=np.asarray(result.analysis.diagram.values).tolist(),
        image=list(bpy.data.images["Keyposes diagram"].size),
    )
    bpy.ops.keyposes.select_keyframes(max_error=float(max_error))
    out["within"] = [m[1] for m in markers(scene, "KF")]
    out["within_error"] = scene.keyposes.keyframes_error
    # Rotation locators on two bones at the automatic step (Step 0, the default).
    from keyposes_blender import job

    both = run.Settings(mode="BOTH", rotation_bones="Head, LeftHand", n_poses=5)
    work = job.AnalysisJob(bpy.context, obj, both)
    bpy.ops.keyposes.analyze(mode="BOTH", rotation_bones="Head, LeftHand", n_poses=5)
    result = run.RESULTS[scene.name]
    out["both"] = {"markers": markers(scene, "KP"), "n_frames": len(result.frames),
                   "step": work.frame_step, "note": work.note()}
    return out


def errors(bvh):
    """Bad input gets an error report naming the problem."""
    register()
    obj, scene, _, _ = import_take(bvh)
    out = {
        "select_first": reported(lambda: bpy.ops.keyposes.select_keyframes(k=5)),
        "bad_bone": reported(lambda: bpy.ops.keyposes.analyze(bones="Hed", step=8)),
        "bone_twice": reported(lambda: bpy.ops.keyposes.analyze(bones="Head, Neck, Head")),
        "line_rotation": reported(lambda: bpy.ops.keyposes.analyze(mode="ROTATION",
                                                                    error="LINE")),
        "reduce_first": reported(lambda: bpy.ops.keyposes.reduce()),
    }
    scene.frame_end = 2
    out["short"] = reported(lambda: bpy.ops.keyposes.analyze())
    scene.frame_end = 200
    bpy.ops.keyposes.analyze(step=2)
    out["k_too_big"] = reported(lambda: bpy.ops.keyposes.select_keyframes(k=1000))
    out["negative_tolerance"] = reported(
        lambda: bpy.ops.keyposes.select_keyframes(max_error=-0.5))
    out["both_given"] = reported(lambda: bpy.ops.keyposes.select_keyframes(k=4, max_error=1))
    out["k_one"] = reported(lambda: bpy.ops.keyposes.select_keyframes(k=1))
    # 200 frames at step 40: 5 frames of 93 coordinates, a shape keyposes would take for a
    # transposed array; the sampled rows are frames, so the job passes no such warning on.
    from keyposes_blender import job, run

    work = job.AnalysisJob(bpy.context, obj, run.Settings(step=40))
    work.run(bpy.context)
    out["step_40_warnings"] = work.warnings
    out["step_40_frames"] = len(work.frames)
    empty_armature = bpy.data.objects.new("Bare", bpy.data.armatures.new("Bare"))
    scene.collection.objects.link(empty_armature)
    bpy.context.view_layer.objects.active = empty_armature
    out["no_bones"] = reported(lambda: bpy.ops.keyposes.analyze())
    bpy.context.view_layer.objects.active = None
    out["no_object"] = reported(lambda: bpy.ops.keyposes.analyze())
    return out


def empty():
    """An animated empty (not an armature): it eases in and out of each key (Blender's
    default Bezier keys), so the keys are its key poses."""
    register()
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, 61
    obj = bpy.data.objects.new("Mover", None)
    scene.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    for f, loc in ((1, (0, 0, 0)), (21, (4, 0, 0)), (41, (4, 3, 0)), (61, (0, 3, 1))):
        obj.location = loc
        obj.keyframe_insert("location", frame=f)
    bpy.ops.keyposes.analyze(n_poses=2)
    bpy.ops.keyposes.select_keyframes(k=4)
    out = {"markers": markers(scene, "KP"), "keyframes": markers(scene, "KF"),
           "error": scene.keyposes.keyframes_error, "panel": _draw_panel()}
    # A follower without animation of its own: a Copy Location constraint on the mover and a
    # parent that turns it, so only Blender's evaluation (the depsgraph) sees it move.
    pivot = bpy.data.objects.new("Pivot", None)
    follower = bpy.data.objects.new("Follower", None)
    for ob in (pivot, follower):
        scene.collection.objects.link(ob)
    follower.parent = pivot
    pivot.rotation_euler.z = 0.0
    pivot.keyframe_insert("rotation_euler", index=2, frame=1)
    pivot.rotation_euler.z = 1.5
    pivot.keyframe_insert("rotation_euler", index=2, frame=61)
    copy = follower.constraints.new("COPY_LOCATION")
    copy.target = obj
    bpy.context.view_layer.objects.active = follower
    bpy.ops.keyposes.analyze(n_poses=2, mode="BOTH")
    out["follower"] = {"animation": follower.animation_data is not None,
                       "markers": markers(scene, "KP"),
                       "reduce": reported(lambda: bpy.ops.keyposes.reduce())}
    bpy.ops.keyposes.select_keyframes(k=4)
    out["follower"]["reduce_no_action"] = reported(lambda: bpy.ops.keyposes.reduce())
    return out


class _Operator:
    """A stand-in for the running analysis operator (``op._job``, ``op._timer``, reports)."""

    def __init__(self, work):
        self._job, self._timer, self.reports = work, None, []

    def report(self, kind, message):
        self.reports.append([sorted(kind)[0], message])


def modal(bvh):
    """The analysis operator's modal steps, driven directly (a headless Blender has no event
    loop): to the end, and cancelled while sampling, while analyzing and on a failure."""
    from keyposes_blender import job, operators, run

    register()
    obj, scene, _, last_key = import_take(bvh)
    scene.frame_end = last_key
    ctx = bpy.context
    out = {}

    def scene_state():
        return {"markers": markers(scene, "KP"), "frame": scene.frame_current,
                "poses": [[p.rank, p.frame] for p in scene.keyposes.poses],
                "result": id(run.RESULTS.get(scene.name))}

    # To the end, 100 frames sampled per timer event; other events are swallowed.
    scene.frame_set(37)
    op = _Operator(job.AnalysisJob(ctx, obj, run.Settings(step=4, n_poses=6)))
    op._job.sample_frames = 100
    progress, status, swallowed = [], [], []
    while (answer := operators.modal_step(op, ctx, "TIMER")) == {"RUNNING_MODAL"}:
        progress.append([op._job.phase, op._job.progress])
        status.append(op._job.status())
        swallowed.append(sorted(operators.modal_step(op, ctx, "LEFTMOUSE")))
        op._job.wait(0.05)
    out["finished"] = sorted(answer)
    out["sampling_share"] = op._job.sampling_share
    out["progress"], out["status"], out["swallowed"] = progress, status, swallowed
    out["reports"] = op.reports
    out["after_modal"] = scene_state()
    bpy.ops.keyposes.analyze(step=4, n_poses=6)  # the same, in one call
    out["after_execute"] = scene_state()
    before = scene_state()

    # Esc while sampling: the frame goes back, nothing else changed.
    op = _Operator(job.AnalysisJob(ctx, obj, run.Settings(step=2)))
    op._job.sample_frames = 100
    operators.modal_step(op, ctx, "TIMER")
    out["sampling_frame"] = scene.frame_current
    out["cancel_sampling"] = sorted(operators.modal_step(op, ctx, "ESC"))
    out["cancel_sampling_reports"] = op.reports
    out["after_cancel_sampling"] = scene_state()
    out["sampling_thread"] = op._job._thread is not None

    # Esc while keyposes works on its worker thread: the worker stops at its next progress
    # report (the exact method's kernels poll for it), nothing is shown.
    op = _Operator(job.AnalysisJob(ctx, obj, run.Settings(step=2)))
    op._job.sample_frames = len(op._job.frames)
    operators.modal_step(op, ctx, "TIMER")
    out["phase_before_esc"] = op._job.phase
    out["cancel_analysis"] = sorted(operators.modal_step(op, ctx, "ESC"))
    op._job.wait()
    out["worker_error"] = type(op._job.error).__name__
    out["worker_outcome"] = op._job.outcome is not None
    out["after_cancel_analysis"] = scene_state()

    # A failure in the worker is an error report; the scene stays as it was.
    def fails(curve, **_):
        raise ValueError("sigma must be > 0, got -1 (raised by a test)")

    op = _Operator(job.AnalysisJob(ctx, obj, run.Settings(step=8), analyze=fails))
    op._job.sample_frames = len(op._job.frames)
    while (answer := operators.modal_step(op, ctx, "TIMER")) == {"RUNNING_MODAL"}:
        op._job.wait()
    out["failure"] = sorted(answer)
    out["failure_reports"] = op.reports
    out["after_failure"] = scene_state()
    out["before"] = before
    return out


class _Layout:
    """A stand-in for a UI layout (a headless Blender has no window): records the calls."""

    def __init__(self, calls):
        self.calls = calls

    def __getattr__(self, name):
        def call(*args, **kwargs):
            self.calls.append([name, [a for a in args if isinstance(a, str | int | float)],
                               {k: v for k, v in kwargs.items()
                                if isinstance(v, str | int | float)}])
            return self

        return call


def _draw_panel():
    """What the sidebar panel draws, and what the key-pose list draws for its first item."""
    from keyposes_blender import panel

    calls = []
    fake = type("Panel", (), {"layout": _Layout(calls)})()
    panel.KEYPOSES_PT_panel.draw(fake, bpy.context)
    state = bpy.context.scene.keyposes
    item_calls = []
    panel.KEYPOSES_UL_poses.draw_item(None, bpy.context, _Layout(item_calls), state,
                                      state.poses[0], 0, state, "pose_index")
    return {"panel": calls, "item": item_calls}


def install(zip_path):
    """Install the packaged extension into this (fresh) user folder and enable it."""
    user = os.environ["BLENDER_USER_RESOURCES"]
    bpy.ops.extensions.package_install_files(filepath=zip_path, repo="user_default",
                                             enable_on_install=True)
    import keyposes

    enabled = [name for name in bpy.context.preferences.addons.keys() if "keyposes" in name]
    bpy.ops.wm.read_factory_settings(use_empty=True)
    # read_factory_settings resets the preferences too: enable the installed one again.
    import addon_utils

    for name in enabled:
        addon_utils.enable(name, default_set=True)
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, 31
    obj = bpy.data.objects.new("Mover", None)
    scene.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    for f, x in ((1, 0.0), (16, 2.0), (31, 0.0)):
        obj.location.x = x
        obj.keyframe_insert("location", index=0, frame=f)
    bpy.ops.keyposes.analyze(n_poses=1)
    return {
        "enabled": enabled,
        "keyposes_file": keyposes.__file__,
        "user": user,
        "site_packages": [str(p) for p in Path(user).rglob("site-packages")],
        "wheel_packages": sorted(p.name for p in Path(user).rglob("site-packages/*")
                                 if p.is_dir()),
        "markers": markers(scene, "KP"),
    }


COMMANDS = {"analyze": analyze, "reduce": reduce, "errors": errors, "empty": empty,
            "install": install, "modal": modal}


def main():
    command, out, *args = sys.argv[1:]
    try:
        result = COMMANDS[command](*args)
        Path(out).write_text(json.dumps(result))
        code = 0
    except BaseException:
        traceback.print_exc()
        code = 1
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


if __name__ == "__main__":
    main()
