"""Scene-wide settings of the add-on, on ``bpy.types.Scene.frog_jump``."""

import bpy
from bpy.props import PointerProperty

from ..frog_addon.model.spec import FrogSpec
from .environment import FrogEnvironmentSettings
from .evolution import FrogEvolutionSettings
from .from_schema import bool_property, enum_property, string_property
from .registration import pointer_registration
from .roles import is_body, object_pointer


class FrogJumpSettings(bpy.types.PropertyGroup):
    """Settings that apply to the whole scene's frog, each its FrogSpec field's."""

    control_mode: enum_property(FrogSpec, "control_mode")
    symmetric: bool_property(FrogSpec, "symmetric")
    servo_limit: enum_property(FrogSpec, "servo_limit")
    model_name: string_property(FrogSpec, "name")
    head: object_pointer("Head", is_body, "The body whose path is the fitness (distance to the"
                         " light); empty: the eyes' body")
    environment: PointerProperty(type=FrogEnvironmentSettings, name="Environment")
    evolution: PointerProperty(type=FrogEvolutionSettings, name="Evolution")


classes = (FrogJumpSettings,)

register, unregister = pointer_registration(
    classes, "Scene", "frog_jump", lambda: PointerProperty(type=FrogJumpSettings))
