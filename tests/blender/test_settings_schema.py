"""Every Blender property of a core setting agrees with its field
(frog_addon/model/schema.py): default, slider limits, label; its tooltip
prints the live default; and its hard limits are Blender's own, so nothing
clamps silently (a bad value is kept for Validate to name)."""

import importlib
import math

# (PropertyGroup, property, core dataclass, field): the properties that are
# their field one to one.
DIRECT = (
    ("FrogEnvironmentSettings", "gravity", "Environment", "gravity_m_s2"),
    ("FrogEnvironmentSettings", "friction", "Environment", "friction"),
    ("FrogEnvironmentSettings", "episode_steps", "Environment", "episode_steps"),
    ("FrogEnvironmentSettings", "light_distance", "Environment", "light_distance_m"),
    ("FrogEnvironmentSettings", "place_on_ground", "Environment", "place_on_ground"),
    ("FrogObjectProperties", "density", "Body", "density_kg_m3"),
    ("FrogObjectProperties", "stiffness", "HingeJoint", "stiffness_nm_per_rad"),
    ("FrogObjectProperties", "damping", "HingeJoint", "damping_nms_per_rad"),
    ("FrogObjectProperties", "tendon_stiffness", "VirtualMuscle", "tendon_stiffness_n_per_m"),
    ("FrogObjectProperties", "tendon_damping", "VirtualMuscle", "tendon_damping_ns_per_m"),
    ("FrogEvolutionSettings", "generations", "RunSettings", "generations"),
    ("FrogEvolutionSettings", "subpop_size", "RunSettings", "subpop_size"),
    ("FrogEvolutionSettings", "trials_per_neuron", "RunSettings", "trials_per_neuron"),
    ("FrogEvolutionSettings", "hidden_units", "RunSettings", "n_hidden"),
    ("FrogEvolutionSettings", "stagnation", "RunSettings", "stagnation_generations"),
    ("FrogEvolutionSettings", "seed", "RunSettings", "seed"),
)
HOMES = {"RunSettings": "evolve.run"}  # the others are in model.spec
# A muscle's K, B and U: the field has no default; a new muscle starts with the paper's.
NO_CORE_DEFAULT = (
    ("elastic_k", "elastic_k_per_m", 20.0),
    ("viscous_b", "viscous_b_s_per_m", 1.0),
    ("max_force", "max_force_n", 20.0),
)
# Optional numbers whose None is 0 in Blender.
UNSET_IS_ZERO = (
    ("servo_torque", "HingeJoint", "servo_max_torque_nm"),
    ("max_pull", "VirtualMuscle", "max_pull_n"),
)


def _core(addon, module):
    return importlib.import_module(f"{addon.__name__}.frog_addon.{module}")


def _rna(addon, group, name):
    classes = {cls.__name__: cls for cls in addon.properties.classes}
    return classes[group].bl_rna.properties[name]


def _close(a, b):
    return math.isclose(a, b, rel_tol=1e-6)  # Blender keeps floats in float32


def _unclamped(prop):
    # Blender's own hard limits, the type's whole range: nothing clamps
    if prop.type == "FLOAT":
        assert prop.hard_min < -1e30 and prop.hard_max > 1e30, prop.identifier
    elif prop.type == "INT":
        assert (prop.hard_min, prop.hard_max) == (-(2**31), 2**31 - 1), prop.identifier


def test_every_property_of_a_setting_is_its_field(addon):
    schema = _core(addon, "model.schema")
    for group, name, cls_name, field in DIRECT:
        cls = getattr(_core(addon, HOMES.get(cls_name, "model.spec")), cls_name)
        prop, info = _rna(addon, group, name), schema.setting_of(cls, field)
        default = schema.default_of(cls, field)
        where = f"{group}.{name} vs {cls_name}.{field}"
        assert prop.name == info.label, where
        assert _close(prop.default, default), where
        assert info.help in prop.description, where
        if prop.type != "BOOLEAN":
            low, high = schema.bounds(cls, field)
            # an unbounded side slides over the type's whole range
            high = prop.hard_max if high is None else high
            assert _close(prop.soft_min, low) and _close(prop.soft_max, high), where
            assert f"default {default:g}" in prop.description, (where, prop.description)
        _unclamped(prop)


