"""Key poses as stick figures, side by side in time order, in the take's side view."""

from __future__ import annotations

import numpy as np

from keyposes.plot._axes import (
    animation_frames,
    check_frames,
    check_ranks,
    new_ax,
    rank_cmap,
    rank_shade,
)
from keyposes.plot._view import drawn_joints, head_joint, right_side, view_basis


def plot_poses(
    animation,
    frames,
    *,
    ranks=None,
    frame_time=None,
    first_frame=0,
    ax=None,
    title=None,
):
    """Draw poses as stick figures side by side in time order, seen from the side.

    Parameters
    ----------
    animation : Animation
        From `keyposes.load_bvh` (uses ``positions`` (N, J, 3) and ``parents`` (J,)).
    frames : array_like of int
        File frame numbers of the poses (any order; drawn in time order). For an animation
        from `keyposes.load_bvh` they run from 0 to ``n_frames - 1``; others raise a
        ValueError.
    ranks : array_like of int, optional
        Rank of each pose (same order as ``frames``), printed above it. Default: 1, 2, ...
        in the order given (most salient first, as ``Analysis.keyposes`` returns them).
    frame_time : float, optional
        Seconds per frame, to print each pose's time.
    first_frame : int, default 0
        The file's frame number at time 0.
    ax : matplotlib.axes.Axes, optional
    title : str, optional

    Returns
    -------
    matplotlib.axes.Axes

    Notes
    -----
    Up is the world axis along which a pose is tallest; forward (left to right) is the take's
    main direction of travel, or the way the figure faces when it stays in place (see
    ``keyposes.plot._view.view_basis``). Heights are kept, so a jump shows as a raised figure
    above the ground line. Fingers, eyes, jaw and tongue are left out; the head is a disc.

    Examples
    --------
    >>> import keyposes
    >>> from keyposes.plot import plot_poses
    >>> anim = keyposes.sample("jumps")
    >>> ax = plot_poses(anim, [100, 400, 900], frame_time=anim.frame_time)
    """
    frames = check_frames(frames, animation_frames(animation))
    ranks = check_ranks(ranks, frames.size)
    ax = new_ax(ax, figsize=(max(4, 1.2 * frames.size), 3))
    order = np.argsort(frames, kind="stable")
    frames, ranks = frames[order], ranks[order]
    pos, parents = _skeleton_points(animation, np.asarray(frames, dtype=np.int64))
    if pos.shape[0] == 0:
        ax.set_axis_off()
        ax.text(0.5, 0.5, "no key poses to draw: the diagram has no spikes besides its ends "
                "(a smaller sigma finds some)", transform=ax.transAxes, ha="center",
                va="center", color="0.4")
        return ax
    names = list(getattr(animation, "names", ()))
    up, forward, _ = view_basis(animation.positions, names)
    hh = pos @ forward
    vv = pos @ up
    hh = hh - hh[:, :1]  # each figure centred on its root
    height = np.median(vv.max(axis=1) - vv.min(axis=1))
    width = np.median(hh.max(axis=1) - hh.min(axis=1))
    gap = max(width * 1.6, height * 0.6, 1e-9)
    ground = vv.min()
    keep, right, head = _figure_parts(names, parents)
    cmap = rank_cmap()
    n_rank = max(int(ranks.max()), 1)
    for slot in range(pos.shape[0]):
        x0 = slot * gap
        colour = cmap(rank_shade(ranks[slot], n_rank))
        _stick_figure(ax, x0 + hh[slot], vv[slot], parents, keep, right, colour)
        if head is not None:  # a filled disc: which end is the head reads at a glance
            from matplotlib.patches import Circle

            centre = (x0 + hh[slot, head].mean(), vv[slot, head].mean())
            ax.add_patch(Circle(centre, 0.06 * height, color=colour, zorder=3))
        ax.text(x0, vv[slot].max() + 0.06 * height, f"#{ranks[slot]}", ha="center",
                va="bottom", fontsize="small", fontweight="bold", color=colour)
        caption = f"frame {frames[slot]}"
        if frame_time:
            caption += f"\n{(frames[slot] - first_frame) * frame_time:.2f} s"
        ax.text(x0, ground - 0.05 * height, caption, ha="center", va="top", fontsize="x-small",
                color="0.3")
    ax.axhline(ground, color="0.7", linewidth=0.8, zorder=0)
    ax.set_xlim(-gap / 2, (pos.shape[0] - 0.5) * gap)
    ax.set_ylim(ground - 0.32 * height, vv.max() + 0.3 * height)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xticks([])
    ax.set_yticks([])
    for side in ("top", "right", "left", "bottom"):
        ax.spines[side].set_visible(False)
    ax.set_title(title or "key poses in time order (#rank), side view", fontsize="medium")
    return ax


