"""World-space motion of an object as Blender evaluates it, as a keyposes Curve.

Every frame is set on the scene and read back from the evaluated depsgraph, so constraints,
drivers, NLA strips and parents count, exactly as the viewport shows them.

* An armature gives the world-space heads of the chosen pose bones (the joints), and rotation
  locators on the chosen bones: ``keyposes.locators_from_rotations`` of the bones' world
  rotations (points at ``r * (1, 0, 0)`` and ``r * (0, 1, 0)`` in the bone's own frame, which
  move with its world rotation only).
* Any other object gives its world-space location and rotation locators of its own rotation.
"""

from __future__ import annotations

import numpy as np

from keyposes._defaults import RADIUS_FRACTION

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
    """Indices of the named pose bones (keyposes' joint matcher, ``animation.find_joint``:
    the closest names suggested); all bones when `names` is empty."""
    from keyposes.animation import find_joint

    bones = [b.name for b in obj.pose.bones]
    if not names:
        return list(range(len(bones)))
    out = [find_joint(bones, name, param) for name in names]
    if len(set(out)) != len(out):
        twice = next(n for n in names if names.count(n) > 1)
        raise ValueError(f"{param} must not list a bone twice, got {twice!r} twice")
    return out


class Sampler:
    """Joint positions (N, J, 3) and rotations (N, R, 3, 3) in world space, sampled a few
    frames at a time (:meth:`sample`), so that a job can give Blender back its interface
    between two calls.

    ``bones``, ``rotation_bones``: pose-bone indices (ignored for an object that is not an
    armature, which gives J = R = 1: its own location and rotation). Setting the frames
    changes the scene's current frame: the caller restores it.
    """

    def __init__(self, obj, frames, bones, rotation_bones):
        self.obj, self.frames = obj, np.asarray(frames)
        self.armature = obj.type == "ARMATURE"
        n_bones = len(obj.pose.bones) if self.armature else 1
        self.bones, self.rotation_bones = bones, rotation_bones
        self._heads = np.empty(n_bones * 3, dtype=np.float32)
        self._mats = np.empty(n_bones * 16, dtype=np.float32)
        n = len(self.frames)
        self.positions = np.empty((n, len(bones) if self.armature else 1, 3))
        self.rotations = np.empty((n, len(rotation_bones) if self.armature else 1, 3, 3))
        self.done = 0

    @property
    def finished(self) -> bool:
        return self.done == len(self.frames)

    def sample(self, context, count: int) -> int:
        """Sample the next `count` frames (fewer at the end); the frames done so far."""
        scene, obj = context.scene, self.obj
        for i in range(self.done, min(self.done + count, len(self.frames))):
            scene.frame_set(int(self.frames[i]))
            ev = obj.evaluated_get(context.evaluated_depsgraph_get())
            world = np.array(ev.matrix_world, dtype=np.float64)
            if self.armature:
                ev.pose.bones.foreach_get("head", self._heads)
                ev.pose.bones.foreach_get("matrix", self._mats)
                h = self._heads.reshape(-1, 3)[self.bones].astype(np.float64)
                self.positions[i] = h @ world[:3, :3].T + world[:3, 3]
                # foreach_get gives each 4x4 matrix column by column.
                m = self._mats.reshape(-1, 4, 4).transpose(0, 2, 1)[self.rotation_bones, :3, :3]
                self.rotations[i] = world[:3, :3] @ m
            else:
                self.positions[i, 0] = world[:3, 3]
                self.rotations[i, 0] = world[:3, :3]
            self.done = i + 1
        return self.done

    def motion(self):
        """(positions, rotations): the sampled motion, rotations as proper rotation matrices."""
        return self.positions, _orthonormal(self.rotations)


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
    curve's frames count from the first of them (keyposes wants them >= 0). The rotation
    locators are ``keyposes.locators_from_rotations``' orthogonal ones, of radius a tenth of
    the figure's size (``RADIUS_FRACTION``, as ``curve_from_animation``'s).
    """
    from scipy.spatial.transform import Rotation

    import keyposes

    if mode not in MODES:
        raise ValueError(f"mode must be one of {', '.join(MODES)}, got {mode!r}")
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
        n, r = rotations.shape[:2]
        quats = Rotation.from_matrix(rotations.reshape(-1, 3, 3)).as_quat().reshape(n, r, 4)
        spheres = keyposes.locators_from_rotations(quats, radius=radius)
        names += [f"{name} locator {axis}" for name in labels[1] for axis in ("x", "y")]
    weights = ([translation_weight] if pos is not None else []) + [rotation_weight] * len(
        spheres)
    first = int(frames[0])
    return keyposes.Curve(pos, spheres, weights=weights,
                          frames=np.asarray(frames, dtype=np.int64) - first, labels=names)
