"""The keys of a reduction as plain JSON: per channel, frame, value and in/out tangents.

Layout (``"format": "keyposes-keys"``, ``"version": 1``)::

    {"format": "keyposes-keys", "version": 1, "source": "walk.bvh",
     "frame_time": 0.0083, "fps": 120.0, "frames": [0, 2751], "tangents": "continuous",
     "units": {"position": "the file's length unit", "rotation": "degrees",
               "time": "frames", "tangent": "value per frame"},
     "keyframes": [0, 57, ...], "breakdowns": [...],
     "channels": [{"joint": "Hips", "channel": "Xposition",
                   "keys": [{"frame": 0, "value": 1.2, "in": 0.01, "out": 0.01}, ...]},
                  ...],
     "rotations": "quaternion",
     "quaternions": [{"joint": "Hips", "order": "xyzw",
                      "keys": [{"frame": 0, "value": [x, y, z, w], "in": [...],
                                "out": [...]}, ...]}, ...]}

Rotation channel values are Euler angles, Euler-filtered (a key may differ from the file's
value by a multiple of 360 degrees or be the other Euler solution: the same pose). With
``"rotations": "quaternion"`` (the default of :func:`~keyposes.reduce`) the motion is the
``quaternions`` entries' curves (each component a cubic Hermite curve, normalised when
played), and those joints' rotation ``channels`` are their Euler view (right at the keys, in
value and slope). Version 2 added ``rotations`` and ``quaternions``. Numbers are written
exactly (shortest round-trip decimals).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from keyposes._files import refuse_source, replace_atomically
from keyposes._validation import check_type

__all__ = ["keys_dict", "write_keys_json"]


def keys_dict(reduction) -> dict:
    """The JSON object :func:`write_keys_json` writes (plain Python types).

    Examples
    --------
    >>> import keyposes
    >>> anim = keyposes.sample("jumps")
    >>> d = keys_dict(keyposes.reduce(anim, [0, 500, 1000]))
    >>> d["channels"][0]["joint"], d["channels"][0]["channel"], len(d["channels"][0]["keys"])
    ('Hips', 'Xposition', 3)
    >>> sorted(d["channels"][0]["keys"][1])
    ['frame', 'in', 'out', 'value']
    """
    check_reduction(reduction)
    anim, curves = reduction.animation, reduction.curves
    frames = [int(f) for f in curves.frames]
    channels, col = [], 0
    for name, chans in zip(anim.names, anim.channels, strict=True):
        for chan in chans:
            keys = [{"frame": f, "value": float(v), "in": float(i), "out": float(o)}
                    for f, v, i, o in zip(frames, curves.values[:, col].tolist(),
                                          curves.in_slopes[:, col].tolist(),
                                          curves.out_slopes[:, col].tolist(), strict=True)]
            channels.append({"joint": name, "channel": chan, "keys": keys})
            col += 1
    quaternions = []
    for j, qc in reduction.quaternions.items():
        keys = [{"frame": f, "value": v, "in": i, "out": o}
                for f, v, i, o in zip(frames, qc.values.tolist(), qc.in_slopes.tolist(),
                                      qc.out_slopes.tolist(), strict=True)]
        quaternions.append({"joint": anim.names[j], "order": "xyzw", "keys": keys})
    return {
        "format": "keyposes-keys",
        "version": 2,
        "source": str(anim.source),
        "frame_time": float(anim.frame_time),
        "fps": float(anim.fps),
        "frames": [int(reduction.frames[0]), int(reduction.frames[-1])],
        "tangents": curves.tangents,
        "units": {"position": "the file's length unit", "rotation": "degrees",
                  "time": "frames", "tangent": "value per frame"},
        "keyframes": [int(k) for k in reduction.keyframes],
        "breakdowns": [int(k) for k in reduction.breakdowns],
        "channels": channels,
        "rotations": reduction.rotations,
        "quaternions": quaternions,
    }


def write_keys_json(reduction, path) -> Path:
    """Write the keys of a reduction as JSON (atomically; never over the source file).

    Parameters
    ----------
    reduction : Reduction
    path : str or os.PathLike

    Returns
    -------
    pathlib.Path
    """
    check_reduction(reduction)
    path = Path(os.fspath(path))
    refuse_source(reduction.animation, path)
    obj = keys_dict(reduction)
    return replace_atomically(path, lambda f: f.write(json.dumps(obj, indent=1) + "\n"))


def check_reduction(reduction, name: str = "reduction") -> None:
    """TypeError unless ``reduction`` is a :class:`~keyposes.Reduction` (shared by the
    writers of keys: JSON and glTF)."""
    from keyposes.reduction.reducer import Reduction  # reduction does not import io

    check_type(reduction, Reduction, name, "a Reduction (from keyposes.reduce)",
               hint="keyposes.reduce(anim, keyframes) makes one from an Animation and its "
               "keys")
