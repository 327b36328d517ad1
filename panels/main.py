"""The add-on's main panel: 3D View > Sidebar > Frog."""

import bpy


class FROG_PT_main(bpy.types.Panel):
    bl_label = "Frog Jump"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Frog"

    def draw(self, context):
        layout = self.layout
        settings = context.scene.frog_jump
        layout.prop(settings, "control_mode")
        layout.operator("frog.check_engine")


classes = (FROG_PT_main,)

register, unregister = bpy.utils.register_classes_factory(classes)
