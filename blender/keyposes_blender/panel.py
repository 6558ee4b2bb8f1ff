"""The sidebar panel (3D Viewport > Sidebar > Keyposes): analyze, the diagram, the key poses
with jump-to-frame, keyframe selection and reduction."""

from __future__ import annotations

import bpy

from .props import IMAGE_NAME


class KEYPOSES_UL_poses(bpy.types.UIList):
    def draw_item(self, context, layout, data, item, icon, active_data, active_propname):
        row = layout.row(align=True)
        row.label(text=f"KP{item.rank}")
        row.label(text=f"frame {item.frame}")
        row.label(text=f"{item.saliency:.4f}")
        row.operator("keyposes.jump", text="", icon="TIME").frame = item.frame


class KEYPOSES_PT_panel(bpy.types.Panel):
    bl_label = "Key Poses"
    bl_idname = "KEYPOSES_PT_panel"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Keyposes"

    def draw(self, context):
        layout = self.layout
        state = context.scene.keyposes
        obj = context.active_object
        col = layout.column()
        col.operator("keyposes.analyze", icon="ARMATURE_DATA" if obj and obj.type ==
                     "ARMATURE" else "OBJECT_DATA")
        if not state.poses:
            col.label(text="Analyze the active object's motion", icon="INFO")
            return
        col.label(text=f"Analyzed: {state.object_name}")
        img = bpy.data.images.get(IMAGE_NAME)
        if img is not None and img.preview is not None:
            col.template_icon(icon_value=img.preview.icon_id, scale=9.0)
        layout.template_list("KEYPOSES_UL_poses", "", state, "poses", state, "pose_index",
                             rows=5)

        box = layout.box()
        box.label(text="Keyframes")
        box.row().prop(state, "select_by", expand=True)
        box.prop(state, "k" if state.select_by == "COUNT" else "max_error")
        op = box.operator("keyposes.select_keyframes", icon="MARKER_HLT")
        if state.select_by == "COUNT":
            op.k = state.k
        else:
            op.max_error = state.max_error
        if state.keyframes:
            box.label(text=f"{len(state.keyframes)} keyframes, largest error "
                      f"{state.keyframes_error:.4g}")
            box.operator("keyposes.reduce", icon="ACTION")
        layout.operator("keyposes.clear", icon="X")


CLASSES = (KEYPOSES_UL_poses, KEYPOSES_PT_panel)
