"""keyposes: find the poses that matter in an animation.

Exact Salient Poses keyframe selection for every number of keyframes, and saliency diagrams
whose spikes are the key poses, on plain numpy arrays, with Numba kernels.
"""

from __future__ import annotations

import importlib
import importlib.util
from typing import TYPE_CHECKING

from keyposes._version import __version__ as __version__

# keyposes.batch is both a package and its function: bound here, before anything imports the
# package's modules (which would set the attribute to the package). The package imports
# neither numba nor Dask at import.
from keyposes.batch import (
    BatchResults,
    BatchSummary,
    TakeError,
    TakeResult,
    batch,
    load_batch,
)

# Public name -> the module that defines it, imported on first use (PEP 562), so that
# ``import keyposes`` and ``keyposes --help`` load neither numba nor scipy.
_EXPORTS = {
    "Analysis": "keyposes.analysis",
    "Animation": "keyposes.animation",
    "BVHError": "keyposes.exceptions",
    "BVHWarning": "keyposes.exceptions",
    "Curve": "keyposes.curve",
    "GimbalLockWarning": "keyposes.reduction",
    "JointOffsets": "keyposes.contributions",
    "JointShares": "keyposes.contributions",
    "KeyCurves": "keyposes.reduction",
    "KeyposeMatch": "keyposes.distance",
    "LongTakeSelections": "keyposes.methods.result",
    "ManyAnalysis": "keyposes.many",
    "RefinedSelections": "keyposes.methods.result",
    "Reduction": "keyposes.reduction",
    "SaliencyDiagram": "keyposes.diagram",
    "Selections": "keyposes.selection",
    "Spikes": "keyposes.diagram",
    "StoreBusyError": "keyposes.exceptions",
    "analyze": "keyposes.analysis",
    "analyze_many": "keyposes.many",
    "banded": "keyposes.methods.banded",
    "curve_from_animation": "keyposes.curve",
    "detect_events": "keyposes.events",
    "diagram_distance": "keyposes.distance",
    "error_table": "keyposes.errors",
    "event_scores": "keyposes.events",
    "fit_keys": "keyposes.reduction",
    "joint_offsets": "keyposes.contributions",
    "joint_shares": "keyposes.contributions",
    "keyframe_gains": "keyposes.gain",
    "load_bvh": "keyposes.io.bvh",
    "locators_from_rotations": "keyposes.curve",
    "match_keyposes": "keyposes.distance",
    "nearest_takes": "keyposes.distance",
    "reduce": "keyposes.reduction",
    "refined": "keyposes.methods.refined",
    "saliency_diagram": "keyposes.diagram",
    "salient_poses_many": "keyposes.many",
    "salient_poses": "keyposes.selection",
    "sample": "keyposes._sample",
    "segmented": "keyposes.methods.segmented",
    "skeleton_error_table": "keyposes.skeleton",
    "skeleton_playback_errors": "keyposes.skeleton",
    "speed_minima": "keyposes.events",
}

if TYPE_CHECKING:  # the names for type checkers and IDEs (py.typed)
    from keyposes._sample import sample
    from keyposes.analysis import Analysis, analyze
    from keyposes.animation import Animation
    from keyposes.contributions import JointOffsets, JointShares, joint_offsets, joint_shares
    from keyposes.curve import Curve, curve_from_animation, locators_from_rotations
    from keyposes.diagram import SaliencyDiagram, Spikes, saliency_diagram
    from keyposes.distance import (
        KeyposeMatch,
        diagram_distance,
        match_keyposes,
        nearest_takes,
    )
    from keyposes.errors import error_table
    from keyposes.events import detect_events, event_scores, speed_minima
    from keyposes.exceptions import BVHError, BVHWarning, StoreBusyError
    from keyposes.gain import keyframe_gains
    from keyposes.io.bvh import load_bvh
    from keyposes.many import ManyAnalysis, analyze_many, salient_poses_many
    from keyposes.methods.banded import banded
    from keyposes.methods.refined import refined
    from keyposes.methods.result import LongTakeSelections, RefinedSelections
    from keyposes.methods.segmented import segmented
    from keyposes.reduction import GimbalLockWarning, KeyCurves, Reduction, fit_keys, reduce
    from keyposes.selection import Selections, salient_poses
    from keyposes.skeleton import skeleton_error_table, skeleton_playback_errors


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is not None:
        value = getattr(importlib.import_module(module), name)
    elif not name.startswith("__") and importlib.util.find_spec(f"keyposes.{name}"):
        value = importlib.import_module(f"keyposes.{name}")  # keyposes.methods, keyposes.io
    else:
        raise AttributeError(f"module 'keyposes' has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))


__all__ = [
    "Analysis",
    "Animation",
    "BVHError",
    "BVHWarning",
    "BatchResults",
    "BatchSummary",
    "Curve",
    "GimbalLockWarning",
    "JointOffsets",
    "JointShares",
    "KeyCurves",
    "KeyposeMatch",
    "LongTakeSelections",
    "ManyAnalysis",
    "RefinedSelections",
    "Reduction",
    "SaliencyDiagram",
    "Selections",
    "Spikes",
    "StoreBusyError",
    "TakeError",
    "TakeResult",
    "analyze",
    "analyze_many",
    "banded",
    "batch",
    "curve_from_animation",
    "detect_events",
    "diagram_distance",
    "error_table",
    "event_scores",
    "fit_keys",
    "joint_offsets",
    "joint_shares",
    "keyframe_gains",
    "load_batch",
    "load_bvh",
    "locators_from_rotations",
    "match_keyposes",
    "nearest_takes",
    "reduce",
    "refined",
    "saliency_diagram",
    "salient_poses",
    "salient_poses_many",
    "sample",
    "segmented",
    "skeleton_error_table",
    "skeleton_playback_errors",
    "speed_minima",
]