def _figure_parts(names, parents):
    """(joints drawn, right-side joints, the head's points or None) for points whose first
    ``len(names)`` are joints and the rest end sites (which follow their joint)."""
    n_joints = min(len(names), parents.size)
    keep = drawn_joints(names[:n_joints], parents[:n_joints])
    right = right_side(names[:n_joints], parents[:n_joints])
    if parents.size > n_joints:  # end sites take the side and the fate of their joint
        joint = parents[n_joints:]
        keep = np.concatenate([keep, keep[joint]])
        right = np.concatenate([right, right[joint]])
    head = head_joint(names[:n_joints])
    if head is not None:  # the middle of the head: between the joint and its end site
        tops = [n_joints + e for e, j in enumerate(parents[n_joints:]) if j == head]
        head = [head, *tops[:1]]
    return keep, right, head


def _stick_figure(ax, x, y, parents, keep, right, colour):
    """One figure's bones; right-side limbs fainter than left ones (a depth cue).

    The bones are one LineCollection (one segment each, drawn in joint order like separate
    lines; a Line2D per bone took most of the figures' time) and the root one marker, both
    made directly rather than by ``ax.plot`` and added without autoscaling: the caller sets
    the limits."""
    from matplotlib.collections import LineCollection
    from matplotlib.colors import to_rgba
    from matplotlib.lines import Line2D

    bones = [j for j, p in enumerate(parents) if p >= 0 and keep[j]]
    if bones:
        segments = [((x[parents[j]], y[parents[j]]), (x[j], y[j])) for j in bones]
        colours = [to_rgba(colour, 0.45 if right[j] else 1.0) for j in bones]
        ax.add_collection(LineCollection(segments, colors=colours, linewidths=2.8,
                                         capstyle="round", zorder=2), autolim=False)
    ax.add_line(Line2D([x[0]], [y[0]], marker="o", linestyle="none", color=colour,
                       markersize=4, zorder=2))


def _skeleton_points(animation, rows):
    """Joint positions of the frames at ``rows``, plus the end sites where the animation has
    them (head top, finger and toe tips): ((M, J + E, 3), parents (J + E,))."""
    pos = np.asarray(animation.positions, dtype=float)[rows]
    parents = np.asarray(animation.parents, dtype=np.int64)
    ends = getattr(animation, "end_sites", ())
    rotations = getattr(animation, "rotations", None)
    if not len(ends) or rotations is None:
        return pos, parents
    joint = np.array([int(j) for j, _ in ends], dtype=np.int64)
    offset = np.array([np.asarray(o, dtype=float) for _, o in ends])  # (E, 3)
    q = np.asarray(rotations, dtype=float)[rows][:, joint]  # (M, E, 4), scalar last
    u, w = q[..., :3], q[..., 3:]
    t = 2.0 * np.cross(u, offset)
    tips = pos[:, joint] + offset + w * t + np.cross(u, t)
    return np.concatenate([pos, tips], axis=1), np.concatenate([parents, joint])
