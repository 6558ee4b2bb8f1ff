"""The bundled sample animation(s); see ``keyposes/data/README.md`` for credit and licence."""

from __future__ import annotations

import dataclasses
import difflib
from importlib import resources

from keyposes.animation import Animation
from keyposes.io.bvh import load_bvh

__all__ = ["sample", "sample_path"]

_SAMPLES = {
    "jumps": "cmu_01_01_jumps.bvh.gz",
}


def sample_path(name: str = "jumps"):
    """Path of a bundled sample file (a :class:`importlib.resources` traversable).

    Parameters
    ----------
    name : str
        Sample name; available: ``"jumps"``.

    Returns
    -------
    importlib.resources.abc.Traversable
        Usable with ``open()`` or :func:`keyposes.load_bvh` via ``.open("rb")``.

    Raises
    ------
    ValueError
        For an unknown name.
    """
    if not isinstance(name, str):
        raise TypeError(f"name must be a str such as 'jumps', got {type(name).__name__}")
    if name not in _SAMPLES:
        close = difflib.get_close_matches(name, list(_SAMPLES), n=3, cutoff=0.0)
        raise ValueError(
            f"name: unknown sample {name!r}; available: {sorted(_SAMPLES)}"
            + (f" (did you mean {close[0]!r}?)" if close else "")
        )
    return resources.files("keyposes").joinpath("data", _SAMPLES[name])


def sample(name: str = "jumps") -> Animation:
    """Load a bundled sample animation.

    Parameters
    ----------
    name : str, default "jumps"
        ``"jumps"``: CMU subject 01 trial 01 (cgspeed.com BVH conversion), 2752 frames at
        120 fps, 31 joints, Y up. Data from mocap.cs.cmu.edu; the database was created with
        funding from NSF EIA-0196217 (credit in ``keyposes/data/README.md``).

    Returns
    -------
    Animation

    Raises
    ------
    ValueError
        For an unknown name.

    Examples
    --------
    >>> import keyposes
    >>> anim = keyposes.sample("jumps")
    >>> anim.n_frames, anim.n_joints, anim.fps
    (2752, 31, 120.00048000192001)
    """
    path = sample_path(name)
    with path.open("rb") as fh:
        anim = load_bvh(fh)
    return dataclasses.replace(anim, source=f"keyposes.sample({name!r})")
