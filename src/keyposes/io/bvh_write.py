"""Writing BVH files: the hierarchy of an Animation and its channel values, digits exact.

Numbers are written as Python's ``repr`` writes them, the shortest decimal that reads back
as the same float64 bit for bit (``1.36306``, not ``1.3630599999999999``), so reading the
file back with :func:`~keyposes.load_bvh` gives the same channel values and, through the
same forward kinematics, the same joint positions.
"""

from __future__ import annotations

import gzip
import io
import os
from pathlib import Path

import numpy as np

from keyposes._files import refuse_source, replace_atomically
from keyposes._validation import check_type
from keyposes.animation import Animation

__all__ = ["format_bvh", "write_bvh"]


# Joints deeper than this are written at its indentation (the braces carry the structure):
# two spaces a level made a deep chain's file grow with its depth squared (a 20,000-deep
# chain, which loads in about a second, needed a string of gigabytes).
MAX_INDENT = 64


def _number(x: float) -> str:
    """The shortest exact decimal of x ("0" for either zero, no ".0" on whole numbers)."""
    x = float(x) + 0.0  # -0.0 -> 0.0
    return str(int(x)) if x.is_integer() and abs(x) < 1e15 else repr(x)


def format_bvh(animation) -> str:
    """The text of a BVH file holding `animation`'s hierarchy and motion.

    Joints are written depth first in the order of ``animation.names`` (the file order
    :func:`~keyposes.load_bvh` gives), so motion columns keep their order; each joint's
    ``End Site`` entries follow its child joints.

    Parameters
    ----------
    animation : Animation

    Returns
    -------
    str

    Examples
    --------
    >>> import keyposes
    >>> anim = keyposes.sample("jumps")
    >>> text = format_bvh(anim.with_motion(anim.motion[:2]))
    >>> print("\\n".join(text.splitlines()[:5]))
    HIERARCHY
    ROOT Hips
    {
      OFFSET 0 0 0
      CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
    """
    _check_animation(animation)
    out = io.StringIO()
    _write(animation, out)
    return out.getvalue()


def write_bvh(animation, path) -> Path:
    """Write `animation` as a BVH file, atomically.

    Parameters
    ----------
    animation : Animation
        E.g. :attr:`Reduction.reconstructed <keyposes.Reduction.reconstructed>`.
    path : str or os.PathLike
        Where to write (``.bvh``; a name ending in ``.gz``, e.g. ``.bvh.gz``, is written
        gzip-compressed, as :func:`~keyposes.load_bvh` reads it). The file appears complete
        or not at all; an existing file is replaced, except the animation's own source file,
        which is never overwritten.

    Returns
    -------
    pathlib.Path
        The path written.

    Raises
    ------
    TypeError
        If `animation` is not an Animation (a Reduction's is its ``.reconstructed``).
    ValueError
        If `path` is the file the animation was read from.
    OSError
        If the file cannot be written (its folder must exist).
    """
    _check_animation(animation)
    path = Path(os.fspath(path))
    refuse_source(animation, path)
    if path.suffix.lower() == ".gz":
        return replace_atomically(path, lambda f: _write_gzip(animation, f), binary=True)
    return replace_atomically(path, lambda f: _write(animation, f))


def _write_gzip(animation, f):
    # mtime 0: the same animation gives the same bytes
    with gzip.GzipFile(fileobj=f, mode="wb", mtime=0) as z, \
            io.TextIOWrapper(z, encoding="utf-8", newline="") as text:
        _write(animation, text)


def _check_animation(animation) -> None:
    check_type(animation, Animation, "animation", "an Animation (from keyposes.load_bvh)",
               part="reconstructed")


def _write(anim, f) -> None:
    names, parents = anim.names, [int(p) for p in anim.parents]
    children: list[list[int]] = [[] for _ in names]
    roots = []
    for j, p in enumerate(parents):
        (roots if p < 0 else children[p]).append(j)
    ends: list[list[np.ndarray]] = [[] for _ in names]
    for p, off in anim.end_sites:
        ends[int(p)].append(np.asarray(off, dtype=np.float64))

    def offset(v) -> str:
        return "OFFSET " + " ".join(_number(x) for x in v)

    lines = ["HIERARCHY"]
    for root in roots:
        stack = [(root, 0, False)]
        while stack:  # depth first, iterative (deep skeletons cannot overflow recursion)
            j, depth, closing = stack.pop()
            pad = "  " * min(depth, MAX_INDENT)
            if closing:
                for off in ends[j]:
                    lines += [f"{pad}  End Site", f"{pad}  {{", f"{pad}    {offset(off)}",
                              f"{pad}  }}"]
                lines.append(f"{pad}}}")
                continue
            kind = "ROOT" if parents[j] < 0 else "JOINT"
            chans = anim.channels[j]
            lines += [f"{pad}{kind} {names[j]}", f"{pad}{{", f"{pad}  {offset(anim.offsets[j])}",
                      f"{pad}  CHANNELS {len(chans)}" + "".join(f" {c}" for c in chans)]
            stack.append((j, depth, True))
            stack.extend((c, depth + 1, False) for c in reversed(children[j]))
    motion = np.asarray(anim.motion, dtype=np.float64)
    lines += ["MOTION", f"Frames: {motion.shape[0]}", f"Frame Time: {_number(anim.frame_time)}"]
    f.write("\n".join(lines) + "\n")
    for values in (motion + 0.0).tolist():  # + 0.0 turns -0.0 into 0.0
        f.write(" ".join(map(repr, values)) + "\n")
