"""The saliency diagram and the C_k curve, one panel each."""

from __future__ import annotations

import numpy as np

from keyposes._defaults import SHOWN_KEYPOSES
from keyposes.plot._axes import (
    LINE,
    RAW,
    SPIKE,
    add_frame_axis,
    new_ax,
    result_parts,
    whole_numbers,
    xaxis,
)


def plot_diagram(
    result,
    *,
    n=SHOWN_KEYPOSES,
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
    ax = new_ax(ax)
    diag, _, frames = result_parts(result)
    values = np.asarray(diag.values, dtype=float)
    x, xlabel = xaxis(frames, frame_time, first_frame)
    if keyposes is None:
        keyposes = diag.keyposes(n)
    kp = whole_numbers(keyposes, "keyposes", "curve indices")[: n if n is not None else None]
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
    margin = int(3 * float(diag.sigma)) + 2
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
        add_frame_axis(ax, frame_time, first_frame)
    if title:
        ax.set_title(title, fontsize="medium")
    return ax


def plot_errors(result, *, mark=(), ax=None, log=None, title=None, units=None, height=None):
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
        Unit of the error (e.g. "cm"), shown in the axis label (default "file units": a BVH
        file does not say its unit).
    height : float, optional
        The figure's height in those units: adds a second scale in % of it on the right.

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
        raise TypeError(f"result must be an Analysis or Selections, got "
                        f"{type(result).__name__}")
    ks = np.asarray(sel.ks, dtype=np.int64)
    mark = whole_numbers(mark, "mark", "numbers of keyframes k")
    missing = mark[~np.isin(mark, ks)]
    if missing.size:
        span = f"{ks.min()}..{ks.max()}" if ks.size else "none"
        raise ValueError(f"mark: k={missing[0]} was not computed (computed k: {span})")
    ax = new_ax(ax, figsize=(5, 3.5))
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
        _plain_decades(ax.yaxis)
    if logx:
        ax.set_xscale("log")
        _plain_decades(ax.xaxis)
    ax.set_xlabel("number of keyframes k")
    ax.set_ylabel(f"C_k: largest error ({units or 'file units'})")
    if height is not None and height > 0:
        sec = ax.secondary_yaxis("right", functions=(lambda v: 100 * v / height,
                                                     lambda p: p * height / 100))
        sec.set_ylabel("% of figure height", fontsize="small")
        sec.tick_params(labelsize="small")
        if logy:
            _plain_decades(sec.yaxis, minor=())
    ax.grid(True, which="major", alpha=0.3)
    ax.set_title(title or "error of the best k keyframes", fontsize="medium")
    return ax


def decade_label(value, _pos=None):
    """A log axis' tick label as a plain number: 0.01, 1, 1000; 1e-05 outside [0.001, 1e5).

    Matplotlib's default writes 10^k in mathtext, whose parser takes about half a second to
    set up in each new process: most of the C_k curve's drawing time in a one-off
    ``keyposes diagram``.

    >>> [decade_label(v) for v in (0.01, 1.0, 1000.0, 1e-5, 3e6)]
    ['0.01', '1', '1000', '1e-05', '3e+06']
    """
    if value == 0 or not np.isfinite(value):
        return ""
    return f"{value:.6g}" if 1e-3 <= abs(value) < 1e5 else f"{value:.3g}"


def _plain_decades(axis, minor=(2.0, 5.0)):
    """Plain-number labels on a log axis (`decade_label`); unlabelled minor ticks at
    ``minor`` times each power of ten (none if empty). Each tick is a few Python objects
    that take milliseconds to make: matplotlib's eight minor ticks a decade on the C_k
    curve's three log axes took a third of a second to draw."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter, NullLocator

    axis.set_major_formatter(FuncFormatter(decade_label))
    axis.set_minor_formatter(NullFormatter())
    axis.set_minor_locator(LogLocator(subs=minor) if minor else NullLocator())
