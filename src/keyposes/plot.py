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

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from keyposes._files import replace_atomically

__all__ = [
    "plot_compare",
    "plot_diagram",
    "plot_errors",
    "plot_poses",
    "plot_selections",
    "plot_summary",
    "plot_trail",
    "save_figure",
]

PANELS = ("diagram", "errors", "poses", "trail")
# Colours: the diagram, raw weights, spikes (ranked), the trail.
LINE = "#1f4e99"
RAW = "#9aa5b1"
SPIKE = "#d1495b"
RANK_CMAP = "plasma"
# A trail whose second direction spans less than 1/MAX_STRETCH of its first is drawn with
# unequal scales (else it would be a flat line); its axis label says so.
MAX_STRETCH = 4.0


def _mpl():
    try:
        import matplotlib  # noqa: F401
        from matplotlib.figure import Figure
    except ImportError as e:  # pragma: no cover - exercised only without matplotlib
        raise ImportError(
            'keyposes.plot needs matplotlib; install it with: pip install "keyposes[plot]"'
        ) from e
    return Figure


def _new_ax(ax, figsize=(8, 3)):
    if ax is not None:
        return ax
    _mpl()
    import matplotlib.pyplot as plt

    _, ax = plt.subplots(figsize=figsize, layout="constrained")
    return ax


def _parts(result, name="result"):
    """(diagram, selections or None, frame numbers) of an Analysis or a SaliencyDiagram."""
    diag = getattr(result, "diagram", result)
    if not (hasattr(diag, "values") and callable(getattr(diag, "keyposes", None))):
        raise TypeError(f"{name}: expected an Analysis (from keyposes.analyze) or a "
                        f"SaliencyDiagram, got {type(result).__name__}")
    if hasattr(result, "diagram"):
        diag = result.diagram
        sel = getattr(result, "selections", None)
        frames = np.asarray(getattr(result, "frames", np.arange(len(diag.values))))
    else:
        diag, sel = result, None
        frames = np.arange(len(diag.values))
    return diag, sel, frames


def _whole_numbers(values, name, what):
    """``values`` as a flat int64 array; integral floats are accepted, others refused."""
    arr = np.asarray(values)
    if arr.size == 0:
        return np.zeros(0, dtype=np.int64)
    if arr.ndim != 1:
        raise ValueError(f"{name}: expected a flat sequence of {what}, got shape {arr.shape}")
    if arr.dtype.kind not in "iu":
        whole = (arr.dtype.kind == "f" and np.isfinite(arr).all()
                 and (arr == np.round(arr)).all())
        if not whole:
            raise TypeError(f"{name}: expected whole {what}, got {arr[:4].tolist()}")
    return arr.astype(np.int64)


def _check_frames(frames, valid, name="frames"):
    """File frame numbers, each one of ``valid`` (the sorted frames there are)."""
    arr = _whole_numbers(frames, name, "file frame numbers")
    valid = np.asarray(valid)
    bad = arr[~np.isin(arr, valid)]
    if bad.size:
        span = f"{valid[0]}..{valid[-1]}" if valid.size else "none"
        raise ValueError(f"{name}: frame {bad[0]} is not among the frames {span} (file frame "
                         f"numbers, the first frame is {valid[0] if valid.size else 0})")
    return arr


def _check_ranks(ranks, n, name="ranks"):
    """One positive whole rank per pose (default 1, 2, ...)."""
    if ranks is None:
        return np.arange(1, n + 1)
    arr = _whole_numbers(ranks, name, "ranks")
    if arr.size != n:
        raise ValueError(f"{name}: expected one rank per frame ({n}), got {arr.size}")
    if arr.size and arr.min() < 1:
        raise ValueError(f"{name}: ranks start at 1, got {arr.min()}")
    return arr


def _animation_frames(animation):
    """The file frame numbers of an animation's rows (its ``frames``, or 0..N-1)."""
    if not hasattr(animation, "positions") or not hasattr(animation, "parents"):
        raise TypeError(f"animation: expected an Animation (from keyposes.load_bvh), got "
                        f"{type(animation).__name__}")
    n = np.asarray(animation.positions).shape[0]
    return np.asarray(getattr(animation, "frames", None)
                      if getattr(animation, "frames", None) is not None else np.arange(n))


