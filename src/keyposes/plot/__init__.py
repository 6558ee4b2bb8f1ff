"""Pictures of saliency diagrams, keyframe errors, key poses and motion trails.

matplotlib is imported only when a function here is called; install it with
``pip install "keyposes[plot]"``.

Every ``plot_*`` function that draws one panel takes an optional matplotlib ``Axes`` (``ax``)
and returns it; without one it makes a new figure with ``matplotlib.pyplot``. The figure-level
functions (`plot_summary`, `plot_compare`, `plot_selections`) return a ``Figure`` made without
pyplot (nothing global, safe in loops and servers); save it with `save_figure`.

Frames in the arguments are the file's frame numbers (``Analysis.frames``); with
``frame_time`` the time axis is in seconds, ``(frame - first_frame) * frame_time``.
"""

from keyposes.plot.diagram import plot_diagram, plot_errors
from keyposes.plot.figures import plot_compare, plot_selections, plot_summary, save_figure
from keyposes.plot.joints import plot_joint_shares
from keyposes.plot.reduction import plot_reduction
from keyposes.plot.skeleton import plot_poses
from keyposes.plot.trail import plot_trail

__all__ = [
    "plot_compare",
    "plot_diagram",
    "plot_errors",
    "plot_joint_shares",
    "plot_poses",
    "plot_reduction",
    "plot_selections",
    "plot_summary",
    "plot_trail",
    "save_figure",
]
