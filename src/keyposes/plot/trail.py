"""A joint's path through the take, in an animator's side view or top view."""

from __future__ import annotations

import numpy as np

from keyposes.plot._axes import (
    animation_frames,
    check_frames,
    check_ranks,
    new_ax,
    rank_cmap,
    rank_shade,
    whole_numbers,
)
from keyposes.plot._view import figure_height, up_axis, view_basis

VIEWS = ("side", "top")


def plot_trail(
    animation,
    frames=(),
    *,
    joint=None,
    ranks=None,
    frame_range=None,
    view="side",
    ax=None,
    title=None,
):
    """Draw one joint's path: forward distance against height (side) or sideways (top).

    Parameters
    ----------
    animation : Animation
        From `keyposes.load_bvh` (uses ``positions``, ``names``).
    frames : array_like of int, optional
        File frame numbers of key poses to mark on the path, coloured and labelled by rank;
        each must be on the path drawn (inside ``frame_range``).
    joint : str or int, optional
        Joint name or index (default: the root, joint 0).
    ranks : array_like of int, optional
        Rank of each key pose (same order as ``frames``; default 1, 2, ...).
    frame_range : (int, int), optional
        First and last file frame numbers of the path drawn (default: all).
    view : {"side", "top"}, default "side"
        Side: forward distance against height above the lowest point of the take; top:
        forward distance against the sideways distance (left up). Forward is the take's main
        direction of travel, or the way the figure faces when it stays in place; both axes
        have the same scale.
    ax : matplotlib.axes.Axes, optional
    title : str, optional

    Returns
    -------
    matplotlib.axes.Axes
        Axes in the file's units, with a second scale in % of the figure's height.

    Examples
    --------
    >>> import keyposes
    >>> from keyposes.plot import plot_trail
    >>> anim = keyposes.sample("jumps")
    >>> ax = plot_trail(anim, [100, 400, 900])
    >>> ax.get_xlabel(), ax.get_ylabel()
    ('forward (file units)', 'height (file units)')
    """
    if view not in VIEWS:
        raise ValueError(f"view must be 'side' or 'top', got {view!r}")
    all_frames = animation_frames(animation)
    positions = np.asarray(animation.positions, dtype=float)
    names = list(getattr(animation, "names", []))
    j = _joint_index(joint, names, positions.shape[1])
    name = names[j] if j < len(names) else f"joint {j}"
    keep = _frame_range(frame_range, all_frames)
    path, path_frames = positions[keep, j, :], all_frames[keep]
    frames = check_frames(frames, path_frames)
    ranks = check_ranks(ranks, frames.size)
    ax = new_ax(ax, figsize=(5, 4))
    up, forward, left = view_basis(positions, names)
    u = up_axis(positions)
    ground = positions[..., u].min()
    x = (path - path[0]) @ forward
    y = path @ up - ground if view == "side" else (path - path[0]) @ left
    _draw_path(ax, np.c_[x, y])
    if frames.size:
        _mark(ax, np.c_[x, y][np.searchsorted(path_frames, frames)], ranks)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("forward (file units)")
    ax.set_ylabel("height (file units)" if view == "side" else "to the left (file units)")
    height = figure_height(positions, u)
    if height > 0:
        sec = ax.secondary_yaxis("right", functions=(lambda v: 100 * v / height,
                                                     lambda p: p * height / 100))
        sec.set_ylabel("% of figure height", fontsize="small")
        sec.tick_params(labelsize="small")
    ax.legend(loc=_free_corner(ax, np.c_[x, y]), fontsize="x-small", frameon=False)
    ax.set_title(title or f"trail of {name}, {view} view, key poses by rank",
                 fontsize="medium")
    return ax


# The legend's candidate corners, in order of preference, and the box its two small entries
# take there (fractions of the axes: x from, x to, y from, y to).
CORNERS = (
    ("upper right", (0.75, 1.0, 0.84, 1.0)),
    ("upper left", (0.0, 0.25, 0.84, 1.0)),
    ("lower right", (0.75, 1.0, 0.0, 0.16)),
    ("lower left", (0.0, 0.25, 0.0, 0.16)),
)


