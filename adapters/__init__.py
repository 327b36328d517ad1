"""The only code that crosses between the Blender scene and the core:
`blender_to_core` reads the scene into a FrogSpec, `core_to_blender` writes
the core's data (models, baked motion) into the scene."""
