"""An armature's action as a keyposes Animation, and the Reduction's keys as F-curves again.

``keyposes.reduce`` fits each joint's rotation as a unit-quaternion curve (cubic components,
normalised: what Blender plays on a bone in QUATERNION mode) and measures the joints after
forward kinematics. To use it on an armature, :class:`Rig` describes the bones as BVH-style
joints: a bone's rest pose relative to its parent's is a rotation ``Rr`` and an offset ``t``
(the parent's ``matrix_local`` inverted times its own), and Blender poses it at
``parent @ [Rr | t] @ basis``. So the joint's local rotation is ``L = Rr q`` (q the bone's
own rotation, in whatever mode it is keyed) and its position channels ``t + Rr l`` (l the
bone's location): the Animation's forward kinematics gives the heads Blender gives (with
unit scale and the default inheritance). Both maps are linear in the curves' components
(``q = Rr^-1 L``, ``l = Rr^-1 (c - t)``), so keys and tangents map over exactly, and the bone
plays the Reduction's curves.
"""

from __future__ import annotations

import warnings

import numpy as np

#: The Animation's rotation channels: intrinsic Z, X, Y (R = Rz Rx Ry, as a BVH file's).
EULER = "ZXY"
ROTATION_CHANNELS = ("Zrotation", "Xrotation", "Yrotation")
POSITION_CHANNELS = ("Xposition", "Yposition", "Zposition")
EULER_MODES = ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX")


def _path(bone_name: str, prop: str) -> str:
    import bpy

    return f'pose.bones["{bpy.utils.escape_identifier(bone_name)}"].{prop}'


def left_product(p: np.ndarray) -> np.ndarray:
    """The 4x4 matrix of ``q -> p q`` on scalar-last quaternions (x, y, z, w)."""
    x, y, z, w = p
    return np.array([[w, -z, y, x], [z, w, -x, y], [-y, x, w, z], [-x, -y, -z, w]])


