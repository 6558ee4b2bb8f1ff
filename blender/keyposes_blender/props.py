"""What the add-on keeps in the scene (``scene.keyposes``): the last analysis's key poses, the
chosen keyframes and the panel's settings for selecting them."""

from __future__ import annotations

import bpy
from bpy.props import (
    CollectionProperty,
    EnumProperty,
    FloatProperty,
    IntProperty,
    PointerProperty,
    StringProperty,
)

IMAGE_NAME = "Keyposes diagram"


class KeyposeItem(bpy.types.PropertyGroup):
    rank: IntProperty(name="Rank", description="1 for the most salient pose")
    frame: IntProperty(name="Frame", description="Scene frame of the key pose")
    saliency: FloatProperty(name="Saliency", description="Height of the diagram's spike")


class KeyframeItem(bpy.types.PropertyGroup):
    frame: IntProperty(name="Frame", description="Scene frame of a chosen keyframe")


class KeyposesState(bpy.types.PropertyGroup):
    object_name: StringProperty(name="Object", description="The object last analyzed")
    action: PointerProperty(
        type=bpy.types.Action, name="Analyzed action",
        description="The action the object played when it was analyzed: what Reduce fits")
    summary: StringProperty(name="Summary", description="What the last analysis did")
    poses: CollectionProperty(type=KeyposeItem)
    pose_index: IntProperty(name="Key pose", default=0)
    keyframes: CollectionProperty(type=KeyframeItem)
    keyframes_error: FloatProperty(
        name="Largest error",
        description="Largest distance between the motion and its interpolation between the "
        "chosen keyframes (C_k), in scene units",
    )
    select_by: EnumProperty(
        name="Select by",
        items=(
            ("COUNT", "Count", "The optimal k keyframes"),
            ("TOLERANCE", "Tolerance", "The fewest keyframes whose largest error is at most "
             "the tolerance"),
        ),
        default="COUNT",
    )
    k: IntProperty(name="Keyframes", description="Number of keyframes k (ends included)",
                   default=10, min=2, soft_max=200)
    max_error: FloatProperty(
        name="Tolerance",
        description="Largest error allowed between the motion and its interpolation between "
        "the keyframes, in scene units (for positions; locators count as arc lengths)",
        default=0.05, min=0.0, soft_max=1.0, precision=4,
    )


CLASSES = (KeyposeItem, KeyframeItem, KeyposesState)


def register():
    for cls in CLASSES:
        bpy.utils.register_class(cls)
    bpy.types.Scene.keyposes = PointerProperty(type=KeyposesState)


def unregister():
    del bpy.types.Scene.keyposes
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
