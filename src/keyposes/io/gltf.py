"""glTF 2.0 binary (``.glb``) export of a reduction: a skin and one animation.

The skeleton becomes a node tree (one node per joint, plus one per ``End Site`` so viewers
show the last bones), the joints a skin, and the reduction one animation.

``interpolation="cubic"`` (default) writes glTF ``CUBICSPLINE`` samplers (cubic Hermite,
tangents per second; rotations normalised after interpolating): the position channels'
fitted curves and, with ``rotations="quaternion"`` (the reduction's default), each joint's
fitted quaternion curve itself, at the reduction's keys. A client that follows the glTF spec
(three.js, Babylon.js) then plays exactly the motion :class:`~keyposes.Reduction` reports
(to float32 rounding). Joints fitted as Euler curves are keyed at every frame with the
reconstruction's rotation and derivative (exact at the frames); ``rotation_keys="frames"``
keys every joint so.

Blender's glTF importer (4.5) does **not** honour ``CUBICSPLINE`` tangents (it keeps the key
values and gives them automatic handles), so a cubic file plays differently there; Blender
users should reduce in Blender with the keyposes extension (it keys Bezier F-curves itself),
or write ``interpolation="linear"``: ``LINEAR`` samplers at every frame, the reconstruction's
translations and rotations, which every client plays alike (at the frames, the reported
motion exactly; lerp/slerp between them).

glTF stores float32 and assumes metres; ``scale`` converts the file's length unit.
pygltflib (the ``[gltf]`` extra) is imported only when writing.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from keyposes._defaults import GLTF_INTERPOLATIONS, GLTF_ROTATION_KEYS
from keyposes._files import refuse_source, replace_atomically
from keyposes._validation import check_choice
from keyposes.io._gltf_keys import rotation_tracks, translation_tracks
from keyposes.io.keys_json import check_reduction

__all__ = ["gltf_bytes", "write_gltf"]


def write_gltf(reduction, path, *, rotation_keys: str = "keys", scale: float = 1.0,
               interpolation: str | None = None) -> Path:
    """Write a reduction as a glTF 2.0 binary file (``.glb``): skin plus animation.

    Parameters
    ----------
    reduction : Reduction
        From :func:`keyposes.reduce`.
    path : str or os.PathLike
        The ``.glb`` to write (atomically; never the animation's own source file).
    rotation_keys : {"keys", "frames"}
        With cubic samplers: ``"keys"`` (default), quaternion-fitted joints keyed at the
        reduction's keys with their fitted curves (editable keys); ``"frames"``, every joint
        at every frame. See the module notes.
    scale : float
        Multiplies every length (glTF's unit is the metre; e.g. 0.01 for centimetres).
    interpolation : {"cubic", "linear"}, optional
        ``"cubic"``: ``CUBICSPLINE`` samplers, the reduction's own curves; ``"linear"``:
        ``LINEAR`` samplers, at the keys for a reduction with ``tangents="linear"`` (what it
        played: lerp and slerp), else at every frame; either way Blender's importer plays
        them as the spec does. Default: ``"linear"`` for a linear reduction, else
        ``"cubic"``.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    ModuleNotFoundError
        If pygltflib is missing: ``pip install "keyposes[gltf]"``.
    TypeError
        If `reduction` is not a Reduction (an Animation needs :func:`keyposes.reduce` first).
    ValueError
        For an unknown `rotation_keys`, a scale that is not finite and positive, a `path`
        ending in ``.gltf`` (the JSON form; this writes ``.glb``), the source file as
        `path`, or a key value or tangent beyond float32's range (glTF stores float32; it
        would be infinity), naming the joint.
    """
    check_reduction(reduction)
    _check_options(rotation_keys, scale, interpolation, reduction)
    path = Path(os.fspath(path))
    if path.suffix.lower() == ".gltf":
        raise ValueError(f"path {str(path)!r}: write_gltf writes binary glTF, whose file "
                         "name ends in .glb (a .gltf file is read as JSON text)")
    refuse_source(reduction.animation, path)
    data = gltf_bytes(reduction, rotation_keys=rotation_keys, scale=scale,
                      interpolation=interpolation)
    return replace_atomically(path, lambda f: f.write(data), binary=True)


def _check_options(rotation_keys, scale, interpolation, reduction):
    """(scale as a float, the interpolation: the reduction's own kind when None)."""
    if rotation_keys not in GLTF_ROTATION_KEYS:
        raise ValueError(f"rotation_keys must be 'keys' or 'frames', got {rotation_keys!r}")
    linear = reduction.curves.tangents == "linear"
    if interpolation is None:
        interpolation = "linear" if linear else GLTF_INTERPOLATIONS[0]
    check_choice(interpolation, "interpolation", GLTF_INTERPOLATIONS)
    if linear and interpolation == "cubic":
        raise ValueError("interpolation must be 'linear' for a reduction with linear "
                         "tangents (it slerps its rotations), got 'cubic'")
    value = float(scale)
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"scale must be a finite number > 0, got {scale!r}")
    return value, interpolation


class _Blob:
    """The binary buffer and its float32 accessors, built up one array at a time: one buffer
    view holds them all (each accessor at its own offset), and an array added again (the key
    times every sampler of a reduction shares) is the same accessor, not a copy."""

    def __init__(self, gl, doc):
        self.gl, self.doc, self.parts, self.size = gl, doc, [], 0
        self.seen: dict[tuple, int] = {}

    def add(self, array: np.ndarray, kind: str, what: str, *, minmax: bool = False) -> int:
        """Append `array` (count rows of the accessor type's width); its accessor index.

        ValueError naming `what` if a value does not fit glTF's float32 (it would be
        stored as infinity, which glTF forbids)."""
        gl, doc = self.gl, self.doc
        with np.errstate(over="ignore"):
            data = np.ascontiguousarray(array, dtype=np.float32)
        if not np.isfinite(data).all():
            big = np.asarray(array, dtype=np.float64).reshape(-1)[
                np.argmax(~np.isfinite(data.reshape(-1)))]
            raise ValueError(f"{what} must fit glTF's float32 (magnitude at most "
                             f"{float(np.finfo(np.float32).max):.4g}), got {big:.4g}; "
                             "scale= shrinks lengths, or write BVH")
        raw = data.tobytes()
        key = (kind, minmax, raw)
        if key in self.seen:
            return self.seen[key]
        extra = {"min": [float(data.min())], "max": [float(data.max())]} if minmax else {}
        doc.accessors.append(gl.Accessor(bufferView=0, byteOffset=self.size or None,
                                         normalized=None, componentType=gl.FLOAT,
                                         count=int(data.shape[0]), type=kind, **extra))
        self.parts.append(raw + b"\0" * (-len(raw) % 4))
        self.size += len(self.parts[-1])
        self.seen[key] = len(doc.accessors) - 1
        return self.seen[key]


def gltf_bytes(reduction, *, rotation_keys: str = "keys", scale: float = 1.0,
               interpolation: str | None = None) -> bytes:
    """The ``.glb`` contents :func:`write_gltf` writes."""
    check_reduction(reduction)
    scale, interpolation = _check_options(rotation_keys, scale, interpolation, reduction)
    try:
        import pygltflib as gl
    except ModuleNotFoundError as exc:
        raise ModuleNotFoundError('writing glTF needs pygltflib: pip install "keyposes[gltf]"'
                                  ) from exc
    anim = reduction.animation
    ft = anim.frame_time
    first = float(reduction.frames[0])
    doc = gl.GLTF2(asset=gl.Asset(generator="keyposes", version="2.0"))
    blob = _Blob(gl, doc)
    # Nodes: joints in file order, then end sites; rest translations are the offsets.
    n_j = anim.n_joints
    nodes = [gl.Node(name=name, translation=(scale * anim.offsets[j]).tolist(), children=[])
             for j, name in enumerate(anim.names)]
    for p, off in anim.end_sites:
        nodes[int(p)].children.append(len(nodes))
        nodes.append(gl.Node(name=f"{anim.names[int(p)]}_end",
                             translation=(scale * np.asarray(off)).tolist()))
    for j, p in enumerate(anim.parents):
        if p >= 0:
            nodes[int(p)].children.append(j)
    for node in nodes:
        if not node.children:
            node.children = None
    doc.nodes = nodes
    roots = [j for j, p in enumerate(anim.parents) if p < 0]
    doc.scenes = [gl.Scene(nodes=roots)]
    doc.scene = 0
    rest = anim.rest_positions() * scale
    inverse_bind = np.zeros((n_j, 4, 4))
    inverse_bind[:] = np.eye(4)
    inverse_bind[:, 3, :3] = -rest  # column-major: the translation is the last column
    doc.skins = [gl.Skin(joints=list(range(n_j)), skeleton=roots[0],
                         inverseBindMatrices=blob.add(inverse_bind.reshape(n_j, 16), "MAT4",
                                                      "the rest pose's joint positions"))]
    samplers, channels = [], []

    def add_sampler(track, kind, node, path_name, factor):
        times = (track.frames - first) * ft
        if track.d_in is None:
            out, how = factor * track.values, "LINEAR"
        else:  # per key: in-tangent, value, out-tangent; tangents per second
            out = factor * np.stack([track.d_in / ft, track.values, track.d_out / ft], axis=1)
            how = "CUBICSPLINE"
        what = f"joint {anim.names[node]!r}'s {path_name} keys and tangents (per second)"
        samplers.append(gl.AnimationSampler(input=blob.add(times, "SCALAR", "key times",
                                                           minmax=True),
                                            output=blob.add(out.reshape(-1, kind[1]),
                                                            kind[0], what),
                                            interpolation=how))
        channels.append(gl.AnimationChannel(sampler=len(samplers) - 1,
                                            target=gl.AnimationChannelTarget(node=node,
                                                                             path=path_name)))

    moves = translation_tracks(reduction, interpolation=interpolation)
    turns = rotation_tracks(reduction, rotation_keys=rotation_keys,
                            interpolation=interpolation)
    for j in range(n_j):
        if j in moves:
            add_sampler(moves[j], ("VEC3", 3), j, "translation", scale)
        if j in turns:
            add_sampler(turns[j], ("VEC4", 4), j, "rotation", 1.0)
    doc.animations = [gl.Animation(name="reduced", samplers=samplers, channels=channels)]
    data = b"".join(blob.parts)
    doc.bufferViews = [gl.BufferView(buffer=0, byteOffset=0, byteLength=len(data))]
    doc.buffers = [gl.Buffer(byteLength=len(data))]
    doc.set_binary_blob(data)
    chunks = doc.save_to_bytes()
    return chunks if isinstance(chunks, bytes) else b"".join(chunks)