def _free_corner(ax, pts):
    """The corner whose legend-sized box holds the fewest of ``pts`` (the path and its
    marks), the first such in CORNERS: matplotlib's ``loc="best"`` made cheap (it tests
    every candidate box against every vertex at the draw, a tenth of the trail's drawing
    time). The limits are those of the draw (``apply_aspect``: the equal aspect widens
    one axis's data limits)."""
    ax.apply_aspect()
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    u = (pts[:, 0] - x0) / ((x1 - x0) or 1.0)
    v = (pts[:, 1] - y0) / ((y1 - y0) or 1.0)
    counts = [int(((u >= a) & (u <= b) & (v >= c) & (v <= d)).sum())
              for _, (a, b, c, d) in CORNERS]
    return CORNERS[counts.index(min(counts))][0]


def _joint_index(joint, names, n_joints):
    if joint is None:
        return 0
    if isinstance(joint, str):
        if joint not in names:
            raise ValueError(f"joint must be one of the animation's joints, got {joint!r}")
        return names.index(joint)
    if isinstance(joint, int | np.integer) and not isinstance(joint, bool | np.bool_):
        if not 0 <= int(joint) < n_joints:
            raise ValueError(f"joint must be an index in 0..{n_joints - 1}, got {int(joint)}")
        return int(joint)
    raise TypeError(f"joint must be a joint name or index, got {type(joint).__name__}")


def _frame_range(frame_range, all_frames):
    """Mask of the frames the trail covers."""
    if frame_range is None:
        return np.ones(all_frames.size, dtype=bool)
    span = whole_numbers(frame_range, "frame_range", "file frame numbers")
    if span.size != 2 or span[1] <= span[0]:
        raise ValueError(f"frame_range must be (first, last) with last > first, got "
                         f"{frame_range!r}")
    lo, hi = span.tolist()
    keep = (all_frames >= lo) & (all_frames <= hi)
    if keep.sum() < 2:
        raise ValueError(f"frame_range must hold at least 2 of the frames "
                         f"{all_frames[0]}..{all_frames[-1]} (a trail needs 2), got {lo}..{hi} "
                         f"holding {keep.sum()}")
    return keep


def _draw_path(ax, proj, pieces=60):
    """The path, fading from light (start) to dark (end) so its direction reads at once:
    ``pieces`` polylines of rising grey (one segment per frame drew the same fade, slower)."""
    from matplotlib.collections import LineCollection

    cuts = np.unique(np.linspace(0, len(proj) - 1, pieces + 1).round().astype(np.int64))
    lines = [proj[a : b + 1] for a, b in zip(cuts[:-1], cuts[1:], strict=True)] or [proj]
    line = LineCollection(lines, cmap="Greys", norm=None, linewidths=1.2, zorder=1,
                          capstyle="round", joinstyle="round")
    line.set_array(np.linspace(0.3, 0.8, len(lines)))
    line.set_clim(0.0, 1.0)
    ax.add_collection(line)
    ax.autoscale_view()
    ax.plot(*proj[0], "o", color="0.35", markersize=5, zorder=2, label="start")
    ax.plot(*proj[-1], "s", color="0.35", markersize=5, zorder=2, label="end")


def _mark(ax, pts, ranks):
    cmap = rank_cmap()
    n_rank = max(int(ranks.max()), 1)
    colours = [cmap(rank_shade(r, n_rank)) for r in ranks]
    ax.scatter(pts[:, 0], pts[:, 1], c=colours, s=40, zorder=3, edgecolors="white",
               linewidths=0.6)
    for (px, py), r, c in zip(pts, ranks, colours, strict=True):
        ax.annotate(str(r), (px, py), xytext=(4, 4), textcoords="offset points",
                    fontsize="x-small", fontweight="bold", color=c)
