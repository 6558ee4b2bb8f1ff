"""Physical events of a take, and how close key poses fall to them (docs/paper.md §4).

Events come from the joints alone: foot contacts and lift-offs (foot height and speed), the
apex and lowest points of the root, and velocity minima of the hands. ``event_scores``
measures a set of frames against them: precision and recall within a tolerance in frames,
under a one-to-one matching.
"""

from __future__ import annotations

import reprlib
import warnings

import numpy as np

from keyposes._defaults import (
    CONTACT_HEIGHT,
    CONTACT_SPEED,
    EVENT_SMOOTH,
    HAND_PROMINENCE,
    MIN_PHASE,
    ROOT_PROMINENCE,
)
from keyposes._names import body_part_joints, looked_for
from keyposes._validation import (
    as_float_array,
    as_int,
    as_real,
    check_frames,
    check_int,
    check_real,
)
from keyposes.animation import find_joint

__all__ = ["detect_events", "event_scores", "speed_minima"]


def _joint(anim, name, param: str) -> int:
    if isinstance(name, int | np.integer) and not isinstance(name, bool):
        if not 0 <= name < len(anim.names):
            raise ValueError(f"{param} must be joint indices in 0..{len(anim.names) - 1}, "
                             f"got {name}")
        return int(name)
    if not isinstance(name, str):
        raise TypeError(f"{param} must be joint names or indices, got {name!r}")
    return find_joint(anim.names, name, param)


def _default(anim, what: str) -> list[str]:
    """The feet or hands by name (``_names.body_part_joints``: toes, else feet or ankles;
    hands, else wrists, in the usual naming schemes), with a warning naming what was looked
    for when the take has none."""
    found = body_part_joints(anim.names, what)
    if not found:
        warnings.warn(f"detect_events found no {what}: it looked for {looked_for(what)} among "
                      f"the joints {reprlib.repr(list(anim.names))}; pass {what}=[...] to name "
                      f"them ({what}=[] for none), so no {_KINDS[what]} are detected",
                      UserWarning, stacklevel=3)
    return found


_KINDS = {"feet": "contacts or lift-offs", "hands": "hand stops"}


def _check_animation(anim):
    """anim has what detect_events reads (an Animation, or anything with its attributes)."""
    missing = [a for a in ("names", "positions", "frame_time", "size") if not hasattr(anim, a)]
    if missing:
        raise TypeError(f"anim must be an Animation (from keyposes.load_bvh) or have its "
                        f"{', '.join(missing)}, got {type(anim).__name__}")
    P = as_float_array(anim.positions, "anim.positions", shape_hint="(N, J, 3)")
    if P.ndim != 3 or P.shape[2] != 3 or P.shape[1] != len(anim.names):
        raise ValueError(f"anim.positions must have shape (N, {len(anim.names)}, 3) (one row "
                         f"of joints per frame), got {P.shape}")
    return P


def _smooth(x: np.ndarray, sigma_frames: float) -> np.ndarray:
    if sigma_frames < 0.5:
        return x
    from scipy.ndimage import gaussian_filter1d

    return gaussian_filter1d(x, sigma_frames, axis=0, mode="nearest")


def _runs(mask: np.ndarray, min_len: int) -> np.ndarray:
    """mask with True-runs and False-runs shorter than min_len flipped (inner runs only)."""
    m = mask.copy()
    for value in (True, False):
        edges = np.flatnonzero(np.diff(np.r_[~m[0], m, ~m[-1]].astype(np.int8)))
        for a, b in zip(edges[:-1], edges[1:], strict=True):
            if m[a] == value and b - a < min_len and a > 0 and b < m.size:
                m[a:b] = not value
    return m


def _speed(p: np.ndarray, frame_time: float) -> np.ndarray:
    v = np.gradient(p, frame_time, axis=0)
    return np.linalg.norm(v, axis=-1)