def _xaxis(frames, frame_time, first_frame):
    frames = np.asarray(frames, dtype=float)
    if frame_time:
        return (frames - first_frame) * frame_time, "time (s)"
    return frames, "frame"


def _frame_axis(ax, frame_time, first_frame):
    """A secondary x axis on top, in frame numbers, for an axis in seconds."""
    if not frame_time:
        return None
    sec = ax.secondary_xaxis(
        "top",
        functions=(
            lambda t: t / frame_time + first_frame,
            lambda f: (f - first_frame) * frame_time,
        ),
    )
    sec.set_xlabel("frame", fontsize="small")
    sec.tick_params(labelsize="small")
    return sec


def plot_diagram(
    result,
    *,
    n=10,
    keyposes=None,
    frame_time=None,
    first_frame=0,
    ax=None,
    title=None,
    label=None,
    show_raw=True,
    frame_axis=True,
    color=LINE,
):
    """Draw a saliency diagram: blurred saliency over time, its spikes numbered by rank.

    Parameters
    ----------
    result : Analysis or SaliencyDiagram
        The output of `keyposes.analyze` (its ``frames`` give the x axis) or a diagram alone
        (x axis in 0-based curve frames).
    n : int, default 10
        Number of key poses (spikes) marked, most salient first.
    keyposes : array_like of int, optional
        Curve indices of the spikes to mark instead of ``diagram.keyposes(n)``.
    frame_time : float, optional
        Seconds per frame. Given, the x axis is in seconds with frame numbers on top.
    first_frame : int, default 0
        The file's frame number at time 0.
    ax : matplotlib.axes.Axes, optional
        Where to draw; a new figure if omitted.
    title, label : str, optional
        Axes title; legend label of the curve.
    show_raw : bool, default True
        Draw the raw (unblurred) weights faintly beneath, on their own scale (right axis).
    frame_axis : bool, default True
        Add the secondary frame-number axis on top (only with ``frame_time``).
    color : color, optional
        Colour of the diagram.

    Returns
    -------
    matplotlib.axes.Axes

    Examples
    --------
    >>> import numpy as np, keyposes
    >>> from keyposes.plot import plot_diagram
    >>> t = np.linspace(0, 2 * np.pi, 120)
    >>> res = keyposes.analyze(np.c_[np.cos(t), np.sin(2 * t)])
    >>> ax = plot_diagram(res, n=4, frame_time=1 / 30)
    """
    ax = _new_ax(ax)
    diag, _, frames = _parts(result)
    values = np.asarray(diag.values, dtype=float)
    x, xlabel = _xaxis(frames, frame_time, first_frame)
    if keyposes is None:
        keyposes = diag.keyposes(n)
    kp = _whole_numbers(keyposes, "keyposes", "curve indices")[: n if n is not None else None]
    if kp.size and not (0 <= kp.min() and kp.max() < values.size):
        bad = kp[(kp < 0) | (kp >= values.size)][0]
        raise ValueError(f"keyposes: curve index {bad} is outside 0..{values.size - 1} (indices "
                         f"into the diagram, not file frame numbers)")

    if show_raw:
        raw = np.asarray(diag.raw, dtype=float)
        twin = ax.twinx()
        # One stepped polygon (not N bars): as readable and drawn in milliseconds.
        twin.fill_between(x, raw, step="mid", color=RAW, alpha=0.4, linewidth=0,
                          label="raw weight")
        # Frames 0 and N-1 are in every optimal set: scale to the inner frames.
        inner = raw[1:-1] if raw.size > 4 else raw
        twin.set_ylim(0, max(inner.max(), 1e-300) * 1.25)
        twin.set_ylabel("raw weight", color=RAW, fontsize="small")
        twin.tick_params(axis="y", colors=RAW, labelsize="small")
        twin.spines["right"].set_color(RAW)
        # The diagram in front of its raw weights.
        ax.set_zorder(twin.get_zorder() + 1)
        ax.patch.set_visible(False)

    ax.fill_between(x, values, color=color, alpha=0.12, linewidth=0)
    ax.plot(x, values, color=color, linewidth=1.4, label=label or "saliency (blurred)")
    # The ends carry the weight of every optimal set; scale to the inside so that the spikes
    # use the height, and say when the ends go off the top.
    margin = int(3 * float(getattr(diag, "sigma", 2.0))) + 2
    inner = values[margin:-margin] if values.size > 4 * margin else values
    top = max(inner.max() if inner.size else 0.0, values[kp].max() if kp.size else 0.0)
    if top <= 0:
        top = values.max() if values.size else 1.0
    ends_clipped = bool(values.size) and values.max() > top * 1.18
    if kp.size:
        ax.plot(x[kp], values[kp], "v", color=SPIKE, markersize=6, zorder=3,
                label="key poses (rank)")
        for rank, i in enumerate(kp, start=1):
            ax.annotate(
                str(rank),
                (x[i], values[i]),
                xytext=(0, 5),
                textcoords="offset points",
                ha="center",
                va="bottom",
                fontsize="small",
                fontweight="bold" if rank <= 3 else "normal",
                color=SPIKE,
            )
    ax.set_ylim(0, top * 1.18 if top > 0 else 1.0)
    if ends_clipped:
        ax.text(0.012, 0.975, "end frames off scale", transform=ax.transAxes, ha="left",
                va="top", fontsize="x-small", color="0.45")
    ax.set_xlim(x[0], x[-1])
    ax.set_xlabel(xlabel)
    ax.set_ylabel("saliency")
    if frame_time and frame_axis:
        _frame_axis(ax, frame_time, first_frame)
    if title:
        ax.set_title(title, fontsize="medium")
    return ax


