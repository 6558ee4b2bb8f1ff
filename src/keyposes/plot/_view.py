"""How an animator looks at a take: which way is up, which way it goes, what to leave out.

Plain numpy; no matplotlib. Used by the stick figures and the trail.
"""

from __future__ import annotations

import re

import numpy as np

from keyposes._names import side

# Bones that draw as sprays at the scale of a whole figure: fingers, eyes, jaw, tongue
# (Mixamo's "LeftHandIndex1", CMU's "LThumb" and "LeftFingerBase", "LeftEye"...). A joint
# whose name matches, and everything below it, is left out of the stick figures.
CLUTTER = re.compile(r"(?i)thumb|index|middle|ring|pinky|little|finger|eye|jaw|tongue")
HEAD = re.compile(r"(?i)head(?!.*(?:end|top|site))")
# A take "goes somewhere" when its root's horizontal path spans more than this many figure
# heights along its main direction; then that direction is forward. Otherwise (boxing, a
# dance in place) forward is the way the figure faces, from its left and right joints.
TRAVEL_HEIGHTS = 0.5


def up_axis(positions):
    """The world axis (0, 1 or 2) along which single poses extend most: a standing figure is
    tallest along it."""
    pos = np.asarray(positions, dtype=float)
    # Each frame's joints made contiguous per axis (N, 3, J) first: numpy reduces the
    # middle axis of (N, J, 3) 7x slower (19 against 2.7 ms on the bundled clip, called
    # for every panel); the same maxima and minima, so the same extents
    per_axis = pos.transpose(0, 2, 1).copy()
    extent = np.median(per_axis.max(axis=2) - per_axis.min(axis=2), axis=0)
    return int(np.argmax(extent))


def figure_height(positions, up):
    """The median over frames of the figure's extent along the up axis (file units)."""
    pos = np.asarray(positions, dtype=float)[..., up]
    return float(np.median(pos.max(axis=1) - pos.min(axis=1)))


def view_basis(positions, names=()):
    """(up, forward, left) unit vectors of the take's side view.

    Parameters
    ----------
    positions : ndarray of shape (N, J, 3)
        Joint positions of the whole take; joint 0 is the root.
    names : sequence of str
        Joint names; left and right joints give the facing direction of a take that stays
        in place.

    Returns
    -------
    up, forward, left : ndarray of shape (3,)
        Up is a world axis; forward is the main direction of travel of the root (oriented
        the way it goes) when the take travels, else the way the figure faces; left
        completes a right-handed frame (forward x left = up). The side view draws forward
        against up; the top view forward against left.
    """
    pos = np.asarray(positions, dtype=float)
    u = up_axis(pos)
    up = np.zeros(3)
    up[u] = 1.0
    height = max(figure_height(pos, u), 1e-12)
    forward = _travel(pos[:, 0], u, height)
    if forward is None:
        forward = _facing(pos, names, up)
    if forward is None:
        forward = _spread(pos, u)
    left = np.cross(up, forward)
    return up, forward, left / np.linalg.norm(left)


def _horizontal(v, u):
    v = np.array(v, dtype=float)
    v[..., u] = 0.0
    return v


def _unit(v):
    norm = np.linalg.norm(v)
    return None if not np.isfinite(norm) or norm < 1e-12 else v / norm


def _travel(root, u, height):
    """The root's main horizontal direction, oriented along its net travel, or None when the
    take stays in place."""
    path = _horizontal(root, u)
    path = path - path.mean(axis=0)
    if not np.isfinite(path).all() or np.allclose(path, 0):
        return None
    _, _, vt = np.linalg.svd(path, full_matrices=False)
    direction = _unit(_horizontal(vt[0], u))
    if direction is None:
        return None
    along = path @ direction
    if np.ptp(along) < TRAVEL_HEIGHTS * height:
        return None
    net = along[-1] - along[0]
    return direction if net >= 0 else -direction


def _facing(pos, names, up):
    """The way the figure faces, from the mean left-minus-right joint vector, or None."""
    names = [str(n) for n in names]
    left = [j for j, n in enumerate(names) if side(n) == "left"]
    right = [j for j, n in enumerate(names) if side(n) == "right"]
    if not left or not right or pos.shape[1] < len(names):
        return None
    apart = pos[:, left].mean(axis=1) - pos[:, right].mean(axis=1)
    lateral = _unit(_horizontal(apart.mean(axis=0), int(np.argmax(up))))
    if lateral is None:
        return None
    return _unit(np.cross(lateral, up))


def _spread(pos, u):
    """The horizontal direction in which the joints spread most (a last resort)."""
    flat = _horizontal(pos.reshape(-1, 3), u)
    flat = flat - flat.mean(axis=0)
    if np.allclose(flat, 0):
        h = np.zeros(3)
        h[(u + 1) % 3] = 1.0
        return h
    _, _, vt = np.linalg.svd(flat, full_matrices=False)
    return _unit(_horizontal(vt[0], u))


def drawn_joints(names, parents):
    """True for the joints a stick figure draws: not fingers, eyes, jaw or tongue, nor any
    joint below one of them."""
    n = len(parents)
    keep = np.ones(n, dtype=bool)
    for j in range(n):  # parents come before their children in a BVH hierarchy
        name = str(names[j]) if j < len(names) else ""
        own = not CLUTTER.search(name)
        keep[j] = own and (parents[j] < 0 or keep[parents[j]])
    return keep


def head_joint(names):
    """Index of the head joint (a name with "head", not its end or top), or None."""
    for j, name in enumerate(names):
        if HEAD.search(str(name)):
            return j
    return None


def right_side(names, parents):
    """True for joints on the right side (by name) and every descendant of one."""
    n = len(parents)
    right = np.zeros(n, dtype=bool)
    for j in range(n):
        name = str(names[j]) if j < len(names) else ""
        right[j] = side(name) == "right" or (parents[j] >= 0 and right[parents[j]])
    return right
