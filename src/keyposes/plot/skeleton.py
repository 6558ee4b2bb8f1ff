"""The animation itself: key poses as stick figures and a joint's trail."""

from __future__ import annotations

import re

import numpy as np

from keyposes.plot._axes import (
    MAX_STRETCH,
    animation_frames,
    check_frames,
    check_ranks,
    new_ax,
    rank_cmap,
    rank_shade,
    whole_numbers,
)


def _view_axes(points):
    """(up, horizontal) unit vectors for a side view of ``points`` (M, J, 3).

    Up is the world axis along which single poses extend most (a standing figure is tallest
    along it); horizontal is the direction of most spread of the joints orthogonal to up,
    oriented so the figure travels left to right.
    """
    extent = np.median(points.max(axis=1) - points.min(axis=1), axis=0)
    up_axis = int(np.argmax(extent))
    up = np.zeros(3)
    up[up_axis] = 1.0
    flat = points.reshape(-1, 3).copy()
    flat[:, up_axis] = 0.0
    flat -= flat.mean(axis=0)
    if np.allclose(flat, 0):
        other = (up_axis + 1) % 3
        h = np.zeros(3)
        h[other] = 1.0
        return up, h
    _, _, vt = np.linalg.svd(flat, full_matrices=False)
    h = vt[0]
    h[up_axis] = 0.0
    h /= np.linalg.norm(h)
    travel = points[-1, 0] - points[0, 0]
    if travel @ h < 0:
        h = -h
    return up, h


def _frame_indices(animation, frames):
    all_frames = getattr(animation, "frames", None)
    frames = np.asarray(frames, dtype=np.int64)
    if all_frames is None:
        return frames
    return np.searchsorted(np.asarray(all_frames), frames)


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
    Up is the world axis along which a pose is tallest; the view looks across the direction
    in which the joints spread most horizontally (the direction of travel for locomotion).
    Heights are kept, so a jump shows as a raised figure above the ground line.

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
    rows = _frame_indices(animation, frames)
    pos, parents = _skeleton_points(animation, rows)
    if pos.shape[0] == 0:
        ax.set_axis_off()
        ax.text(0.5, 0.5, "no key poses to draw: the diagram has no spikes besides its ends "
                "(a smaller sigma finds some)", transform=ax.transAxes, ha="center",
                va="center", color="0.4")
        return ax
    up, h = _view_axes(pos)
    hh = pos @ h
    vv = pos @ up
    hh = hh - hh[:, :1]  # each figure centred on its root
    height = np.median(vv.max(axis=1) - vv.min(axis=1))
    width = np.median(hh.max(axis=1) - hh.min(axis=1))
    gap = max(width * 1.6, height * 0.6, 1e-9)
    ground = vv.min()
    cmap = rank_cmap()
    n_rank = max(int(ranks.max()), 1)
    # Right-side limbs drawn fainter than left ones: a depth cue in the side view.
    right = _right_side(getattr(animation, "names", ()), parents)
    if right.size < parents.size:  # end sites take the side of their joint
        right = np.concatenate([right, right[parents[right.size:]]])
    for slot in range(pos.shape[0]):
        x0 = slot * gap
        colour = cmap(rank_shade(ranks[slot], n_rank))
        for j, p in enumerate(parents):
            if p < 0:
                continue
            ax.plot(
                [x0 + hh[slot, p], x0 + hh[slot, j]],
                [vv[slot, p], vv[slot, j]],
                color=colour,
                alpha=0.45 if right[j] else 1.0,
                linewidth=1.8,
                solid_capstyle="round",
            )
        ax.plot([x0 + hh[slot, 0]], [vv[slot, 0]], "o", color=colour, markersize=3)
        top = vv[slot].max()
        ax.text(x0, top + 0.06 * height, f"#{ranks[slot]}", ha="center", va="bottom",
                fontsize="small", fontweight="bold", color=colour)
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


def _right_side(names, parents):
    """True for joints on the right side (a name starting "Right", "R_", "r_" or "RHip"-like),
    and for every descendant of one."""
    n = len(parents)
    right = np.zeros(n, dtype=bool)
    for j in range(n):
        name = str(names[j]) if j < len(names) else ""
        own = bool(re.match(r"(?i)right|r[_.\s]|R[A-Z]", name))
        right[j] = own or (parents[j] >= 0 and right[parents[j]])
    return right