def plot_errors(result, *, mark=(), ax=None, log=None, title=None, units=None):
    """Draw the C_k curve: the minimax error of the optimal k keyframes against k.

    Parameters
    ----------
    result : Analysis or Selections
        The output of `keyposes.analyze` or `keyposes.salient_poses`.
    mark : sequence of int, optional
        Values of k to highlight (e.g. the ones `keyposes select` printed); each must be a
        computed k (``selections.ks``).
    ax : matplotlib.axes.Axes, optional
        Where to draw; a new figure if omitted.
    log : bool, optional
        Logarithmic axes. By default y is logarithmic when the positive errors span more than
        two decades, x when k spans more than 100 values.
    title : str, optional
    units : str, optional
        Unit of the error (e.g. "cm"), shown in the axis label (default "data units").

    Returns
    -------
    matplotlib.axes.Axes

    Examples
    --------
    >>> import numpy as np, keyposes
    >>> from keyposes.plot import plot_errors
    >>> t = np.linspace(0, 2 * np.pi, 80)
    >>> sel = keyposes.salient_poses(keyposes.error_table(np.c_[np.cos(t), np.sin(3 * t)]))
    >>> ax = plot_errors(sel, mark=[5, 10])
    """
    sel = getattr(result, "selections", result)
    if not (hasattr(sel, "ks") and hasattr(sel, "errors")):
        raise TypeError(f"result: expected an Analysis or Selections, got "
                        f"{type(result).__name__}")
    ks = np.asarray(sel.ks, dtype=np.int64)
    mark = _whole_numbers(mark, "mark", "numbers of keyframes k")
    missing = mark[~np.isin(mark, ks)]
    if missing.size:
        span = f"{ks.min()}..{ks.max()}" if ks.size else "none"
        raise ValueError(f"mark: k={missing[0]} was not computed (computed k: {span})")
    ax = _new_ax(ax, figsize=(5, 3.5))
    errs = np.asarray(sel.errors, dtype=float)[ks]
    ok = np.isfinite(errs)
    ks, errs = ks[ok], errs[ok]
    pos = errs > 0
    logy = log
    if logy is None:
        logy = bool(pos.sum() > 1 and errs[pos].max() > 100 * errs[pos].min())
    logx = log if log is not None else bool(ks.size and ks.max() - ks.min() > 100)
    if logy:
        ks_plot, errs_plot = ks[pos], errs[pos]
    else:
        ks_plot, errs_plot = ks, errs
    ax.plot(ks_plot, errs_plot, color=LINE, linewidth=1.2, marker="." if ks.size < 60 else None)
    for k in mark.tolist():
        hit = np.flatnonzero(ks_plot == k)
        if hit.size:
            e = errs_plot[hit[0]]
            ax.plot([k], [e], "o", color=SPIKE, zorder=3)
            ax.annotate(f"k={k}", (k, e), xytext=(-4, 6), textcoords="offset points",
                        ha="right", fontsize="small", color=SPIKE)
    if logy:
        ax.set_yscale("log")
    if logx:
        ax.set_xscale("log")
    ax.set_xlabel("number of keyframes k")
    ax.set_ylabel(f"C_k: largest error ({units or 'data units'})")
    ax.grid(True, which="major", alpha=0.3)
    ax.set_title(title or "error of the best k keyframes", fontsize="medium")
    return ax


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
    frames = _check_frames(frames, _animation_frames(animation))
    ranks = _check_ranks(ranks, frames.size)
    ax = _new_ax(ax, figsize=(max(4, 1.2 * frames.size), 3))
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
    cmap = _cmap()
    n_rank = max(int(ranks.max()), 1)
    # Right-side limbs drawn fainter than left ones: a depth cue in the side view.
    right = _right_side(getattr(animation, "names", ()), parents)
    if right.size < parents.size:  # end sites take the side of their joint
        right = np.concatenate([right, right[parents[right.size:]]])
    for slot in range(pos.shape[0]):
        x0 = slot * gap
        colour = cmap(_rank_shade(ranks[slot], n_rank))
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