def test_a_muscles_k_b_and_u_are_their_fields_but_for_the_default(addon):
    import dataclasses

    schema, spec = _core(addon, "model.schema"), _core(addon, "model.spec")
    for name, field, start in NO_CORE_DEFAULT:
        prop, info = _rna(addon, "FrogObjectProperties", name), schema.setting_of(
            spec.VirtualMuscle, field)
        assert schema.default_of(spec.VirtualMuscle, field) is dataclasses.MISSING, field
        assert prop.name == info.label and info.help in prop.description, name
        assert _close(prop.default, start) and f"default {start:g}" in prop.description, name
        low, high = schema.bounds(spec.VirtualMuscle, field)
        assert _close(prop.soft_min, low) and _close(prop.soft_max, high), name
        _unclamped(prop)


def test_an_optional_number_is_zero_when_unset_and_slides_to_its_fields_high(addon):
    schema, spec = _core(addon, "model.schema"), _core(addon, "model.spec")
    for name, cls_name, field in UNSET_IS_ZERO:
        cls = getattr(spec, cls_name)
        prop, info = _rna(addon, "FrogObjectProperties", name), schema.setting_of(cls, field)
        assert schema.default_of(cls, field) is None and prop.default == 0.0, name
        assert prop.name == info.label and info.help in prop.description, name
        assert prop.soft_min == 0.0 and _close(prop.soft_max, info.high), name
        _unclamped(prop)


def test_a_bodys_mass_is_its_field_but_for_the_default(addon):
    schema, spec = _core(addon, "model.schema"), _core(addon, "model.spec")
    prop, info = _rna(addon, "FrogObjectProperties", "mass"), schema.setting_of(
        spec.Body, "mass_kg")
    assert schema.default_of(spec.Body, "mass_kg") is None  # Set Mass off
    assert prop.name == info.label and info.help in prop.description
    assert _close(prop.soft_min, info.low) and _close(prop.soft_max, info.high)
    _unclamped(prop)


def test_control_rate_is_the_inverse_of_the_control_step(addon):
    schema, spec = _core(addon, "model.schema"), _core(addon, "model.spec")
    prop = _rna(addon, "FrogEnvironmentSettings", "control_rate")
    low, high = schema.bounds(spec.Environment, "control_step_s")
    rate = 1 / schema.default_of(spec.Environment, "control_step_s")
    assert _close(prop.default, rate)
    assert _close(prop.soft_min, 1 / high) and _close(prop.soft_max, 1 / low)
    assert f"default {rate:g}" in prop.description, prop.description
    _unclamped(prop)


def test_substeps_tooltip_prints_the_modes_live_number(addon):
    schema, spec = _core(addon, "model.schema"), _core(addon, "model.spec")
    physics_options = _core(addon, "sim.physics_options")
    prop = _rna(addon, "FrogEnvironmentSettings", "substeps")
    # 0 stands for the field's None: the control mode's own
    assert schema.default_of(spec.Environment, "substeps") is None and prop.default == 0
    assert prop.soft_max == schema.bounds(spec.Environment, "substeps")[1]
    for mode, count in physics_options.DEFAULT_SUBSTEPS.items():
        assert f"{count} in {mode} mode" in prop.description, prop.description
    _unclamped(prop)


def test_a_value_beyond_the_slider_is_kept_and_validation_names_it(addon):
    import bpy

    environment = bpy.context.scene.frog_jump.environment
    environment.friction = 50.0  # above the field's range
    assert environment.friction == 50.0
    spec, validation = _core(addon, "model.spec"), _core(addon, "model.validation")
    presets = _core(addon, "model.presets")
    frog = presets.paper_frog()
    frog.environment = spec.Environment(friction=environment.friction)
    messages = [str(problem) for problem in validation.validate(frog)]
    assert any("friction" in message and "10" in message for message in messages), messages
