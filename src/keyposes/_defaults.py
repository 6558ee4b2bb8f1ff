"""Every default of the library, written once (the CLI and batch read them from here).

Plain constants only: importing this module must stay cheap (no numba, no scipy), so that
``keyposes --help`` can show the defaults without compiling or loading anything.
"""

from __future__ import annotations

#: Gaussian blur of a saliency diagram, in frames.
SIGMA = 2.0

#: The long-take methods. ``method="auto"`` runs the exact method up to AUTO_EXACT_MAX frames
#: while the machine has the memory (the table-free lazy DP, benchmarks/bench_lazy.py on this
#: project's 2-core machine, quiet, 2026-12-22: 1.5 GB and 8.3 s on one thread, 6.8 s on two
#: at 10,000 frames; 5.5 GB and 36 s / 32 s at 20,000; about twice the time when the machine
#: is busy, see methods.exact.needs), the refined method beyond (methods.auto_choice).
METHODS = ("auto", "exact", "banded", "segmented", "refined")
AUTO_EXACT_MAX = 20000
#: The automatic step (the command line's --step auto, the Blender extension's): the
#: smallest step whose estimated work (methods.work, in table-kernel evaluations of 0.7 ns
#: each here) stays below this, about 3 s on this project's 2-core machine.
AUTO_BUDGET = 4.0e9
#: For a value function whose exact method also keeps every interval's fit (error="cubic":
#: 60 N^2 bytes, 1.5 GB at 5,000 frames; methods.exact.needs), "auto" runs the exact method
#: up to this many frames, the value function's long-take method beyond.
AUTO_FIT_MAX = 5000
#: Refined method (small k on long takes): the exact DP on every s-th frame, s the smallest
#: step leaving at most REFINE_FRAMES frames, for k up to REFINE_K (and up to the segmented
#: variant's smallest k); the k up to REFINE_K (its refine_k) then refined within +-s frames
#: at full resolution: each refined k costs O(N) (about 10-15 passes over the frames,
#: ~0.06 s per 100,000 frames of 31 joints), so refining a fixed number of them keeps the method
#: linear in N (refining every k up to the segmented variant's smallest, about N / 500,
#: made it quadratic: 75 s at 100,000 frames). REFINE_CERTIFY: whether it also runs the
#: banded DP to certify larger k (as long again as the rest at 100,000 frames; off).
REFINE_FRAMES = 3000
REFINE_K = 50
REFINE_CERTIFY = False
#: Segmented variant: window length (frames) and cut threshold (a fraction of the highest
#: spike in the window's later half).
WINDOW = 600
THRESHOLD = 0.5
#: Banded DP: the longest interval computed (frames), and its default largest k (2 bytes of
#: back-pointer per frame and k: k <= this many, or 6 times the fewest keyframes the band
#: can reach).
BAND = 300
BANDED_K_MAX = 2000

#: curve_from_animation's parts by default (also the command line's --mode): joint positions
#: only, which answers a typical take (3,000 frames, 31 joints) in seconds; rotation locators
#: on every joint cost O(N^3) each.
CURVE_MODE = "translation"
#: The fewest frames an analysis of a take takes (both ends and one frame between them): the
#: command line, batch runs and the Blender extension refuse shorter takes alike.
MIN_FRAMES = 3

#: Rotation locators: radius as a fraction of the skeleton's size (its rest-pose height).
RADIUS_FRACTION = 0.1

#: The error table's default value function (keyposes.values.REGISTRY lists them all).
ERROR = "interp"
#: What the selection minimises over a set's intervals (the first the default): the largest
#: interval error (Salient Poses' minimax) or their sum (the additive objective).
OBJECTIVES = ("max", "sum")
#: An interval's error from its in-between frames' errors (the first the default): the
#: largest, or the mean.
INTERVALS = ("max", "mean")
#: The skeleton playback error of a frame from its joints' distances (the first the
#: default): the root of their sum of squares, their mean or their sum.
SKELETON_JOINTS = ("norm", "mean", "sum")