def _cmap():
    import matplotlib

    return matplotlib.colormaps[RANK_CMAP]


def _rank_shade(rank, n_rank):
    # Rank 1 darkest; the palest shade kept readable on white.
    return 0.78 * (rank - 1) / max(n_rank - 1, 1)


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
    all_frames = _animation_frames(animation)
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
        span = _whole_numbers(frame_range, "frame_range", "file frame numbers")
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
    frames = _check_frames(frames, path_frames)
    ranks = _check_ranks(ranks, frames.size)
    ax = _new_ax(ax, figsize=(5, 4))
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
        cmap = _cmap()
        n_rank = max(int(ranks.max()), 1)
        colours = [cmap(_rank_shade(r, n_rank)) for r in ranks]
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


def plot_summary(
    result,
    animation=None,
    *,
    panels=PANELS,
    n=10,
    n_poses=8,
    frame_time=None,
    first_frame=0,
    trail_joint=None,
    title=None,
    figsize=None,
):
    """One figure: the diagram on top, then the key poses, the C_k curve and the trail.

    Parameters
    ----------
    result : Analysis
        The output of `keyposes.analyze`.
    animation : Animation, optional
        The motion analysed; needed for the ``"poses"`` and ``"trail"`` panels (dropped
        without it). Defaults ``frame_time`` to ``animation.frame_time``.
    panels : sequence of str, default ("diagram", "errors", "poses", "trail")
        Which panels to draw, in any order; they are laid out as: diagram, poses, then
        errors and trail side by side.
    n : int, default 10
        Key poses marked on the diagram and the trail.
    n_poses : int, default 8
        Key poses drawn as stick figures (the most salient ones).
    frame_time : float, optional
        Seconds per frame (x axis in seconds).
    first_frame : int, default 0
        The file's frame number at time 0.
    trail_joint : str or int, optional
        Joint of the trail (default: the root).
    title : str, optional
        Figure title (e.g. the file name and settings).
    figsize : (float, float), optional
        Inches; at 100 dpi the default is 1200 pixels wide.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import keyposes
    >>> from keyposes.plot import plot_summary, save_figure
    >>> anim = keyposes.sample("jumps")
    >>> curve = keyposes.curve_from_animation(anim, mode="translation")
    >>> res = keyposes.analyze(curve)  # doctest: +SKIP
    >>> fig = plot_summary(res, anim, title="jumps")  # doctest: +SKIP
    >>> save_figure(fig, "jumps.png")  # doctest: +SKIP
    """
    Figure = _mpl()
    _parts(result)
    if isinstance(panels, str):
        panels = (panels,)
    unknown = [p for p in panels if p not in PANELS]
    if unknown:
        raise ValueError(f"panels: expected names from {PANELS}, got {unknown}")
    panels = list(panels)
    if animation is None:
        panels = [p for p in panels if p not in ("poses", "trail")]
    elif frame_time is None:
        frame_time = float(animation.frame_time)
    if not panels:
        raise ValueError("panels: nothing to draw (poses and trail need the animation)")
    rows = []
    heights = []
    if "diagram" in panels:
        rows.append(["diagram", "diagram"])
        heights.append(1.25)
    if "poses" in panels:
        rows.append(["poses", "poses"])
        heights.append(1.3)
    bottom = [p for p in ("errors", "trail") if p in panels]
    if bottom:
        rows.append(bottom * 2 if len(bottom) == 1 else bottom)
        heights.append(1.35)
    if figsize is None:
        figsize = (12, 3.2 * sum(heights) + 0.6)
    fig = Figure(figsize=figsize, layout="constrained")
    axes = fig.subplot_mosaic(rows, height_ratios=heights)
    diag, _, frames = _parts(result)
    kp_idx = np.asarray(diag.keyposes(n), dtype=np.int64)
    kp_frames = frames[kp_idx]
    if "diagram" in axes:
        plot_diagram(result, keyposes=kp_idx, n=n, frame_time=frame_time,
                     first_frame=first_frame, ax=axes["diagram"],
                     title="saliency diagram: the spikes are the key poses (numbered by rank)")
    if "poses" in axes:
        m = min(n_poses, kp_frames.size)
        plot_poses(animation, kp_frames[:m], ranks=np.arange(1, m + 1), frame_time=frame_time,
                   first_frame=first_frame, ax=axes["poses"],
                   title=f"top {m} key poses in time order (#rank), side view")
    if "errors" in axes:
        plot_errors(result, ax=axes["errors"])
    if "trail" in axes:
        plot_trail(animation, kp_frames, joint=trail_joint, ranks=np.arange(1, kp_frames.size + 1),
                   frame_range=(frames[0], frames[-1]), ax=axes["trail"])
    if title:
        fig.suptitle(title, fontsize="large")
    return fig