def detect_events(anim, *, feet=None, hands=None, root=0, up: int = 1
                  ) -> dict[str, np.ndarray]:
    """Foot contacts and lift-offs, root apex and lowest points, hand velocity minima.

    Parameters
    ----------
    anim : Animation
        Anything with ``names``, ``positions`` (N, J, 3), ``frame_time`` and ``size()``.
    feet, hands : sequence of str or int, optional
        The foot and hand joints. Default: the left and right toes (else feet, else ankles)
        and hands (else wrists), found by name in the usual schemes (``LeftToeBase``,
        ``mixamorig:LeftToeBase``, ``LeftToes``, ``foot.L``, ``l_ankle``, ``ball_l``); a
        warning says what was looked for when the take has none. ``[]`` for none.
    root : str or int
        The root joint (default joint 0).
    up : {0, 1, 2}
        The vertical axis (BVH: y, 1).

    Returns
    -------
    dict of str to ndarray of int64
        Sorted frame indices per kind: ``"contact"`` (a foot lands), ``"liftoff"`` (it
        leaves the ground), ``"apex"``, ``"lowest"`` (root height extremes),
        ``"hand_stop"`` (hand speed minima), and ``"all"`` (their union).

    Notes
    -----
    Thresholds are fractions of the skeleton's size (``keyposes._defaults``: CONTACT_HEIGHT,
    CONTACT_SPEED, ROOT_PROMINENCE, HAND_PROMINENCE, MIN_PHASE, EVENT_SMOOTH): a foot is down
    while within 4% of the size of its lowest height and slower than 0.6 sizes per second.

    Examples
    --------
    >>> import keyposes
    >>> ev = keyposes.detect_events(keyposes.sample("jumps"))
    >>> sorted(ev)
    ['all', 'apex', 'contact', 'hand_stop', 'liftoff', 'lowest']
    >>> bool(ev["contact"].size > 10)
    True
    """
    up = as_int(up, "up")
    if up not in (0, 1, 2):
        raise ValueError(f"up must be 0, 1 or 2 (the vertical axis), got {up}")
    P = _check_animation(anim)
    ft = float(anim.frame_time)
    size = float(anim.size()) or float(np.ptp(P[..., up])) or 1.0
    if feet is None:
        feet = _default(anim, "feet")
    if hands is None:
        hands = _default(anim, "hands")
    feet = [_joint(anim, f, "feet") for f in ([feet] if isinstance(feet, str) else feet)]
    hands = [_joint(anim, h, "hands") for h in ([hands] if isinstance(hands, str) else hands)]
    r = _joint(anim, root, "root")
    from scipy.signal import find_peaks

    min_len = max(1, int(round(MIN_PHASE / ft)))
    sm = EVENT_SMOOTH / ft
    contact, liftoff = [], []
    for j in feet:
        h = P[:, j, up]
        speed = _smooth(_speed(P[:, j], ft), sm)
        down = (h <= np.percentile(h, 2) + CONTACT_HEIGHT * size) & (
            speed <= CONTACT_SPEED * size)
        down = _runs(down, min_len)
        change = np.flatnonzero(np.diff(down.astype(np.int8)))
        contact += [c + 1 for c in change if down[c + 1]]
        liftoff += [c for c in change if not down[c + 1]]
    height = _smooth(P[:, r, up], sm)
    apex, _ = find_peaks(height, prominence=ROOT_PROMINENCE * size)
    lowest, _ = find_peaks(-height, prominence=ROOT_PROMINENCE * size)
    stops = []
    for j in hands:
        speed = _smooth(_speed(P[:, j], ft), sm)
        s, _ = find_peaks(-speed, prominence=HAND_PROMINENCE * size)
        stops += s.tolist()
    out = {"contact": contact, "liftoff": liftoff, "apex": apex, "lowest": lowest,
           "hand_stop": stops}
    out = {k: _merge_close(v, min_len) for k, v in out.items()}
    out["all"] = _merge_close(np.concatenate(list(out.values())), min_len)
    return out


def _merge_close(frames, min_gap: int) -> np.ndarray:
    """Sorted unique frames, each run closer than min_gap frames kept as its first (both
    feet landing together are one landing)."""
    f = np.unique(np.asarray(frames, dtype=np.int64))
    if f.size == 0:
        return f
    keep = [f[0]]
    for x in f[1:]:
        if x - keep[-1] >= min_gap:
            keep.append(x)
    return np.asarray(keep, dtype=np.int64)


def speed_minima(positions, n: int | None = None, *, smooth: float = 1.0) -> np.ndarray:
    """Local minima of the overall joint speed, deepest (most prominent) first: a baseline
    for key poses.

    Parameters
    ----------
    positions : array_like of shape (N, D)
        The curve (e.g. joint positions concatenated per frame).
    n : int, optional
        How many (>= 0); default all.
    smooth : float
        Gaussian smoothing of the speed, in frames (finite, >= 0; below 0.5 none).

    Returns
    -------
    ndarray of int64

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0, 4 * np.pi, 200)
    >>> sorted(speed_minima(np.column_stack([np.sin(t)]), 4).tolist())
    [25, 75, 124, 174]
    """
    from scipy.signal import find_peaks

    n = None if n is None else check_int(n, "n", low=0)
    smooth = check_real(smooth, "smooth")
    X = as_float_array(positions, "positions", shape_hint="(N, D)")
    if X.ndim != 2:
        raise ValueError(f"positions must be a 2-D array (N, D), got shape {X.shape}")
    if X.shape[0] < 2:
        raise ValueError(f"positions must have at least 2 frames (rows) for a speed, got "
                         f"shape {X.shape}")
    speed = _smooth(np.linalg.norm(np.gradient(X, axis=0), axis=1), smooth)
    peaks, props = find_peaks(-speed, prominence=0.0)
    order = np.lexsort((peaks, -props["prominences"]))
    out = peaks[order].astype(np.int64)
    return out if n is None else out[:n]


def event_scores(frames, events, tolerance: float) -> tuple[float, float]:
    """Precision and recall of ``frames`` against ``events`` within ``tolerance`` frames.

    Frames and events are paired one-to-one and without crossing, each pair at most
    ``tolerance`` apart, as many pairs as possible (the monotone matching of
    :func:`match_keyposes`). Precision = pairs / frames, recall = pairs / events.

    Examples
    --------
    >>> event_scores([10, 50, 90], [12, 48, 200, 300], tolerance=3)
    (0.6666666666666666, 0.5)
    """
    from keyposes.distance import monotone_matching

    tol = as_real(tolerance, "tolerance")
    if not (np.isfinite(tol) and tol >= 0):
        raise ValueError(f"tolerance must be a finite number of frames >= 0, got {tol}")
    big = np.iinfo(np.int64).max
    f = check_frames(frames, big, "frames").astype(np.float64)
    e = check_frames(events, big, "events").astype(np.float64)
    if f.size == 0 or e.size == 0:
        raise ValueError(f"frames and events must not be empty (got {f.size} frames and "
                         f"{e.size} events)")
    # a gap cost above any sum of offsets: as many pairs as possible, then the closest
    pairs, _ = monotone_matching(f, e, tol, gap=(tol + 1.0) * (f.size + e.size))
    return len(pairs) / f.size, len(pairs) / e.size