#: Keyframe reduction (keyposes.reduce, fit_keys): tangent modes, the first fit_keys' default
#: ("linear": straight lines between the keys; reduce slerps quaternion rotations).
TANGENTS = ("continuous", "broken", "linear")
#: reduce's tangents (fit_keys keeps TANGENTS[0]): broken, independent in- and out-slopes per
#: segment, had the smaller max and mean joint error than continuous ones at every k = 2, 5,
#: 10, 20% of the frames on the four takes of benchmarks/bench_reduce.py, with any keys
#: (optimal, uniform, Douglas-Peucker), e.g. 1.29 vs 1.78 on the bundled clip at 2%.
REDUCE_TANGENTS = "broken"
#: The selection error `keyposes reduce` chooses its keys by when the curve is joint positions
#: (--mode translation; other modes keep ERROR): the cubic fitted to each interval, what the
#: reduction plays between two keys. On the four takes of benchmarks/bench_reduce.py at
#: k = 2, 5, 10, 20% its keys, fitted with broken tangents and quaternion rotations, had the
#: smaller max joint error than the straight-line-optimal keys in 16 of 16 rows (e.g. the
#: bundled clip at 5%: 0.181 against 0.291). It also seeds the refinement (REDUCE_REFINE)
#: best: refined from the interp keys (the table-free DP, 7-11x less selection time) the max
#: was larger in 8 of the 16 rows (up to 2.7x, the clip at 10%: 0.111 against 0.0415), smaller
#: in 1 (bench_reduce.py --seeds cubic interp line, 2026-12-24 19:31).
REDUCE_ERROR = "cubic"
#: Frames each key may move by in `keyposes reduce`'s key refinement (reduction/refine.py:
#: a corridor DP on the reduction's own playback error, then on its mean under that max);
#: 0 keeps the selection's keys (the library's reduce(refine=0) default: it keeps the keys it
#: is given). On the four takes of benchmarks/bench_reduce.py at k = 2, 5, 10, 20% the
#: refinement from the --error cubic keys lowered the max joint error in 16 of 16 rows
#: (window 3: 0.181 -> 0.137 on the bundled clip at 5%; window 10: 0.117), at about 1 s of
#: CPU on the clip (its selection takes ~20 s).
REDUCE_REFINE = 10
#: How reduce fits rotations, the first the default: each joint's local rotation as a
#: unit-quaternion curve (no gimbal lock; what glTF and Blender quaternion F-curves play), or
#: the file's Euler channels one by one.
ROTATION_FORMS = ("quaternion", "euler")
#: A joint is near gimbal lock where the middle angle of its Tait-Bryan Euler channels is
#: within this many degrees of +-90; a fit missing its angles there by more than
#: GIMBAL_BAD_FIT degrees is reported (GimbalLockWarning).
GIMBAL_MARGIN = 10.0
GIMBAL_BAD_FIT = 1.0
#: glTF export: rotations keyed at the reduction's keys, or at every frame; samplers
#: CUBICSPLINE (the reduction's curves) or LINEAR at every frame (plays alike everywhere,
#: Blender's importer included, which ignores CUBICSPLINE tangents).
GLTF_ROTATION_KEYS = ("keys", "frames")
GLTF_INTERPOLATIONS = ("cubic", "linear")

#: Saliency diagrams (docs/paper.md §1): how an optimal k-set's weight is spread over its
#: frames (the first the default); a gain at most GAIN_RTOL * E[0, N - 1] counts as 0.
WEIGHTINGS = ("uniform", "gain")
GAIN_RTOL = 1e-9
#: Comparing diagrams (§2): the common time axes (the first the default of diagram_distance),
#: key poses matched per take, the largest offset of a matched pair as a fraction of the
#: longer take's span.
DIAGRAM_AXES = ("frames", "normalized", "seconds")
MATCH_N = 10
#: Comparing takes of different lengths (match_keyposes, nearest_takes, compare --axis): time
#: as a fraction of each take.
TAKES_AXIS = "normalized"
MATCH_OFFSET_FRACTION = 0.1
#: Pictures (keyposes.plot and the command line): the panels of a summary, the key poses
#: marked on a diagram and the stick figures drawn.
PANELS = ("diagram", "errors", "poses", "trail")
SHOWN_KEYPOSES = 10
SHOWN_POSES = 8
#: Events (§4): a foot is down within CONTACT_HEIGHT skeleton sizes of its lowest height (the
#: take's 2nd percentile) and slower than CONTACT_SPEED sizes per second; contacts and
#: flights shorter than MIN_PHASE seconds are jitter; root extremes need ROOT_PROMINENCE
#: sizes, hand speed minima HAND_PROMINENCE sizes per second; speeds are smoothed by a
#: Gaussian of EVENT_SMOOTH seconds.
CONTACT_HEIGHT = 0.04
CONTACT_SPEED = 0.6
MIN_PHASE = 0.05
ROOT_PROMINENCE = 0.02
HAND_PROMINENCE = 0.3
EVENT_SMOOTH = 0.02

#: The most bytes load_bvh reads (and a gzip file may inflate to): 1 GiB, about 1.7 million
#: frames of a 31-joint take.
MAX_BVH_BYTES = 2**30
