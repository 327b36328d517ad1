"""Scene-wide settings of the add-on, on ``bpy.types.Scene.frog_jump``."""

import bpy
from bpy.props import EnumProperty, PointerProperty

# Identifiers are the core's own `control_mode` strings, so no mapping is needed.
CONTROL_MODE_ITEMS = (
    ("muscle", "Muscle", "The controller sets the activation of each virtual muscle"),
    ("skeleton", "Skeleton", "The controller sets each joint's target angle directly"),
)


class FrogJumpSettings(bpy.types.PropertyGroup):
    """Settings that apply to the whole scene's frog."""

    control_mode: EnumProperty(
        name="Control",
        description="How the evolved controller drives the frog",
        items=CONTROL_MODE_ITEMS,
        default="muscle",
    )


classes = (FrogJumpSettings,)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    bpy.types.Scene.frog_jump = PointerProperty(type=FrogJumpSettings)


def unregister():
    del bpy.types.Scene.frog_jump
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
