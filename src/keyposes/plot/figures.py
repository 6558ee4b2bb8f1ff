"""Figures of several panels (summary, comparison, keyframe sets) and saving them."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from keyposes._defaults import PANELS, SHOWN_KEYPOSES, SHOWN_POSES
from keyposes._files import replace_atomically
from keyposes.plot._axes import (
    LINE,
    add_frame_axis,
    animation_frames,
    mpl_figure,
    result_parts,
    xaxis,
)
from keyposes.plot._view import figure_height, up_axis
from keyposes.plot.diagram import plot_diagram, plot_errors
from keyposes.plot.skeleton import plot_poses
from keyposes.plot.trail import plot_trail


def plot_summary(
    result,
    animation=None,
    *,
    panels=PANELS,
    n=SHOWN_KEYPOSES,
    n_poses=SHOWN_POSES,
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
        the C_k curve and the trail (side and top views) side by side.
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
    Figure = mpl_figure()
    result_parts(result)
    if isinstance(panels, str):
        panels = (panels,)
    unknown = [p for p in panels if p not in PANELS]
    if unknown:
        raise ValueError(f"panels must be names from {PANELS}, got {unknown}")
    panels = list(panels)
    if animation is None:
        panels = [p for p in panels if p not in ("poses", "trail")]
    else:
        animation_frames(animation)  # the Animation check, before its frame_time is read
        if frame_time is None:
            frame_time = float(animation.frame_time)
    if not panels:
        raise ValueError("panels must name something to draw (poses and trail need the "
                         "animation), got only panels that need it")
    rows = _layout(panels)
    if figsize is None:
        figsize = (12, 3.2 * sum(share for _, _, share in rows) + 0.6)
    fig = Figure(figsize=figsize)
    axes = _place(fig, rows, title=bool(title), frame_axis=bool(frame_time))
    diag, _, frames = result_parts(result)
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
        height = None
        if animation is not None:
            positions = np.asarray(animation.positions, dtype=float)
            height = figure_height(positions, up_axis(positions))
        plot_errors(result, ax=axes["errors"], height=height)
    if "trail side" in axes:
        for view in ("side", "top"):
            plot_trail(animation, kp_frames, joint=trail_joint, view=view,
                       ranks=np.arange(1, kp_frames.size + 1),
                       frame_range=(frames[0], frames[-1]), ax=axes[f"trail {view}"])
    _fix_titles(axes, frame_axis=bool(frame_time))
    if title:
        fig.suptitle(title, fontsize="large", y=1 - TITLE_PAD / fig.get_size_inches()[1],
                     va="top")
    return fig


def _fix_titles(axes, *, frame_axis):
    """The panels' titles at fixed offsets above their axes, as matplotlib would place them
    (it measures every tick label of the panel and of its twins at each draw to find them, a
    quarter of the picture's drawing time): TITLE_OFFSET points, the diagram's above its
    frame-number axis (FRAME_AXIS_TITLE_OFFSET)."""
    for name, ax in axes.items():
        text = ax.get_title()
        if text:
            top = name == "diagram" and frame_axis
            ax.set_title(text, fontsize="medium", y=1.0,
                         pad=FRAME_AXIS_TITLE_OFFSET if top else TITLE_OFFSET)


# The summary's fixed layout, in inches (a constrained layout took longer than everything
# else in the picture: it measures every tick label of every axis twice before the draw).
# Each row of panels gets the space of its titles and tick labels above (HEAD) and below
# (FOOT) the axes; the rest of the height is shared by the rows in proportion to their
# heights. Sized for the labels these panels draw (checked on the bundled clip, on
# tests/test_plot.py's small figure, one panel at a time and without the animation or the
# frame time: no panel's labels overlap another's or leave the figure; tests/test_plot.py
# keeps the first of these).
LEFT, RIGHT, GAP = 0.85, 0.8, 1.3  # figure edges; between side-by-side panels
TITLE_PAD, TITLE_SPACE = 0.1, 0.4  # the figure title's offset from the top; its row
HEAD = {"diagram": 0.3, "poses": 0.3, "bottom": 0.3}
FRAME_AXIS = 0.3  # above the diagram: its secondary axis in frame numbers
FOOT = {"diagram": 0.5, "poses": 0.05, "bottom": 0.5}
# Points between an axes' top and its title (matplotlib's default, axes.titlepad); above the
# diagram's frame-number axis (its ticks, small tick labels and small label), where
# matplotlib's own placement put it (tests/test_plot.py checks it clears that axis).
TITLE_OFFSET = 6.0
FRAME_AXIS_TITLE_OFFSET = 32.7


def _layout(panels):
    """The rows of panels, top to bottom, as (row name, panel names, relative height): the
    diagram, the poses, then the C_k curve and the trail's side and top views side by side."""
    rows = []
    if "diagram" in panels:
        rows.append(("diagram", ["diagram"], 1.25))
    if "poses" in panels:
        rows.append(("poses", ["poses"], 1.3))
    bottom = []
    if "errors" in panels:
        bottom.append("errors")
    if "trail" in panels:
        bottom += ["trail side", "trail top"]
    if bottom:
        rows.append(("bottom", bottom, 1.35))
    return rows


def _place(fig, rows, *, title, frame_axis):
    """Axes for ``rows`` (from `_layout`) at fixed margins: {panel name: Axes}."""
    width, height = fig.get_size_inches()
    heads = [HEAD[name] + (FRAME_AXIS if name == "diagram" and frame_axis else 0.0)
             for name, _, _ in rows]
    decorations = sum(heads) + sum(FOOT[name] for name, _, _ in rows)
    free = height - decorations - (TITLE_SPACE if title else TITLE_PAD)
    free = max(free, 0.2 * height)  # a tiny figsize: crowded rather than negative
    total = sum(share for _, _, share in rows)
    axes = {}
    top = height - (TITLE_SPACE if title else TITLE_PAD)
    for (name, cells, share), head in zip(rows, heads, strict=True):
        top -= head
        h = free * share / total
        bottom = top - h
        n = len(cells)
        w = (width - LEFT - RIGHT - GAP * (n - 1)) / n
        for i, cell in enumerate(cells):
            x0 = LEFT + i * (w + GAP)
            axes[cell] = fig.add_axes((x0 / width, bottom / height, w / width, h / height))
        top = bottom - FOOT[name]
    return axes


def plot_compare(
    results,
    labels=None,
    *,
    n=SHOWN_KEYPOSES,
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
    Figure = mpl_figure()
    results = list(results)
    if not results:
        raise ValueError("results must be one or more analyses, got none")
    for i, res in enumerate(results):
        result_parts(res, f"results[{i}]")
    if labels is None:
        labels = [f"run {i}" for i in range(1, len(results) + 1)]
    elif isinstance(labels, str):
        raise TypeError(f"labels must be one label per result, got the string {labels!r}")
    labels = [str(label) for label in labels]
    if len(labels) != len(results):
        raise ValueError(f"labels must be one label per result ({len(results)}), got "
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
    Figure = mpl_figure()
    ks = list(ks)
    sel = result.selections
    frames = np.asarray(result.frames)
    if figsize is None:
        figsize = (12, 3.6 + 0.35 * len(ks))
    fig = Figure(figsize=figsize, layout="constrained")
    ax_err, ax_sets = fig.subplots(1, 2, width_ratios=[1, 2])
    plot_errors(sel, mark=ks, ax=ax_err)
    x_all, xlabel = xaxis(frames, frame_time, first_frame)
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
        add_frame_axis(ax_sets, frame_time, first_frame)
    if title:
        fig.suptitle(title, fontsize="large")
    return fig


PNG_LEVEL = 1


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
        raise TypeError(f"fig must be a matplotlib Figure, got {type(fig).__name__}")
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".png", ".svg", ".pdf"):
        raise ValueError(f"path must be a .png, .svg or .pdf file name, got {str(path)!r}")
    path.parent.mkdir(parents=True, exist_ok=True)
    # Written to a hidden file beside it and renamed into place: a failed write (a full disk)
    # leaves no half picture, and an older picture of that name stays as it was.
    # PNG at zlib level 1 instead of Pillow's 6: a third of the encoding time, a tenth more
    # bytes (the demo's picture: 0.12 against 0.18 s, 300 against 273 kB)
    extra = {"pil_kwargs": {"compress_level": PNG_LEVEL}} if suffix == ".png" else {}
    replace_atomically(path, lambda fh: fig.savefig(fh, dpi=dpi, format=suffix[1:], **extra),
                       binary=True)
    return path
