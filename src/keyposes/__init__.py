"""keyposes: find the poses that matter in an animation.

Exact Salient Poses keyframe selection for every number of keyframes, and saliency diagrams
whose spikes are the key poses, on plain numpy arrays, with Numba kernels.
"""

from keyposes._sample import sample
from keyposes.analysis import Analysis, analyze
from keyposes.animation import Animation
from keyposes.batch import (  # Dask and pyarrow only when a run starts
    BatchResults,
    BatchSummary,
    TakeError,
    TakeResult,
    batch,
    load_batch,
)
from keyposes.contributions import JointOffsets, JointShares, joint_offsets, joint_shares
from keyposes.curve import Curve, curve_from_animation
from keyposes.diagram import SaliencyDiagram, Spikes, saliency_diagram
from keyposes.distance import KeyposeMatch, diagram_distance, match_keyposes
from keyposes.errors import error_table
from keyposes.events import detect_events, event_scores, speed_minima
from keyposes.exceptions import BVHError, BVHWarning, StoreBusyError
from keyposes.gain import keyframe_gains
from keyposes.io.bvh import load_bvh
from keyposes.methods.banded import banded
from keyposes.methods.result import LongTakeSelections
from keyposes.methods.segmented import segmented
from keyposes.reduction import GimbalLockWarning, KeyCurves, Reduction, fit_keys, reduce
from keyposes.selection import Selections, salient_poses

__version__ = "0.1.0"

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
    "Reduction",
    "SaliencyDiagram",
    "Selections",
    "Spikes",
    "StoreBusyError",
    "TakeError",
    "TakeResult",
    "analyze",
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
    "match_keyposes",
    "reduce",
    "saliency_diagram",
    "salient_poses",
    "sample",
    "segmented",
    "speed_minima",
]