def plot_trail(
    animation,
    frames=(),
    *,
    joint=None,
    ranks=None,
    frame_range=None,
    ax=None,
    title=None,
):
    """Draw one joint's path, projected on the two directions it moves most in.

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
    ax : matplotlib.axes.Axes, optional
    title : str, optional

    Returns
    -------
    matplotlib.axes.Axes

    Examples
    --------
    >>> import keyposes
    >>> from keyposes.plot import plot_trail
    >>> anim = keyposes.sample("jumps")
    >>> ax = plot_trail(anim, [100, 400, 900])
    """
    all_frames = animation_frames(animation)
    names = list(getattr(animation, "names", []))
    n_joints = np.asarray(animation.positions).shape[1]
    if joint is None:
        j = 0
    elif isinstance(joint, str):
        if joint not in names:
            raise ValueError(f"joint: expected one of the animation's joints, got {joint!r}")
        j = names.index(joint)
    elif isinstance(joint, int | np.integer) and not isinstance(joint, bool | np.bool_):
        j = int(joint)
        if not 0 <= j < n_joints:
            raise ValueError(f"joint: index {j} is outside 0..{n_joints - 1}")
    else:
        raise TypeError(f"joint: expected a joint name or index, got {type(joint).__name__}")
    name = names[j] if j < len(names) else f"joint {j}"
    pos = np.asarray(animation.positions, dtype=float)[:, j, :]
    if frame_range is not None:
        span = whole_numbers(frame_range, "frame_range", "file frame numbers")
        if span.size != 2 or span[1] <= span[0]:
            raise ValueError(f"frame_range: expected (first, last) with last > first, got "
                             f"{frame_range!r}")
        lo, hi = span.tolist()
        keep = (all_frames >= lo) & (all_frames <= hi)
        path, path_frames = pos[keep], all_frames[keep]
        if path_frames.size < 2:
            raise ValueError(f"frame_range: {lo}..{hi} holds {path_frames.size} of the frames "
                             f"{all_frames[0]}..{all_frames[-1]}; a trail needs 2")
    else:
        path, path_frames = pos, all_frames
    frames = check_frames(frames, path_frames)
    ranks = check_ranks(ranks, frames.size)
    ax = new_ax(ax, figsize=(5, 4))
    centre = path.mean(axis=0)
    _, s, vt = np.linalg.svd(path - centre, full_matrices=False)
    share = s**2 / max((s**2).sum(), 1e-300)
    proj = (path - centre) @ vt[:2].T
    # The path fades from light (start) to dark (end), so that its direction reads at a glance.
    from matplotlib.collections import LineCollection

    segments = np.stack([proj[:-1], proj[1:]], axis=1)
    shade = np.linspace(0.25, 0.75, max(len(segments), 1))
    path_line = LineCollection(segments, cmap="Greys", norm=None, linewidths=1.0, zorder=1)
    path_line.set_array(shade)
    path_line.set_clim(0.0, 1.0)
    ax.add_collection(path_line)
    ax.autoscale_view()
    ax.plot(*proj[0], "o", color="0.35", markersize=5, zorder=2, label="start")
    ax.plot(*proj[-1], "s", color="0.35", markersize=5, zorder=2, label="end")
    if frames.size:
        idx = np.searchsorted(path_frames, frames)
        pts = proj[idx]
        cmap = rank_cmap()
        n_rank = max(int(ranks.max()), 1)
        colours = [cmap(rank_shade(r, n_rank)) for r in ranks]
        ax.scatter(pts[:, 0], pts[:, 1], c=colours, s=40, zorder=3, edgecolors="white",
                   linewidths=0.6)
        for (px, py), r, c in zip(pts, ranks, colours, strict=True):
            ax.annotate(str(r), (px, py), xytext=(4, 4), textcoords="offset points",
                        fontsize="x-small", fontweight="bold", color=c)
    spread = np.ptp(proj, axis=0)
    stretched = spread[1] * MAX_STRETCH < spread[0]
    if stretched:
        note = ", stretched"
    else:
        note = ""
        ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel(f"main direction of motion ({100 * share[0]:.0f}% of it)")
    ax.set_ylabel(f"second direction ({100 * share[1]:.0f}%{note})")
    ax.legend(loc="best", fontsize="x-small", frameon=False)
    ax.set_title(title or f"trail of {name}, key poses by rank", fontsize="medium")
    return ax
