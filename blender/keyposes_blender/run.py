"""Analyze an object's motion with keyposes and keep the result for selecting keyframes.

The Analysis object (its optimal k-sets for every k) lives in memory, keyed by scene name;
the scene itself keeps what is needed to show it (``scene.keyposes``: key poses, keyframes,
the analyzed action) and the markers. After reopening a file, select asks to analyze again.
The analysis itself runs as a job (``job.AnalysisJob``), sampling on Blender's thread and
keyposes on a worker thread.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from keyposes import _defaults

from . import display, sampling

#: The fewest frames an analysis takes (both ends and one frame between them).
MIN_FRAMES = _defaults.MIN_FRAMES


@dataclass
class Settings:
    """The analysis options (the command line's, in Blender's words)."""

    mode: str = "TRANSLATION"
    bones: str = ""
    rotation_bones: str = ""
    step: int = 0  # 0: automatic (methods.auto_step, the command line's --step auto)
    sigma: float = _defaults.SIGMA
    n_poses: int = 10
    error: str = "INTERP"
    method: str = "AUTO"


@dataclass
class Result:
    analysis: object  # keyposes.Analysis
    frames: np.ndarray  # scene frame of each analyzed row
    object_name: str


RESULTS: dict[str, Result] = {}


def check_settings(obj, s: Settings):
    """Bone indices (joints, locator bones) for `s` on `obj`; ValueError for what cannot work."""
    if obj is None:
        raise ValueError("no active object: select the armature or object to analyze")
    if s.error == "LINE" and s.mode != "TRANSLATION":
        raise ValueError("error 'Line' works on positions only: use it with mode Translation")
    if obj.type != "ARMATURE":
        if s.bones or s.rotation_bones:
            raise ValueError(f"bones: {obj.name!r} is not an armature; leave Bones empty to "
                             "analyze the object's own motion")
        return [0], [0]
    if len(obj.pose.bones) == 0:
        raise ValueError(f"armature {obj.name!r} has no bones to analyze")
    bones = sampling.resolve_bones(obj, sampling.parse_names(s.bones), "bones")
    if s.rotation_bones and s.mode == "TRANSLATION":
        raise ValueError("rotation bones carry rotation locators, which mode Translation "
                         "does not use: choose mode Rotation or Both, or clear Rotation Bones")
    names = sampling.parse_names(s.rotation_bones)
    rot = sampling.resolve_bones(obj, names, "rotation bones") if names else bones
    return bones, rot


def analysis_frames(scene, s: Settings, n_rotation_bones: int) -> tuple[np.ndarray, int]:
    """The scene frames to sample: the frame range (or preview range) at the step, and the
    step. Step 0 is keyposes' automatic step (``methods.auto_step``, as the command line's
    ``--step auto``): the smallest whose estimated work stays within a few seconds, for the
    method and the curve's parts (positions, two locators per rotation bone)."""
    first, last = sampling.frame_range(scene)
    n = last - first + 1
    step = s.step
    if step == 0 and n >= MIN_FRAMES:
        from keyposes import methods

        step = methods.auto_step(s.method.lower(), n, positions=s.mode != "ROTATION",
                                 spheres=0 if s.mode == "TRANSLATION" else 2 * n_rotation_bones)
    frames = np.arange(first, last + 1, max(step, 1))
    if frames.size < MIN_FRAMES:
        at = f" at step {step}" if step > 1 else ""
        raise ValueError(f"frames {first}..{last}{at} give {frames.size} frame(s); need at "
                         f"least {MIN_FRAMES}")
    return frames, max(step, 1)


def show_analysis(scene, result: Result, n_poses: int, action=None):
    """Key-pose markers and list, the diagram image; clears an earlier keyframe choice."""
    diag = result.analysis.diagram
    rows = np.asarray(diag.keyposes(n_poses), dtype=np.int64)
    state = scene.keyposes
    state.object_name = result.object_name
    state.action = action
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
        raise ValueError("no analysis in memory for this scene: run Analyze first (results "
                         "are not kept in the .blend file)")
    if obj is None or obj.name != result.object_name:
        raise ValueError(f"the last analysis is of {result.object_name!r}: make it the active "
                         "object, or analyze this one")
    return result


def select_keyframes(scene, obj, *, k=None, max_error=None) -> np.ndarray:
    """The optimal k keyframes (or the fewest within `max_error`, ``Selections.k_for``),
    marked; scene frames."""
    result = result_for(scene, obj)
    sel = result.analysis.selections
    if (k is None) == (max_error is None):
        raise ValueError("give either k or max_error")
    if max_error is not None:
        k = sel.k_for(max_error)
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
