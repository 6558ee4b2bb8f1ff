"""keyposes in Blender: key poses, saliency diagrams and keyframe reduction of the active
object's motion, as Blender evaluates it.

Blender extension (``blender_manifest.toml``); the panel is in 3D Viewport > Sidebar >
Keyposes; from a script: ``bpy.ops.keyposes.analyze()``, ``bpy.ops.keyposes.select_keyframes(
k=8)``, ``bpy.ops.keyposes.reduce()``. The Blender modules are imported in ``register()``, so
the numpy-only parts (``picture``) import without Blender.
"""


def _classes():
    from . import operators, panel

    return operators.CLASSES + panel.CLASSES


def register():
    import bpy

    from . import props

    props.register()
    for cls in _classes():
        bpy.utils.register_class(cls)


def unregister():
    import bpy

    from . import props

    for cls in reversed(_classes()):
        bpy.utils.unregister_class(cls)
    props.unregister()