class Rig:
    """The bones of `obj`, parents first, with their rest relations and the F-curves (of
    `fcurves`, by (data_path, index) -> column) that move them."""

    def __init__(self, obj, fcurves):
        from scipy.spatial.transform import Rotation

        pose = obj.pose.bones
        order, seen = [], set()
        while len(order) < len(pose):  # parents before children, else Blender's order
            for b in pose:
                if b.name not in seen and (b.parent is None or b.parent.name in seen):
                    order.append(b)
                    seen.add(b.name)
        self.bones = order
        self.names = tuple(b.name for b in order)
        index = {name: i for i, name in enumerate(self.names)}
        self.parents = np.array([-1 if b.parent is None else index[b.parent.name]
                                 for b in order], dtype=np.int64)
        rel = []
        for b in order:
            m = np.array(b.bone.matrix_local, dtype=np.float64)
            if b.parent is not None:
                m = np.linalg.inv(np.array(b.parent.bone.matrix_local, dtype=np.float64)) @ m
            rel.append(m)
        rel = np.array(rel)
        self.rest = Rotation.from_matrix(rel[:, :3, :3]).as_matrix()  # orthonormal
        self.offsets = rel[:, :3, 3].copy()
        self.columns = {(fc.data_path, fc.array_index): c for c, fc in enumerate(fcurves)}
        self.modes = [b.rotation_mode for b in order]
        # The bones whose rotation is keyed (in the mode they play) become quaternion curves;
        # the others keep their F-curves (an axis-angle bone among them).
        self.turned = [j for j, b in enumerate(order) if self._rotation_keyed(j)]
        self.moved = [j for j, b in enumerate(order) if not b.bone.use_connect and any(
            (_path(b.name, "location"), i) in self.columns for i in range(3))]

    def _rotation_keyed(self, j) -> bool:
        mode, name = self.modes[j], self.names[j]
        if mode == "QUATERNION":
            return any((_path(name, "rotation_quaternion"), i) in self.columns for i in range(4))
        return mode in EULER_MODES and any(
            (_path(name, "rotation_euler"), i) in self.columns for i in range(3))

    def _component(self, values, j, prop, i, static):
        c = self.columns.get((_path(self.names[j], prop), i))
        return values[:, c] if c is not None else np.full(values.shape[0], static)

    def local_rotations(self, values) -> np.ndarray:
        """(N, J, 3, 3): each bone's own rotation q at each sampled row of `values`."""
        from scipy.spatial.transform import Rotation

        n = values.shape[0]
        out = np.empty((n, len(self.bones), 3, 3))
        for j, b in enumerate(self.bones):
            mode = self.modes[j]
            if mode == "QUATERNION":
                wxyz = np.column_stack([self._component(values, j, "rotation_quaternion", i,
                                                        b.rotation_quaternion[i])
                                        for i in range(4)])
                out[:, j] = Rotation.from_quat(wxyz[:, [1, 2, 3, 0]]).as_matrix()
            elif mode in EULER_MODES:
                xyz = np.column_stack([self._component(values, j, "rotation_euler", i,
                                                       b.rotation_euler[i]) for i in range(3)])
                angles = xyz[:, ["XYZ".index(a) for a in mode]]
                out[:, j] = Rotation.from_euler(mode.lower(), angles).as_matrix()
            else:  # axis-angle: as it stands (its F-curves keep their own fit)
                out[:, j] = np.array(b.matrix_basis, dtype=np.float64)[:3, :3]
        return out

    def animation(self, values, fps: float):
        """The keyposes Animation of the sampled F-curve `values` (N, C), row 0 its frame 0."""
        from scipy.spatial.transform import Rotation

        from keyposes import Animation
        from keyposes.animation import forward_kinematics

        n, n_j = values.shape[0], len(self.bones)
        local = np.einsum("jab,njbc->njac", self.rest, self.local_rotations(values))
        with warnings.catch_warnings():  # gimbal lock in the conversion loses no rotation
            warnings.simplefilter("ignore", UserWarning)
            euler = Rotation.from_matrix(local.reshape(-1, 3, 3)).as_euler(EULER, degrees=True)
        euler = np.unwrap(euler.reshape(n, n_j, 3), period=360.0, axis=0)
        columns, channels = [], []
        for j, b in enumerate(self.bones):
            chans = ROTATION_CHANNELS
            if j in self.moved:
                loc = np.column_stack([self._component(values, j, "location", i, b.location[i])
                                       for i in range(3)])
                columns.append(self.offsets[j] + loc @ self.rest[j].T)
                chans = POSITION_CHANNELS + chans
            columns.append(euler[:, j])
            channels.append(chans)
        motion = np.ascontiguousarray(np.concatenate(columns, axis=1))
        positions, rotations = forward_kinematics(self.parents, self.offsets, channels, motion)
        return Animation(self.names, self.parents, self.offsets, tuple(channels), 1.0 / fps,
                         motion, positions, rotations, source="<Blender armature>")

    def keyed_curves(self, reduction, first: int) -> dict:
        """The F-curves the reduction keys: (data_path, index) -> one-channel KeyCurves at
        scene frames: four rotation_quaternion curves per turned bone, the location curves
        of the moved bones."""
        from keyposes import KeyCurves

        out = {}
        curves = reduction.curves
        start = np.cumsum([0] + [len(c) for c in reduction.animation.channels])

        def put(path, block, value_map, offset=None):
            frames = curves.frames + first
            for part in ("values", "in_slopes", "out_slopes"):
                block[part] = getattr(block["curves"], part) @ value_map.T
            if offset is not None:
                block["values"] = block["values"] + offset
            for i in range(block["values"].shape[1]):
                out[(path, i)] = KeyCurves(frames, block["values"][:, i:i + 1].copy(),
                                           block["in_slopes"][:, i:i + 1].copy(),
                                           block["out_slopes"][:, i:i + 1].copy(),
                                           curves.tangents)

        for j in self.turned:
            rr = self._rest_quaternion(j)
            to_wxyz = np.eye(4)[[3, 0, 1, 2]]
            put(_path(self.names[j], "rotation_quaternion"),
                {"curves": reduction.quaternions[j]}, to_wxyz @ left_product(rr))
        for j in self.moved:
            cols = np.arange(start[j], start[j] + 3)
            sub = KeyCurves(curves.frames, curves.values[:, cols], curves.in_slopes[:, cols],
                            curves.out_slopes[:, cols], curves.tangents)
            inv = self.rest[j].T
            put(_path(self.names[j], "location"), {"curves": sub}, inv,
                offset=-(self.offsets[j] @ inv.T))
        return out

    def _rest_quaternion(self, j) -> np.ndarray:
        """Rr_j^-1 as a scalar-last quaternion."""
        from scipy.spatial.transform import Rotation

        return Rotation.from_matrix(self.rest[j]).inv().as_quat()

    def replaced_paths(self) -> set:
        """(data_path, index) of the F-curves the reduction's curves replace: the turned
        bones' Euler and quaternion rotations, the moved bones' locations."""
        out = set()
        for j in self.turned:
            out |= {(_path(self.names[j], "rotation_euler"), i) for i in range(3)}
            out |= {(_path(self.names[j], "rotation_quaternion"), i) for i in range(4)}
        for j in self.moved:
            out |= {(_path(self.names[j], "location"), i) for i in range(3)}
        return out
