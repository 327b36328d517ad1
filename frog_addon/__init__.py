"""The bpy-free core of the artificial-frog add-on.

It describes a musculoskeletal creature (bodies, hinge joints, virtual
muscles), validates it, writes it as MuJoCo MJCF, and evolves a recurrent
controller for it with ESP neuroevolution. It imports numpy and mujoco only,
never bpy, so it runs in plain Python (``python -m frog_addon ...``) and inside
Blender alike. Imports inside the package are relative, so it works both as a
top-level package and as ``bl_ext.<repo>.<id>.frog_addon``.
"""

__version__ = "0.1.0"
