"""glTF 2.0 binary (``.glb``) export of a reduction: a skin and one animation, CUBICSPLINE.

The skeleton becomes a node tree (one node per joint, plus one per ``End Site`` so viewers
show the last bones), the joints a skin, and the reduction one animation whose samplers use
glTF's ``CUBICSPLINE`` interpolation (cubic Hermite, tangents per second).

What is exact and what is not (glTF keys quaternions, the reduction fits Euler angles):

* **Translations** (position channels, e.g. the root) are the fitted curves themselves:
  the same keys, values and tangents; glTF evaluates the same cubic.
* **Rotations** are keyed at the same frames with the same poses (the key quaternions are
  the file's own local rotations at the keys). A cubic in quaternion components (glTF
  normalises after interpolating) is not a cubic in Euler angles, so the Euler curves cannot
  be carried over exactly; instead the quaternion tangents are fitted by least squares
  (:func:`~keyposes.fit_keys`, same keys, same tangent mode) to the take's own quaternions
  at every frame, the best glTF's interpolation can do with these keys. Between keys glTF's
  motion therefore differs from :attr:`Reduction.reconstructed`, but is as close to the
  take: on the bundled clip with 90 keys (optimal, broken tangents) the max/mean
  joint-position error is 1.01/0.038 against the Euler reconstruction's 1.16/0.044.
* ``rotation_keys="frames"`` keys the rotations at every frame instead, with the
  reconstruction's values and derivatives: glTF then reproduces
  :attr:`Reduction.reconstructed` to float32 precision (6e-5 on that clip, height 26), but
  the rotation keys are no longer the reduction's keys.

glTF stores float32 and assumes metres; ``scale`` converts the file's length unit.
pygltflib (the ``[gltf]`` extra) is imported only when writing.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from keyposes._defaults import GLTF_ROTATION_KEYS
from keyposes._files import refuse_source, replace_atomically
from keyposes._rotations import qmul_c
from keyposes.io.keys_json import check_reduction

__all__ = ["gltf_rotation_keys", "write_gltf"]


def _axis_quaternion(axis: int, theta: np.ndarray, dtheta: np.ndarray):
    """Components of q(theta) about one axis and of dq/dt, theta in radians, (M,) each."""
    half = 0.5 * theta
    s, c = np.sin(half), np.cos(half)
    zero = np.zeros_like(theta)
    q = [zero, zero, zero, c]
    dq = [zero, zero, zero, -0.5 * s * dtheta]
    q[axis] = s
    dq[axis] = 0.5 * c * dtheta
    return q, dq


def local_rotation(axes: str, angles: np.ndarray, slopes: np.ndarray):
    """A joint's local rotation from its Euler channels and its time derivative.

    Parameters
    ----------
    axes : str
        The joint's rotation channel axes in channel order, e.g. ``"ZXY"`` (intrinsic
        product ``R = Rz Rx Ry``, as :func:`~keyposes.load_bvh` reads them).
    angles, slopes : ndarray of float64, shape (M, len(axes))
        Angles in degrees and their rates (degrees per unit time).

    Returns
    -------
    q, dq : ndarray of float64, shape (M, 4)
        Scalar-last unit quaternions and their derivatives (per unit time).
    """
    m = angles.shape[0]
    q = (np.zeros(m), np.zeros(m), np.zeros(m), np.ones(m))
    dq = (np.zeros(m),) * 4
    for i, a in enumerate(axes):
        qa, dqa = _axis_quaternion("XYZ".index(a), np.deg2rad(angles[:, i]),
                                   np.deg2rad(slopes[:, i]))
        q, dq = qmul_c(*q, *qa), tuple(
            x + y for x, y in zip(qmul_c(*dq, *qa), qmul_c(*q, *dqa), strict=True))
    return np.stack(q, axis=-1), np.stack(dq, axis=-1)


def _channel_layout(animation):
    """Per joint: position columns by axis (dict), rotation columns and their axes."""
    layout, col = [], 0
    for chans in animation.channels:
        pos, rot, axes = {}, [], ""
        for c in chans:
            if c.endswith("position"):
                pos["XYZ".index(c[0].upper())] = col
            else:
                rot.append(col)
                axes += c[0].upper()
            col += 1
        layout.append((pos, rot, axes))
    return layout


def _continuous(q: np.ndarray) -> np.ndarray:
    """Quaternions (M, 4) with signs flipped so that neighbours lie in one hemisphere."""
    flip = np.where(np.einsum("ij,ij->i", q[1:], q[:-1]) < 0, -1.0, 1.0)
    return q * np.concatenate([[1.0], np.cumprod(flip)])[:, None]


def gltf_rotation_keys(reduction, *, rotation_keys: str = "keys"):
    """Key times and, per joint with rotation channels, quaternions and tangents.

    ``"keys"``: each joint's local rotation quaternions of the original take at every frame
    (signs made continuous) are fitted by :func:`~keyposes.fit_keys` at the reduction's
    keys, with its tangent mode: values at the keys are the file's own key rotations, and the
    tangents are the least-squares best for glTF's own interpolation (a cubic in quaternion
    components, normalised). ``"frames"``: every frame keyed with the reconstruction's
    rotation and the derivative of the fitted Euler curves' quaternion (arriving and
    leaving).

    Returns
    -------
    frames : ndarray, shape (M,)
        Key times in file frames.
    keys : dict of int -> (q, d_in, d_out), each ndarray of shape (M, 4)
        Per joint index: quaternions and tangents (per frame).
    """
    from keyposes.reduction.fit import fit_keys

    curves = reduction.curves
    span = reduction.frames
    if rotation_keys == "keys":
        frames = curves.frames
        angles = reduction.animation.motion[span[0] : span[-1] + 1]
        s_in = s_out = np.zeros_like(angles)
    else:
        frames = span.astype(np.float64)
        angles = curves.evaluate(frames)
        s_in, s_out = curves.slopes(frames)
    keys = {}
    for j, (_pos, rot, axes) in enumerate(_channel_layout(reduction.animation)):
        if not rot:
            continue
        q, d_out = local_rotation(axes, angles[:, rot], s_out[:, rot])
        q_c = _continuous(q)
        if rotation_keys == "keys":
            fit = fit_keys(q_c, reduction.keyframes - span[0], tangents=curves.tangents)
            keys[j] = (fit.values, fit.in_slopes, fit.out_slopes)
        else:
            _, d_in = local_rotation(axes, angles[:, rot], s_in[:, rot])
            sign = np.sign(np.einsum("ij,ij->i", q_c, q))[:, None]
            keys[j] = (q_c, d_in * sign, d_out * sign)
    return frames, keys


def write_gltf(reduction, path, *, rotation_keys: str = "keys", scale: float = 1.0) -> Path:
    """Write a reduction as a glTF 2.0 binary file (``.glb``): skin plus animation.

    Parameters
    ----------
    reduction : Reduction
        From :func:`keyposes.reduce`.
    path : str or os.PathLike
        The ``.glb`` to write (atomically; never the animation's own source file).
    rotation_keys : {"keys", "frames"}
        ``"keys"`` (default): rotations keyed at the reduction's keys, tangents fitted in
        quaternion space (editable keys); ``"frames"``: at every frame (matches the
        reconstruction, many keys). See the module notes.
    scale : float
        Multiplies every length (glTF's unit is the metre; e.g. 0.01 for centimetres).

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
    if rotation_keys not in GLTF_ROTATION_KEYS:
        raise ValueError(f"rotation_keys must be 'keys' or 'frames', got {rotation_keys!r}")
    scale = float(scale)
    if not (np.isfinite(scale) and scale > 0):
        raise ValueError(f"scale must be a finite number > 0, got {scale!r}")
    path = Path(os.fspath(path))
    if path.suffix.lower() == ".gltf":
        raise ValueError(f"path {str(path)!r}: write_gltf writes binary glTF, whose file "
                         "name ends in .glb (a .gltf file is read as JSON text)")
    refuse_source(reduction.animation, path)
    data = gltf_bytes(reduction, rotation_keys=rotation_keys, scale=scale)
    return replace_atomically(path, lambda f: f.write(data), binary=True)


class _Blob:
    """The binary buffer and its float32 accessors, built up one array at a time."""

    def __init__(self, gl, doc):
        self.gl, self.doc, self.parts, self.size = gl, doc, [], 0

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
        doc.bufferViews.append(gl.BufferView(buffer=0, byteOffset=self.size,
                                             byteLength=len(raw)))
        extra = {"min": [float(data.min())], "max": [float(data.max())]} if minmax else {}
        doc.accessors.append(gl.Accessor(bufferView=len(doc.bufferViews) - 1,
                                         componentType=gl.FLOAT, count=int(data.shape[0]),
                                         type=kind, **extra))
        self.parts.append(raw + b"\0" * (-len(raw) % 4))
        self.size += len(self.parts[-1])
        return len(doc.accessors) - 1


def gltf_bytes(reduction, *, rotation_keys: str = "keys", scale: float = 1.0) -> bytes:
    """The ``.glb`` contents :func:`write_gltf` writes."""
    check_reduction(reduction)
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

    def add_sampler(frames, values, d_in, d_out, kind, node, path_name):
        times = (np.asarray(frames, dtype=np.float64) - first) * ft
        out = np.stack([d_in / ft, values, d_out / ft], axis=1)  # per key: in, value, out
        what = f"joint {anim.names[node]!r}'s {path_name} keys and tangents (per second)"
        samplers.append(gl.AnimationSampler(input=blob.add(times, "SCALAR", "key times",
                                                           minmax=True),
                                            output=blob.add(out.reshape(-1, values.shape[1]),
                                                            kind, what),
                                            interpolation="CUBICSPLINE"))
        channels.append(gl.AnimationChannel(sampler=len(samplers) - 1,
                                            target=gl.AnimationChannelTarget(node=node,
                                                                             path=path_name)))

    curves = reduction.curves
    rot_frames, rot_keys = gltf_rotation_keys(reduction, rotation_keys=rotation_keys)
    for j, (pos, _rot, _axes) in enumerate(_channel_layout(anim)):
        if pos:
            k = curves.n_keys
            values = np.tile(scale * anim.offsets[j], (k, 1))
            d_in, d_out = np.zeros((k, 3)), np.zeros((k, 3))
            for axis, col in pos.items():
                values[:, axis] = scale * curves.values[:, col]
                d_in[:, axis] = scale * curves.in_slopes[:, col]
                d_out[:, axis] = scale * curves.out_slopes[:, col]
            add_sampler(curves.frames, values, d_in, d_out, "VEC3", j, "translation")
        if j in rot_keys:
            add_sampler(rot_frames, *rot_keys[j], "VEC4", j, "rotation")
    doc.animations = [gl.Animation(name="reduced", samplers=samplers, channels=channels)]
    data = b"".join(blob.parts)
    doc.buffers = [gl.Buffer(byteLength=len(data))]
    doc.set_binary_blob(data)
    chunks = doc.save_to_bytes()
    return chunks if isinstance(chunks, bytes) else b"".join(chunks)
