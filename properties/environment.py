"""The world the frog is simulated in (``Scene.frog_jump.environment``), and
the validation results shown in the panel (``WindowManager.frog_problems``:
not saved in the .blend and not part of the scene, so validating never
changes the scene)."""

import bpy
from bpy.props import BoolProperty, FloatProperty, IntProperty, StringProperty


class FrogEnvironmentSettings(bpy.types.PropertyGroup):
    """The paper's environment by default (section 2.1 and 4.2)."""

    gravity: FloatProperty(name="Gravity", default=9.8, soft_min=0.0, precision=2,
                           description="Downward acceleration of gravity (m/s^2)")
    friction: FloatProperty(
        name="Friction", default=0.8, soft_min=1e-4, precision=2,
        description="Sliding friction coefficient of every contact (MuJoCo has one; 0.8 is the"
        " paper's static coefficient)",
    )
    control_rate: FloatProperty(name="Control Rate", default=60.0, soft_min=1.0, precision=1,
                                description="Controller updates per second (Hz); the paper: 60")
    episode_steps: IntProperty(name="Episode Steps", default=200, soft_min=1,
                               description="Control steps per episode; the paper: 200 (3.33 s)")
    substeps: IntProperty(
        name="Physics Substeps", default=0, soft_min=0,
        description="Physics steps per control step; 0: the control mode's own (10 in both"
        " modes)",
    )
    light_distance: FloatProperty(
        name="Light Distance", default=5.0, soft_min=1e-3, precision=2,
        description="How far ahead of the head Add Light puts the light (m)",
    )
    place_on_ground: BoolProperty(
        name="Place on Ground", default=True,
        description="Start each episode with the frog's lowest point on the floor",
    )


class FrogProblem(bpy.types.PropertyGroup):
    """One validation problem: its message and the object to fix."""

    message: StringProperty(name="Problem")
    object_name: StringProperty(name="Object")
    severity: StringProperty(name="Severity", default="error",
                             description="error (blocks export) or warning (does not)")


classes = (FrogEnvironmentSettings, FrogProblem)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    bpy.types.WindowManager.frog_problems = bpy.props.CollectionProperty(type=FrogProblem)
    bpy.types.WindowManager.frog_validated = BoolProperty(default=False)


def unregister():
    del bpy.types.WindowManager.frog_validated
    del bpy.types.WindowManager.frog_problems
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
