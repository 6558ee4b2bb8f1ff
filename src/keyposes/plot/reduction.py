"""The picture of a reduction: per-frame reconstruction error, keys marked, worst joint named."""

from __future__ import annotations

import numpy as np

from keyposes.plot._axes import LINE, RAW, SPIKE, mpl_figure


def plot_reduction(reduction, *, frame_time=None, title=None, figsize=(9, 3.2)):
    """Per-frame joint-position error of a reduction, with its keys and its worst joint.

    Draws, for every frame reduced, the largest joint error of the fitted cubics (the
    reconstruction), that of linear in-betweens of the joint positions (what C_k measures,
    grey), the requested keys and any breakdowns as ticks, shades the frames where a joint
    is near gimbal lock, and names the joint and frame of the largest error.

    Parameters
    ----------
    reduction : Reduction
        From :func:`keyposes.reduce`.
    frame_time : float, optional
        Seconds per frame: the time axis is then in seconds from the first frame reduced.
    title : str, optional
        Put before the max/mean summary in the title (e.g. the file name).
    figsize : (float, float)

    Returns
    -------
    matplotlib.figure.Figure
        Made without pyplot; save it with :func:`keyposes.plot.save_figure`.

    Examples
    --------
    >>> import warnings, keyposes
    >>> from keyposes.plot import plot_reduction
    >>> anim = keyposes.sample("jumps")
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore", keyposes.GimbalLockWarning)
    ...     red = keyposes.reduce(anim, [0, 400, 900, 1500, 2751])
    >>> fig = plot_reduction(red, title="jumps")
    >>> fig.axes[0].get_ylabel()
    'joint-position error (file units)'
    """
    if not (hasattr(reduction, "errors") and hasattr(reduction, "curves")):
        raise TypeError(f"reduction must be a Reduction (from keyposes.reduce), got "
                        f"{type(reduction).__name__}")
    Figure = mpl_figure()
    fig = Figure(figsize=figsize, layout="constrained")
    ax = fig.add_subplot()
    frames = reduction.frames
    first = frames[0]
    scale = 1.0 if frame_time is None else float(frame_time)
    x = (frames - first) * scale if frame_time is not None else frames

    def at(f):
        return (np.asarray(f) - first) * scale if frame_time is not None else np.asarray(f)

    err = reduction.frame_errors
    ax.plot(x, reduction.linear_errors.max(axis=1), color=RAW, lw=0.8,
            label="linear in-betweens (positions)")
    ax.plot(x, err, color=LINE, lw=1.0, label="fitted cubics")
    requested = np.setdiff1d(reduction.keyframes, reduction.breakdowns)
    ax.plot(at(requested), np.zeros(requested.size), "|", color="k", ms=10,
            label=f"{requested.size} keys")
    if reduction.breakdowns.size:
        ax.plot(at(reduction.breakdowns), np.zeros(reduction.breakdowns.size), "|",
                color=SPIKE, ms=10, label=f"{reduction.breakdowns.size} breakdowns")
    for name, near, _miss in reduction.gimbal:
        for i, f in enumerate(near):
            ax.axvspan(at(f - 0.5), at(f + 0.5), color="#f2c14e", alpha=0.35, lw=0,
                       label=f"{name} near gimbal lock" if i == 0 else None)
    worst = int(np.argmax(err))
    ax.annotate(f"{reduction.worst_joint}, frame {reduction.worst_frame}: {err[worst]:.3g}",
                (x[worst], err[worst]), xytext=(6, -2), textcoords="offset points",
                fontsize=8, color=SPIKE)
    ax.plot([x[worst]], [err[worst]], "o", color=SPIKE, ms=4)
    ax.set_xlabel("time (s)" if frame_time is not None else "frame")
    ax.set_ylabel("joint-position error (file units)")
    ax.set_xlim(x[0], x[-1])
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=8, loc="upper right", frameon=False)
    pct = reduction.percent_text(reduction.max_error, 2)
    stats = (f"{reduction.keyframes.size} keys, max {reduction.max_error:.3g}"
             f"{f' ({pct} of height)' if pct else ''}, mean {reduction.mean_error:.3g}")
    ax.set_title(f"{title}: {stats}" if title else stats, fontsize=10)
    return fig