def plot_compare(
    results,
    labels=None,
    *,
    n=10,
    frame_time=None,
    first_frame=0,
    title=None,
    figsize=None,
):
    """Diagrams of one take under different settings, stacked on one time axis.

    Parameters
    ----------
    results : sequence of Analysis
        Analyses of the same take, one or more (their frames may differ, e.g. by step).
    labels : sequence of str, optional
        One label per analysis (its settings), shown on its panel.
    n : int, default 10
        Spikes marked on each diagram.
    frame_time : float, optional
        Seconds per frame (x axis in seconds).
    first_frame : int, default 0
        The file's frame number at time 0.
    title : str, optional
        Figure title.
    figsize : (float, float), optional
        Inches; the default is 12 wide and 2.4 per diagram.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import numpy as np, keyposes
    >>> from keyposes.plot import plot_compare
    >>> t = np.linspace(0, 2 * np.pi, 100)
    >>> X = np.c_[np.cos(t), np.sin(2 * t)]
    >>> fig = plot_compare([keyposes.analyze(X, sigma=s) for s in (1, 4)], ["sigma 1", "sigma 4"])
    """
    Figure = _mpl()
    results = list(results)
    if not results:
        raise ValueError("results: expected one or more analyses, got none")
    for i, res in enumerate(results):
        _parts(res, f"results[{i}]")
    if labels is None:
        labels = [f"run {i}" for i in range(1, len(results) + 1)]
    elif isinstance(labels, str):
        raise TypeError(f"labels: expected one label per result, got the string {labels!r}")
    labels = [str(label) for label in labels]
    if len(labels) != len(results):
        raise ValueError(f"labels: expected one label per result ({len(results)}), got "
                         f"{len(labels)}")
    if figsize is None:
        figsize = (12, 2.4 * len(results) + 1.0)
    fig = Figure(figsize=figsize, layout="constrained")
    axes = fig.subplots(len(results), 1, sharex=True, squeeze=False)[:, 0]
    colours = [LINE, "#2a9d8f", "#e76f51", "#6a4c93", "#8c6d31", "#264653"]
    for i, (res, label, ax) in enumerate(zip(results, labels, axes, strict=True)):
        plot_diagram(res, n=n, frame_time=frame_time, first_frame=first_frame, ax=ax,
                     color=colours[i % len(colours)], frame_axis=(i == 0), show_raw=False)
        ax.set_title(label, fontsize="medium", loc="left")
        if i < len(results) - 1:
            ax.set_xlabel("")
    if title:
        fig.suptitle(title, fontsize="large")
    return fig


