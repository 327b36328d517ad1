"""The world the frog is simulated in (``Scene.frog_jump.environment``), and
the validation results shown in the panel (``WindowManager.frog_problems``:
not saved in the .blend and not part of the scene, so validating never
changes the scene)."""

import bpy
from bpy.props import BoolProperty, FloatProperty, IntProperty, StringProperty

from ..frog_addon.model.schema import bounds, default_of, setting_of
from ..frog_addon.model.spec import Environment
from ..frog_addon.sim.physics_options import DEFAULT_SUBSTEPS
from .from_schema import bool_property, float_property, int_property

_STEP_DEFAULT = default_of(Environment, "control_step_s")
_STEP_LOW, _STEP_HIGH = bounds(Environment, "control_step_s")
_SUBSTEPS = setting_of(Environment, "substeps")
_MODE_SUBSTEPS = ", ".join(f"{count} in {mode} mode" for mode, count in DEFAULT_SUBSTEPS.items())


class FrogEnvironmentSettings(bpy.types.PropertyGroup):
    """The core's Environment (the paper's by default: section 2.1 and 4.2),
    each field derived from its setting (properties/from_schema.py)."""

    gravity: float_property(Environment, "gravity_m_s2", precision=2)
    friction: float_property(Environment, "friction", precision=2)
    # The UI speaks of a rate (Hz), the core of its inverse, the control step.
    control_rate: FloatProperty(
        name="Control Rate", default=1.0 / _STEP_DEFAULT, soft_min=1.0 / _STEP_HIGH,
        soft_max=1.0 / _STEP_LOW, precision=1,
        description=f"Controller updates per second (Hz); default {1.0 / _STEP_DEFAULT:g}",
    )
    episode_steps: int_property(Environment, "episode_steps")
    # 0 stands for the core's None: the control mode's own substeps.
    substeps: IntProperty(
        name=_SUBSTEPS.label, default=0, soft_min=0, soft_max=_SUBSTEPS.high,
        description=f"{_SUBSTEPS.help}; 0 (the default): the control mode's own ({_MODE_SUBSTEPS})",
    )
    light_distance: float_property(Environment, "light_distance_m", precision=2)
    place_on_ground: bool_property(Environment, "place_on_ground")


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
