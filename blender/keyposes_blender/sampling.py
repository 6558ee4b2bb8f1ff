"""World-space motion of an object as Blender evaluates it, as a keyposes Curve.

Every frame is set on the scene and read back from the evaluated depsgraph, so constraints,
drivers, NLA strips and parents count, exactly as the viewport shows them.

* An armature gives the world-space heads of the chosen pose bones (the joints), and rotation
  locators on the chosen bones: points at ``r * (1, 0, 0)`` and ``r * (0, 1, 0)`` in the
  bone's own frame, which move with its world rotation only (keyposes' "orthogonal" locators).
* Any other object gives its world-space location and rotation locators of its own rotation.
"""

from __future__ import annotations

import difflib

import numpy as np

#: Locator radius as a fraction of the object's size (as keyposes.curve's default).
RADIUS_FRACTION = 0.1
MODES = ("TRANSLATION", "ROTATION", "BOTH")


def frame_range(scene) -> tuple[int, int]:
    """The scene's frame range, or its preview range when that is on (ends included)."""
    if scene.use_preview_range:
        return scene.frame_preview_start, scene.frame_preview_end
    return scene.frame_start, scene.frame_end


def parse_names(text: str) -> list[str]:
    """Comma-separated names, blanks dropped ("Head, LeftHand" -> ["Head", "LeftHand"])."""
    return [name.strip() for name in text.split(",") if name.strip()]


def resolve_bones(obj, names: list[str], param: str) -> list[int]:
    """Indices of the named pose bones; all bones when `names` is empty."""
    bones = [b.name for b in obj.pose.bones]
    if not names:
        return list(range(len(bones)))
    out = []
    for name in names:
        if name not in bones:
            close = difflib.get_close_matches(name, bones, n=3, cutoff=0.5)
            hint = f"; did you mean {', '.join(map(repr, close))}?" if close else ""
            raise ValueError(f"{param}: armature {obj.name!r} has no bone named {name!r}{hint}")
        if bones.index(name) in out:
            raise ValueError(f"{param}: bone {name!r} is listed twice")
        out.append(bones.index(name))
    return out


def sample_motion(context, obj, frames, bones, rotation_bones, progress=None):
    """Joint positions (N, J, 3) and rotations (N, R, 3, 3) in world space, frame by frame.

    ``bones``, ``rotation_bones``: pose-bone indices (ignored for an object that is not an
    armature, which gives J = R = 1: its own location and rotation). ``progress(i)`` is called
    after each frame. The scene's current frame is restored afterwards.
    """
    scene = context.scene
    armature = obj.type == "ARMATURE"
    n_bones = len(obj.pose.bones) if armature else 1
    heads = np.empty(n_bones * 3, dtype=np.float32)
    mats = np.empty(n_bones * 16, dtype=np.float32)
    positions = np.empty((len(frames), len(bones) if armature else 1, 3))
    rotations = np.empty((len(frames), len(rotation_bones) if armature else 1, 3, 3))
    current = scene.frame_current, scene.frame_subframe
    try:
        for i, f in enumerate(frames):
            scene.frame_set(int(f))
            ev = obj.evaluated_get(context.evaluated_depsgraph_get())
            world = np.array(ev.matrix_world, dtype=np.float64)
            if armature:
                ev.pose.bones.foreach_get("head", heads)
                ev.pose.bones.foreach_get("matrix", mats)
                h = heads.reshape(-1, 3)[bones].astype(np.float64)
                positions[i] = h @ world[:3, :3].T + world[:3, 3]
                # foreach_get gives each 4x4 matrix column by column.
                m = mats.reshape(-1, 4, 4).transpose(0, 2, 1)[rotation_bones, :3, :3]
                rotations[i] = world[:3, :3] @ m
            else:
                positions[i, 0] = world[:3, 3]
                rotations[i, 0] = world[:3, :3]
            if progress is not None:
                progress(i)
    finally:
        scene.frame_set(current[0], subframe=current[1])
    return positions, _orthonormal(rotations)


def _orthonormal(m: np.ndarray) -> np.ndarray:
    """The rotation part of each 3x3 matrix (polar decomposition: scale and shear removed)."""
    u, _, vt = np.linalg.svd(m)
    r = u @ vt
    bad = np.linalg.det(r) < 0  # a mirrored object: keep a proper rotation
    if bad.any():
        u[bad, :, -1] *= -1
        r[bad] = u[bad] @ vt[bad]
    return r


def object_size(positions: np.ndarray) -> float:
    """The largest extent of the joints along x, y or z in the first frame (the figure's size),
    or over all frames when that is 0 (a single object: how far it travels); 0 if neither."""
    for pts in (positions[0], positions.reshape(-1, 3)):
        size = float(np.max(pts.max(axis=0) - pts.min(axis=0)))
        if size > 0:
            return size
    return 0.0


def build_curve(positions, rotations, frames, *, mode, labels, translation_weight=1.0,
                rotation_weight=1.0, radius=None):
    """A keyposes Curve from sampled motion (the parts that `mode` asks for).

    ``labels``: (joint names, rotation joint names). ``frames``: scene frame numbers; the
    curve's frames count from the first of them (keyposes wants them >= 0).
    """
    import keyposes

    if mode not in MODES:
        raise ValueError(f"mode: expected one of {', '.join(MODES)}, got {mode!r}")
    pos = None
    names = []
    if mode != "ROTATION":
        pos = np.ascontiguousarray(positions.reshape(len(frames), -1))
        names.append("positions")
    spheres = []
    if mode != "TRANSLATION":
        if radius is None:
            size = object_size(positions)
            radius = RADIUS_FRACTION * size if size > 0 else 1.0
        for j, name in enumerate(labels[1]):
            for axis, suffix in ((0, "x"), (1, "y")):
                spheres.append(np.ascontiguousarray(radius * rotations[:, j, :, axis]))
                names.append(f"{name} locator {suffix}")
    weights = ([translation_weight] if pos is not None else []) + [rotation_weight] * len(
        spheres)
    first = int(frames[0])
    return keyposes.Curve(pos, spheres, weights=weights,
                          frames=np.asarray(frames, dtype=np.int64) - first, labels=names)
