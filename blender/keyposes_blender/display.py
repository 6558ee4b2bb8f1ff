"""What the user sees: timeline markers (KP1, KP2, ... by rank; KF1, ... for keyframes) and the
diagram image."""

from __future__ import annotations

import re

import bpy
import numpy as np

from .picture import diagram_pixels
from .props import IMAGE_NAME

KEYPOSE_PREFIX = "KP"
KEYFRAME_PREFIX = "KF"
WIDTH, HEIGHT = 512, 160


def replace_markers(scene, prefix: str, frames) -> None:
    """Remove the markers named ``<prefix><number>`` and add one per frame, numbered from 1."""
    pattern = re.compile(rf"{prefix}\d+")
    for marker in [m for m in scene.timeline_markers if pattern.fullmatch(m.name)]:
        scene.timeline_markers.remove(marker)
    for i, f in enumerate(frames, start=1):
        scene.timeline_markers.new(f"{prefix}{i}", frame=int(f))


def update_image(values, keypose_rows=(), keyframe_rows=()):
    """Draw the diagram into the image IMAGE_NAME (made if missing); returns the image."""
    img = bpy.data.images.get(IMAGE_NAME)
    if img is None or tuple(img.size) != (WIDTH, HEIGHT):
        if img is not None:
            bpy.data.images.remove(img)
        img = bpy.data.images.new(IMAGE_NAME, WIDTH, HEIGHT, alpha=True)
    px = diagram_pixels(values, keypose_rows, keyframe_rows, width=WIDTH, height=HEIGHT)
    img.pixels.foreach_set(np.ascontiguousarray(px).ravel())
    img.update()
    img.preview_ensure()
    img.preview.reload()
    return img
