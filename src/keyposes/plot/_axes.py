"""What the pictures share: matplotlib on demand, argument checks, axes in seconds, colours."""

from __future__ import annotations

import numpy as np

# Colours: the diagram, raw weights, spikes (ranked), the trail.
LINE = "#1f4e99"
RAW = "#9aa5b1"
SPIKE = "#d1495b"
RANK_CMAP = "plasma"



def mpl_figure():
    try:
        import matplotlib  # noqa: F401
        from matplotlib.figure import Figure
    except ImportError as e:  # pragma: no cover - exercised only without matplotlib
        raise ImportError(
            'keyposes.plot needs matplotlib; install it with: pip install "keyposes[plot]"'
        ) from e
    return Figure


def new_ax(ax, figsize=(8, 3)):
    if ax is not None:
        return ax
    mpl_figure()
    import matplotlib.pyplot as plt

    _, ax = plt.subplots(figsize=figsize, layout="constrained")
    return ax


def result_parts(result, name="result"):
    """(diagram, selections or None, frame numbers) of an Analysis or a SaliencyDiagram."""
    diag = getattr(result, "diagram", result)
    if not (hasattr(diag, "values") and callable(getattr(diag, "keyposes", None))):
        raise TypeError(f"{name} must be an Analysis (from keyposes.analyze) or a "
                        f"SaliencyDiagram, got {type(result).__name__}")
    if hasattr(result, "diagram"):
        diag = result.diagram
        sel = result.selections  # an Analysis: it has both
        frames = np.asarray(result.frames)
    else:
        diag, sel = result, None
        frames = np.arange(len(diag.values))
    return diag, sel, frames


def whole_numbers(values, name, what):
    """``values`` as a flat int64 array; integral floats are accepted, others refused."""
    arr = np.asarray(values)
    if arr.size == 0:
        return np.zeros(0, dtype=np.int64)
    if arr.ndim != 1:
        raise ValueError(f"{name} must be a flat sequence of {what}, got shape {arr.shape}")
    if arr.dtype.kind not in "iu":
        whole = (arr.dtype.kind == "f" and np.isfinite(arr).all()
                 and (arr == np.round(arr)).all())
        if not whole:
            raise TypeError(f"{name} must be whole {what}, got {arr[:4].tolist()}")
    return arr.astype(np.int64)


def check_frames(frames, valid, name="frames"):
    """File frame numbers, each one of ``valid`` (the sorted frames there are)."""
    arr = whole_numbers(frames, name, "file frame numbers")
    valid = np.asarray(valid)
    bad = arr[~np.isin(arr, valid)]
    if bad.size:
        span = f"{valid[0]}..{valid[-1]}" if valid.size else "none"
        raise ValueError(f"{name} must be among the frames {span} (file frame numbers, the "
                         f"first frame is {valid[0] if valid.size else 0}), got {bad[0]}")
    return arr


def check_ranks(ranks, n, name="ranks"):
    """One positive whole rank per pose (default 1, 2, ...)."""
    if ranks is None:
        return np.arange(1, n + 1)
    arr = whole_numbers(ranks, name, "ranks")
    if arr.size != n:
        raise ValueError(f"{name} must be one rank per frame ({n}), got {arr.size}")
    if arr.size and arr.min() < 1:
        raise ValueError(f"{name} must be ranks from 1, got {arr.min()}")
    return arr


def animation_frames(animation):
    """The file frame numbers of an animation's rows: 0..N-1 (a BVH file's frames)."""
    if not hasattr(animation, "positions") or not hasattr(animation, "parents"):
        raise TypeError(f"animation must be an Animation (from keyposes.load_bvh), got "
                        f"{type(animation).__name__}")
    return np.arange(np.asarray(animation.positions).shape[0])


def xaxis(frames, frame_time, first_frame):
    frames = np.asarray(frames, dtype=float)
    if frame_time:
        return (frames - first_frame) * frame_time, "time (s)"
    return frames, "frame"


def add_frame_axis(ax, frame_time, first_frame):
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


def rank_cmap():
    import matplotlib

    return matplotlib.colormaps[RANK_CMAP]


def rank_shade(rank, n_rank):
    # Rank 1 darkest; the palest shade kept readable on white.
    return 0.78 * (rank - 1) / max(n_rank - 1, 1)
