"""The saliency diagram as an RGBA picture, drawn with numpy (no matplotlib inside Blender).

Pure numpy, no ``bpy``: :func:`diagram_pixels` returns rows bottom-up, the order of
``bpy.types.Image.pixels``, so the add-on copies the array into an image as it is.
"""

from __future__ import annotations

import numpy as np

BACKGROUND = (0.16, 0.16, 0.16, 1.0)
AREA = (0.35, 0.55, 0.85, 1.0)
OUTLINE = (0.70, 0.85, 1.00, 1.0)
KEYPOSE = (1.00, 0.60, 0.15, 1.0)
KEYFRAME = (0.45, 0.90, 0.45, 1.0)
MARGIN = 4  # pixels of background around the plot


def diagram_pixels(values, keyposes=(), keyframes=(), *, width=512, height=160) -> np.ndarray:
    """The diagram as a filled area, key poses as orange ticks, keyframes as green ticks.

    Heights are scaled to the largest value between the first and the last frame (those two
    are in every optimal set, so they dominate the diagram and are clipped).

    Parameters
    ----------
    values : array_like of float, shape (N,)
        The diagram's values, one per analyzed frame (any non-negative scale).
    keyposes, keyframes : sequence of int
        Row indices (0 .. N-1) to mark: key poses get a tall tick at the top, keyframes a
        short one at the bottom.
    width, height : int
        Picture size in pixels (each at least 2 * MARGIN + 2).

    Returns
    -------
    ndarray of float32, shape (height, width, 4)
        RGBA in [0, 1], row 0 at the bottom (Blender's image order).
    """
    v = np.asarray(values, dtype=np.float64).ravel()
    if v.size < 2:
        raise ValueError(f"values must be at least 2 numbers, got {v.size}")
    if not np.isfinite(v).all():
        raise ValueError(f"values must be finite, got {v[~np.isfinite(v)][0]} at index "
                         f"{int(np.flatnonzero(~np.isfinite(v))[0])}")
    if min(width, height) < 2 * MARGIN + 2:
        raise ValueError(f"width, height must be at least {2 * MARGIN + 2}, got "
                         f"{width} x {height}")
    img = np.empty((height, width, 4), dtype=np.float32)
    img[:] = BACKGROUND
    plot_w, plot_h = width - 2 * MARGIN, height - 2 * MARGIN
    # Each pixel column shows the largest value among the frames it covers, so no spike is
    # lost when there are more frames than columns.
    column = _column_of(np.arange(v.size), v.size, plot_w)
    top = np.zeros(plot_w)
    np.maximum.at(top, column, v)
    filled = np.flatnonzero(np.bincount(column, minlength=plot_w))
    top = np.interp(np.arange(plot_w), filled, top[filled])  # columns between frames
    # The first and last frames are in every optimal set and tower over the rest: scale to
    # the frames between them (the ends are clipped at the top).
    inner = v[1:-1].max() if v.size > 2 else v.max()
    scale = inner if inner > 0 else (v.max() if v.max() > 0 else 1.0)
    heights = np.rint(np.minimum(top / scale, 1.0) * (plot_h - 1)).astype(np.int64)
    rows = np.arange(plot_h)[:, None]
    plot = img[MARGIN:MARGIN + plot_h, MARGIN:MARGIN + plot_w]
    plot[rows < heights[None, :]] = AREA
    plot[heights, np.arange(plot_w)] = OUTLINE
    for frames, colour, lo, hi in ((keyframes, KEYFRAME, 0, plot_h // 5),
                                   (keyposes, KEYPOSE, plot_h - plot_h // 4, plot_h)):
        idx = np.asarray(frames, dtype=np.int64).ravel()
        if idx.size and (idx.min() < 0 or idx.max() >= v.size):
            raise ValueError(f"frames to mark must lie in 0..{v.size - 1}, got "
                             f"{idx[(idx < 0) | (idx >= v.size)][0]}")
        plot[lo:hi, _column_of(idx, v.size, plot_w)] = colour
    return img


def _column_of(idx: np.ndarray, n: int, plot_w: int) -> np.ndarray:
    """Pixel column of each row index (the first row at the left edge, the last at the right)."""
    return np.rint(idx * (plot_w - 1) / (n - 1)).astype(np.int64)
