"""Panels of the add-on, in the 3D View's sidebar (N panel), tab "Frog"."""

from . import authoring, main, overlay

_modules = (main, authoring, overlay)

classes = tuple(cls for module in _modules for cls in module.classes)


def register():
    for module in _modules:
        module.register()


def unregister():
    for module in reversed(_modules):
        module.unregister()
