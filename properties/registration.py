"""How a module of properties registers: its PropertyGroups, then the
property that hangs them on a Blender type (``Scene.frog_jump``,
``Object.frog``...); unregistering undoes both in reverse."""

import bpy


def pointer_registration(classes, owner: str, attribute: str, make_property):
    """register() and unregister() of a module's `classes`, hanging
    `make_property()` (a Pointer- or CollectionProperty) on
    ``bpy.types.<owner>.<attribute>`` once they are registered."""

    def register():
        for cls in classes:
            bpy.utils.register_class(cls)
        setattr(getattr(bpy.types, owner), attribute, make_property())

    def unregister():
        delattr(getattr(bpy.types, owner), attribute)
        for cls in reversed(classes):
            bpy.utils.unregister_class(cls)

    return register, unregister
