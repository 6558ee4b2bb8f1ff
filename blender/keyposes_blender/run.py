"""Analyse an object's motion with keyposes and keep the result for selecting keyframes.

The Analysis object (its optimal k-sets for every k) lives in memory, keyed by scene name;
the scene itself keeps what is needed to show it (``scene.keyposes``: key poses, keyframes)
and the markers. After reopening a file, select and reduce ask to analyse again.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from . import display, sampling

MIN_FRAMES = 3


@dataclass
class Settings:
    """The analysis options (the command line's, in Blender's words)."""

    mode: str = "TRANSLATION"
    bones: str = ""
    rotation_bones: str = ""
    step: int = 1
    sigma: float = 2.0
    n_poses: int = 10
    error: str = "INTERP"
    method: str = "AUTO"


@dataclass
class Result:
    analysis: object  # keyposes.Analysis
    frames: np.ndarray  # scene frame of each analysed row
    object_name: str


RESULTS: dict[str, Result] = {}


class Progress:
    """Window-manager progress over two stages: sampling (0-50 %) and analysis (50-100 %),
    and a line in the status bar saying what is being done."""

    def __init__(self, wm, workspace=None):
        self.wm = wm
        self.workspace = workspace
        if wm is not None:
            wm.progress_begin(0, 100)

    def say(self, text):
        """Show `text` in the status bar now (before a step that gives no progress)."""
        if self.workspace is None:
            return
        self.workspace.status_text_set(text)
        import bpy

        if not bpy.app.background:  # draw it before the long step blocks the UI
            bpy.ops.wm.redraw_timer(type="DRAW_WIN_SWAP", iterations=1)

    def sampling(self, done, total):
        if self.wm is not None:
            self.wm.progress_update(50 * (done + 1) / total)

    def analysing(self, done, total):
        if self.wm is not None and total:
            self.wm.progress_update(50 + 50 * done / total)

    def end(self):
        if self.wm is not None:
            self.wm.progress_end()
        if self.workspace is not None:
            self.workspace.status_text_set(None)


def check_settings(obj, s: Settings):
    """Bone indices (joints, locator bones) for `s` on `obj`; ValueError for what cannot work."""
    if obj is None:
        raise ValueError("no active object: select the armature or object to analyse")
    if s.error == "LINE" and s.mode != "TRANSLATION":
        raise ValueError("error 'Line' works on positions only: use it with mode Translation")
    if obj.type != "ARMATURE":
        if s.bones or s.rotation_bones:
            raise ValueError(f"bones: {obj.name!r} is not an armature; leave Bones empty to "
                             "analyse the object's own motion")
        return [0], [0]
    if len(obj.pose.bones) == 0:
        raise ValueError(f"armature {obj.name!r} has no bones to analyse")
    bones = sampling.resolve_bones(obj, sampling.parse_names(s.bones), "bones")
    if s.rotation_bones and s.mode == "TRANSLATION":
        raise ValueError("rotation bones carry rotation locators, which mode Translation "
                         "does not use: choose mode Rotation or Both, or clear Rotation Bones")
    names = sampling.parse_names(s.rotation_bones)
    rot = sampling.resolve_bones(obj, names, "rotation bones") if names else bones
    return bones, rot


def analyse(context, obj, s: Settings, wm=None) -> tuple[Result, list[str]]:
    """Sample `obj` over the scene's frame range, analyse it, show and keep the result;
    also the warnings keyposes gave (e.g. a window that covers the take)."""
    import keyposes

    bones, rot = check_settings(obj, s)
    scene = context.scene
    first, last = sampling.frame_range(scene)
    frames = np.arange(first, last + 1, s.step)
    if frames.size < MIN_FRAMES:
        raise ValueError(f"frames {first}..{last} at step {s.step} give {frames.size} "
                         f"frame(s); need at least {MIN_FRAMES}")
    progress = Progress(wm, getattr(context, "workspace", None))
    try:
        progress.say(f"keyposes: sampling {obj.name} at {frames.size} frames")
        positions, rotations = sampling.sample_motion(
            context, obj, frames, bones, rot,
            progress=lambda i: progress.sampling(i, frames.size))
        if np.ptp(positions, axis=0).max() == 0 and np.ptp(rotations, axis=0).max() == 0:
            raise ValueError(f"{obj.name!r} does not move in frames {first}..{last}: "
                             "nothing to analyse")
        names = ([b.name for b in obj.pose.bones] if obj.type == "ARMATURE" else [obj.name])
        curve = sampling.build_curve(positions, rotations, frames, mode=s.mode,
                                     labels=([names[i] for i in bones], [names[i] for i in rot]))
        extra = {} if s.method == "EXACT" else {"progress": progress.analysing}
        progress.say(f"keyposes: analysing {frames.size} frames of {obj.name} "
                     f"({len(curve.spheres)} rotation locators)")
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            res = keyposes.analyze(curve, error=s.error.lower(), sigma=s.sigma,
                                   method=s.method.lower(), **extra)
    finally:
        progress.end()
    result = Result(res, first + np.asarray(res.frames), obj.name)
    RESULTS[scene.name] = result
    show_analysis(scene, result, s.n_poses)
    return result, [str(w.message) for w in caught]


def show_analysis(scene, result: Result, n_poses: int):
    """Key-pose markers and list, the diagram image; clears an earlier keyframe choice."""
    diag = result.analysis.diagram
    rows = np.asarray(diag.keyposes(n_poses), dtype=np.int64)
    state = scene.keyposes
    state.object_name = result.object_name
    state.poses.clear()
    for rank, row in enumerate(rows, start=1):
        item = state.poses.add()
        item.rank, item.frame, item.saliency = rank, int(result.frames[row]), diag.values[row]
    state.pose_index = 0
    state.keyframes.clear()
    display.replace_markers(scene, display.KEYPOSE_PREFIX, result.frames[rows])
    display.replace_markers(scene, display.KEYFRAME_PREFIX, ())
    display.update_image(diag.values, rows)


def result_for(scene, obj) -> Result:
    """The kept analysis of `obj` in `scene`; ValueError if there is none."""
    result = RESULTS.get(scene.name)
    if result is None:
        raise ValueError("no analysis in memory for this scene: run Analyse first (results "
                         "are not kept in the .blend file)")
    if obj is None or obj.name != result.object_name:
        raise ValueError(f"the last analysis is of {result.object_name!r}: make it the active "
                         "object, or analyse this one")
    return result


def select_keyframes(scene, obj, *, k=None, max_error=None) -> np.ndarray:
    """The optimal k keyframes (or the fewest within `max_error`), marked; scene frames."""
    result = result_for(scene, obj)
    sel = result.analysis.selections
    if (k is None) == (max_error is None):
        raise ValueError("give either k or max_error")
    if max_error is not None:
        k = fewest_within(sel, max_error)
    rows = np.asarray(sel.keyframes(k), dtype=np.int64)
    frames = result.frames[rows]
    state = scene.keyposes
    state.keyframes.clear()
    for f in frames:
        state.keyframes.add().frame = int(f)
    state.keyframes_error = float(sel.error(k))
    display.replace_markers(scene, display.KEYFRAME_PREFIX, frames)
    diag = result.analysis.diagram
    keypose_rows = np.searchsorted(result.frames, [p.frame for p in state.poses])
    display.update_image(diag.values, keypose_rows, rows)
    return frames


def fewest_within(sel, max_error: float) -> int:
    """The smallest computed k whose largest error C_k is at most `max_error`."""
    if not (np.isfinite(max_error) and max_error >= 0):
        raise ValueError(f"tolerance: expected a finite number >= 0, got {max_error}")
    ks = np.asarray(sel.ks)
    errors = np.asarray(sel.errors)[ks]
    hits = ks[errors <= max_error]
    if hits.size == 0:
        best = np.nanargmin(errors)
        raise ValueError(f"tolerance {max_error:g}: no k up to {ks.max()} comes within it "
                         f"(smallest error {errors[best]:.4g} at k = {ks[best]})")
    return int(hits[0])
