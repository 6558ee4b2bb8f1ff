"""Which joints drive a key pose: error shares per joint and locator, and spike offsets.

Definitions in docs/paper.md §3. For a key pose f and every optimal k-set that holds f as
an inner keyframe (neighbours p < f < q), dropping f would leave the frames p < m < q to the
interpolation of p and q; the squared error at those frames splits exactly into one term per
joint (its three coordinates) and per rotation locator. A joint's share is its part of that
sum, averaged over the sets with the uniform diagram's weight 1/k.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from keyposes._kernels.shares import group_residuals
from keyposes._prepared import prepare
from keyposes._validation import check_frames, check_type
from keyposes.animation import Animation
from keyposes.gain import SELECTIONS
from keyposes.selection import Selections

__all__ = ["JointOffsets", "JointShares", "joint_offsets", "joint_shares"]


@dataclass(frozen=True)
class JointShares:
    """Per key pose, each joint's and locator's share of the error that makes it necessary.

    Attributes
    ----------
    frames : ndarray of int64, shape (n,)
        The key poses (row indices), in the order given.
    names : tuple of str, length G
        The position groups (joints) then the sphere parts (locators).
    shares : ndarray of float64, shape (n, G)
        Each row sums to 1; NaN where the frame is an inner keyframe of no optimal set or
        dropping it costs nothing.
    n_sets : ndarray of int64, shape (n,)
        How many optimal sets hold the frame as an inner keyframe.
    """

    frames: np.ndarray
    names: tuple[str, ...]
    shares: np.ndarray
    n_sets: np.ndarray

    def top(self, i: int, n: int = 3) -> list[tuple[str, float]]:
        """The n largest shares of key pose number i, as (name, share), largest first."""
        row = self.shares[i]
        order = np.argsort(-np.nan_to_num(row, nan=-1.0), kind="stable")[:n]
        return [(self.names[g], float(row[g])) for g in order if np.isfinite(row[g])]


def _group_names(curve, parts, names) -> tuple[tuple[str, ...], np.ndarray]:
    """Names of the position groups and sphere parts, and the groups' column bounds."""
    d = parts.X.shape[1]
    if names is None:
        if d % 3 == 0:
            names = [f"joint {g}" for g in range(d // 3)]
        else:
            names = [f"column {c}" for c in range(d)]
    else:
        if isinstance(names, str) or not isinstance(names, Sequence):
            raise TypeError(f"names must be a sequence of str (one per joint of the "
                            f"position part), got {type(names).__name__}")
        names = [str(x) for x in names]
        if d == 0 or d % len(names):
            raise ValueError(f"names must name the position part's {d} columns in equal "
                             f"groups (3 per joint: {d // 3} names), got {len(names)}")
    width = d // len(names) if names else 0
    cols = np.arange(0, d + 1, max(width, 1), dtype=np.int64)[: len(names) + 1]
    labels = getattr(curve, "labels", None)
    n_sph = parts.P.shape[0]
    if labels is not None and len(labels) == (d > 0) + n_sph:
        sph = list(labels[len(labels) - n_sph:])
    else:
        sph = [f"sphere {s}" for s in range(n_sph)]
    return tuple(names) + tuple(sph), cols


def joint_shares(selections, curve, frames, *, names: Sequence[str] | None = None
                 ) -> JointShares:
    """Each joint's and locator's share of the error that makes key poses necessary.

    Parameters
    ----------
    selections : Selections
        The optimal sets (any method).
    curve : Curve or array_like of shape (N, D)
        The curve they came from (interpolation error).
    frames : sequence of int
        Key poses (row indices), e.g. ``diag.keyposes(5)``.
    names : sequence of str, optional
        One name per joint of the position part, in column order (3 columns each), e.g.
        the ``joints`` given to :func:`curve_from_animation`, or ``anim.names`` for all.
        Default "joint 0", ...; sphere parts take the Curve's labels.

    Returns
    -------
    JointShares
        ``.shares`` (n, G) rows summing to 1, ``.names``, ``.top(i)``.

    Examples
    --------
    >>> import numpy as np, keyposes
    >>> t = np.linspace(0, 2 * np.pi, 80)
    >>> X = np.column_stack([t, np.sin(t), 0 * t, t, 0.1 * np.cos(t), 0 * t])
    >>> res = keyposes.analyze(X)
    >>> s = keyposes.joint_shares(res.selections, X, res.keyposes(2), names=["hand", "foot"])
    >>> s.top(0, 1)[0][0]        # the big sine drives the pose
    'hand'
    """
    check_type(selections, Selections, "selections", SELECTIONS, part="selections")
    parts = prepare(curve)
    if parts.error != "interp":
        raise ValueError("joint shares split interpolation error; the curve must use "
                         f"error='interp', got error={parts.error!r}")
    n = selections.n_frames
    if parts.n_frames != n:
        raise ValueError(f"curve must have the selections' {n} frames, got {parts.n_frames}")
    check_frames(frames, n, "frames")  # the checks; the given order is kept
    kp = np.asarray(frames, dtype=np.int64).reshape(-1)
    labels, cols = _group_names(curve, parts, names)
    G = len(labels)
    acc = np.zeros((kp.size, G))
    wsum = np.zeros(kp.size)
    count = np.zeros(kp.size, dtype=np.int64)
    buf = np.empty(G)
    for k in selections.ks:
        s = selections.keyframes(int(k))
        q = np.searchsorted(s, kp)
        inner = (q > 0) & (q < s.size - 1)
        inner[inner] &= s[q[inner]] == kp[inner]
        for i in np.flatnonzero(inner):
            group_residuals(parts.X, parts.wp, parts.P, parts.wr, cols, s[q[i] - 1],
                            s[q[i] + 1], buf)
            total = buf.sum()
            count[i] += 1
            if total > 0:
                acc[i] += buf / (total * k)
                wsum[i] += 1.0 / k
    with np.errstate(invalid="ignore", divide="ignore"):
        shares = acc / wsum[:, None]
    return JointShares(kp, labels, shares, count)


@dataclass(frozen=True)
class JointOffsets:
    """Each joint's spike time against the whole body's key poses (:func:`joint_offsets`).

    Attributes
    ----------
    names : tuple of str
        The joints.
    keyposes : ndarray of int64, shape (n,)
        The whole body's key poses (file frame numbers), most salient first.
    offsets : ndarray of float64, shape (J, n)
        The matched spike of joint j minus the body's key pose, in file frames (negative:
        the joint leads); NaN where the joint has no spike within ``max_offset``.
    diagrams : ndarray of float64, shape (J, N)
        Each joint's own diagram (``values``), on the body's frames.
    """

    names: tuple[str, ...]
    keyposes: np.ndarray
    offsets: np.ndarray
    diagrams: np.ndarray


def joint_offsets(anim, body, *, joints=None, mode: str = "translation", n: int = 10,
                  max_offset: int = 10) -> JointOffsets:
    """Per-joint diagrams and the time offset of each joint's spike from the body's.

    Each joint alone (its global position, or its rotation locators) gets its own saliency
    diagram on the body's frames; its spikes are matched to the body's n key poses by
    :func:`match_keyposes` (monotone, within ``max_offset`` frames). Which joint leads a
    key pose and which follows through shows in the sign of the offsets.

    Parameters
    ----------
    anim : Animation
    body : Analysis
        The whole body's result (from :func:`analyze` on a curve of ``anim``).
    joints : sequence of str or int, optional
        Joints to diagram; default all. Unknown names raise a ValueError naming them.
    mode : {"translation", "rotation", "both"}
        The curve of each joint alone, as in :func:`curve_from_animation`.
    n : int
        Key poses of the body (and spikes of each joint) matched.
    max_offset : int
        Largest offset in file frames.

    Returns
    -------
    JointOffsets

    Examples
    --------
    >>> import keyposes
    >>> anim = keyposes.sample("jumps")
    >>> body = keyposes.analyze(keyposes.curve_from_animation(anim, step=8, stop=800,
    ...                                                       mode="translation"))
    >>> off = keyposes.joint_offsets(anim, body, joints=["Head", "LeftFoot"], n=3,
    ...                              max_offset=16)
    >>> off.offsets.shape
    (2, 3)
    """
    from keyposes.analysis import Analysis, analyze
    from keyposes.curve import curve_from_animation
    from keyposes.distance import match_keyposes

    check_type(anim, Animation, "anim", "an Animation (from keyposes.load_bvh)")
    check_type(body, Analysis, "body", "an Analysis (from keyposes.analyze on a curve of "
               "anim)")
    frames = np.asarray(body.frames, dtype=np.int64)
    steps = np.unique(np.diff(frames))
    if steps.size != 1:
        raise ValueError("body must be analysed on evenly spaced frames (start, stop, step)")
    if joints is None:
        joints = list(range(len(anim.names)))
    elif isinstance(joints, str | int | np.integer):
        joints = [joints]
    rng = {"start": int(frames[0]), "stop": int(frames[-1]) + 1, "step": int(steps[0])}
    top = body.diagram.keyposes(n)
    offsets = np.full((len(joints), top.size), np.nan)
    diagrams = np.empty((len(joints), frames.size))
    for r, j in enumerate(joints):  # curve_from_animation names an unknown joint
        res = analyze(curve_from_animation(anim, joints=[j], mode=mode, **rng))
        diagrams[r] = res.diagram.values
        m = match_keyposes(body.diagram, res.diagram, n=n, axis="frames",
                           max_offset=max_offset / rng["step"])
        where = {int(f): q for q, f in enumerate(top)}
        for (fa, fb) in m.pairs:
            if int(fa) in where:
                offsets[r, where[int(fa)]] = float(frames[fb] - frames[fa])
    names = tuple(j if isinstance(j, str) else anim.names[int(j)] for j in joints)
    return JointOffsets(names, frames[top], offsets, diagrams)
