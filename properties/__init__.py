"""Blender properties of the add-on (PropertyGroups and where they hang).

Scene-wide settings live on ``Scene.frog_jump`` (see ``settings``). Per-object
data (bodies, joints, muscles) will join here as PropertyGroups on
``bpy.types.Object``.
"""

from . import settings

_modules = (settings,)

classes = tuple(cls for module in _modules for cls in module.classes)


def register():
    for module in _modules:
        module.register()


def unregister():
    for module in reversed(_modules):
        module.unregister()
