"""What the in_blender*.py commands share: the add-on registered, a take imported, markers
and error reports read back. Imported inside Blender (the ``bpy`` module)."""

try:
    import bpy
except ImportError:  # imported by pytest's doctest collection in the main environment
    bpy = None


def markers(scene, prefix):
    return sorted(((m.name, m.frame) for m in scene.timeline_markers
                   if m.name.startswith(prefix) and m.name[len(prefix):].isdigit()),
                  key=lambda nm: int(nm[0][len(prefix):]))


def register():
    import keyposes_blender

    keyposes_blender.register()


def import_take(bvh):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_anim.bvh(filepath=bvh, update_scene_duration=True)
    obj = bpy.context.active_object
    scene = bpy.context.scene
    first_key, last_key = obj.animation_data.action.frame_range
    return obj, scene, int(first_key), int(last_key)


def reported(call):
    """The error message an operator reports (bpy raises it as RuntimeError in scripts)."""
    try:
        call()
    except RuntimeError as e:
        return str(e)
    return None