def plot_selections(result, ks, *, frame_time=None, first_frame=0, title=None, figsize=None):
    """The C_k curve with the chosen k marked, and each chosen keyframe set on a time axis.

    Parameters
    ----------
    result : Analysis
        The output of `keyposes.analyze` (its selections and frames are used).
    ks : sequence of int
        Numbers of keyframes to show.
    frame_time : float, optional
        Seconds per frame (x axis in seconds).
    first_frame : int, default 0
        The file's frame number at time 0.
    title : str, optional
    figsize : (float, float), optional

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import numpy as np, keyposes
    >>> from keyposes.plot import plot_selections
    >>> t = np.linspace(0, 2 * np.pi, 100)
    >>> fig = plot_selections(keyposes.analyze(np.c_[np.cos(t), np.sin(2 * t)]), [4, 8])
    """
    Figure = _mpl()
    ks = list(ks)
    sel = result.selections
    frames = np.asarray(result.frames)
    if figsize is None:
        figsize = (12, 3.6 + 0.35 * len(ks))
    fig = Figure(figsize=figsize, layout="constrained")
    ax_err, ax_sets = fig.subplots(1, 2, width_ratios=[1, 2])
    plot_errors(sel, mark=ks, ax=ax_err)
    x_all, xlabel = _xaxis(frames, frame_time, first_frame)
    for row, k in enumerate(ks):
        idx = np.asarray(sel.keyframes(k), dtype=np.int64)
        ax_sets.plot(x_all[idx], np.full(idx.size, row), "|", markersize=14, color=LINE,
                     markeredgewidth=1.6)
        ax_sets.plot([x_all[0], x_all[-1]], [row, row], color="0.85", linewidth=0.8, zorder=0)
        if idx.size <= 12:
            # Close neighbours alternate above and below their ticks, so labels stay apart.
            close = 0.035 * (x_all[-1] - x_all[0])
            above, last_x = True, -np.inf
            for i in idx:
                above = not above if x_all[i] - last_x < close else True
                last_x = x_all[i]
                ax_sets.annotate(str(frames[i]), (x_all[i], row),
                                 xytext=(0, 9 if above else -9), textcoords="offset points",
                                 ha="center", va="bottom" if above else "top",
                                 fontsize="x-small", color="0.3")
    ax_sets.set_yticks(range(len(ks)), [f"k={k}" for k in ks])
    ax_sets.set_ylim(len(ks) - 0.5, -0.7)
    pad = 0.015 * (x_all[-1] - x_all[0])
    ax_sets.set_xlim(x_all[0] - pad, x_all[-1] + pad)
    ax_sets.set_xlabel(xlabel)
    ax_sets.set_title("optimal keyframes for each k", fontsize="medium")
    if frame_time:
        _frame_axis(ax_sets, frame_time, first_frame)
    if title:
        fig.suptitle(title, fontsize="large")
    return fig


def save_figure(fig, path, *, dpi=100):
    """Write a figure to ``path`` (format from the extension: .png, .svg, .pdf).

    The parent folder is created. The picture is ``figsize * dpi`` pixels (no cropping).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path : str or os.PathLike
    dpi : float, default 100

    Returns
    -------
    pathlib.Path
        The path written.

    Examples
    --------
    >>> import numpy as np, keyposes
    >>> from keyposes.plot import plot_compare, save_figure
    >>> X = np.c_[np.arange(50.0), np.sin(np.arange(50.0) / 5)]
    >>> fig = plot_compare([keyposes.analyze(X, sigma=s) for s in (1, 3)])
    >>> save_figure(fig, "compare.png")  # doctest: +SKIP
    """
    if not callable(getattr(fig, "savefig", None)):
        raise TypeError(f"fig: expected a matplotlib Figure, got {type(fig).__name__}")
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".png", ".svg", ".pdf"):
        raise ValueError(f"path: expected a .png, .svg or .pdf file name, got {str(path)!r}")
    path.parent.mkdir(parents=True, exist_ok=True)
    # Written to a hidden file beside it and renamed into place: a failed write (a full disk)
    # leaves no half picture, and an older picture of that name stays as it was.
    replace_atomically(path, lambda fh: fig.savefig(fh, dpi=dpi, format=suffix[1:]),
                       binary=True)
    return path
