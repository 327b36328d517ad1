"""Every Blender property of a core setting agrees with its field
(frog_addon/model/schema.py): label, default (or, for a field with none,
its record's start), slider limits, choices; its tooltip prints the live
default; and its hard limits are Blender's own, so nothing clamps silently
(a bad value is kept for Validate to name). Every property the add-on
registers is one of them or listed as no setting, so a new property must be
one or the other. Lengths are compared at the scene's unit scale 1, where a
scene unit is the core's metre."""

import importlib
import math

import bpy

# How a property stands for its field:
DIRECT = "the field one to one"
UNSET_IS_ZERO = "an optional number whose None is 0 in Blender"
RANGE_END = "one end of the field's (low, high) pair"
ONLY = "the field's choices that Blender offers"
# (PropertyGroup, property) -> (module, core dataclass, field, how)
SETTINGS = {
    **{("FrogEnvironmentSettings", name): ("model.spec", "Environment", field, DIRECT)
       for name, field in (("gravity", "gravity_m_s2"), ("friction", "friction"),
                           ("episode_steps", "episode_steps"),
                           ("light_distance", "light_distance_m"),
                           ("place_on_ground", "place_on_ground"))},
    **{("FrogObjectProperties", name): ("model.spec", cls, field, DIRECT)
       for name, cls, field in (
           ("mass", "Body", "mass_kg"), ("density", "Body", "density_kg_m3"),
           ("initial_angle", "HingeJoint", "initial_angle_rad"),
           ("stiffness", "HingeJoint", "stiffness_nm_per_rad"),
           ("damping", "HingeJoint", "damping_nms_per_rad"),
           ("elastic_k", "VirtualMuscle", "elastic_k_per_m"),
           ("viscous_b", "VirtualMuscle", "viscous_b_s_per_m"),
           ("max_force", "VirtualMuscle", "max_force_n"),
           ("tendon_stiffness", "VirtualMuscle", "tendon_stiffness_n_per_m"),
           ("tendon_damping", "VirtualMuscle", "tendon_damping_ns_per_m"),
           ("wrap_radius", "WrapCylinder", "radius_m"))},
    ("FrogObjectProperties", "range_min"): ("model.spec", "HingeJoint", "range_rad", RANGE_END),
    ("FrogObjectProperties", "range_max"): ("model.spec", "HingeJoint", "range_rad", RANGE_END),
    ("FrogObjectProperties", "servo_torque"): (
        "model.spec", "HingeJoint", "servo_max_torque_nm", UNSET_IS_ZERO),
    ("FrogObjectProperties", "max_pull"): ("model.spec", "VirtualMuscle", "max_pull_n",
                                           UNSET_IS_ZERO),
    ("FrogObjectProperties", "natural_length"): (
        "model.spec", "VirtualMuscle", "natural_length_m", UNSET_IS_ZERO),
    **{("FrogJumpSettings", name): ("model.spec", "FrogSpec", field, DIRECT)
       for name, field in (("control_mode", "control_mode"), ("symmetric", "symmetric"),
                           ("servo_limit", "servo_limit"), ("model_name", "name"))},
    **{("FrogEvolutionSettings", name): ("evolve.run_settings", "RunSettings", field, DIRECT)
       for name, field in (("algorithm", "algorithm"), ("generations", "generations"),
                           ("subpop_size", "subpop_size"),
                           ("trials_per_neuron", "trials_per_neuron"),
                           ("hidden_units", "n_hidden"), ("stagnation", "stagnation_generations"),
                           ("seed", "seed"))},
    **{("FrogEvolutionSettings", name): ("evolve.run_settings", "SessionSettings", name, DIRECT)
       for name in ("threads", "preview_every", "fps_mode")},
    ("FrogEvolutionSettings", "backend"): ("evolve.run_settings", "SessionSettings", "backend",
                                           ONLY),
}
# Tested on their own below: the UI's rate is the inverse of the core's step;
# the substeps' 0 is the control mode's own number.
OWN_TESTS = {("FrogEnvironmentSettings", "control_rate"),
             ("FrogEnvironmentSettings", "substeps")}
# Properties that are no setting: which object is what and where it hangs
# (roles, pointers, the muscle's path), the run's folder, what a run and
# Validate show (progress, problems).
NOT_SETTINGS = {
    "FrogObjectProperties": {"role", "order", "use_mass", "welded_to", "parent_body",
                             "child_body", "axis", "points", "wraps", "side", "action", "body",
                             "joint"},
    "FrogMusclePoint": {"point"},
    "FrogMuscleWrap": {"wrap"},
    "FrogJumpSettings": {"head", "environment", "evolution"},
    "FrogEvolutionSettings": {"run_folder"},
    "FrogProgress": "every one",
    "FrogProblem": "every one",
}
# Blender's own property of every PropertyGroup.
BLENDERS_OWN = {"rna_type", "name"}


def _core(addon, module):
    return importlib.import_module(f"{addon.__name__}.frog_addon.{module}")


def _groups(addon):
    return {cls.__name__: cls for cls in addon.properties.classes}


def _rna(addon, group, name):
    return _groups(addon)[group].bl_rna.properties[name]


def _close(a, b):
    return math.isclose(a, b, rel_tol=1e-6)  # Blender keeps floats in float32


def _unclamped(prop):
    # Blender's own hard limits, the type's whole range: nothing clamps
    if prop.type == "FLOAT":
        assert prop.hard_min < -1e30 and prop.hard_max > 1e30, prop.identifier
    elif prop.type == "INT":
        assert (prop.hard_min, prop.hard_max) == (-(2**31), 2**31 - 1), prop.identifier


def test_every_property_is_a_setting_or_listed_as_none(addon):
    unknown = set()
    for group, cls in _groups(addon).items():
        listed = NOT_SETTINGS.get(group, set())
        for prop in cls.bl_rna.properties:
            name = prop.identifier
            if (name in BLENDERS_OWN or listed == "every one" or name in listed
                    or (group, name) in SETTINGS or (group, name) in OWN_TESTS):
                continue
            unknown.add((group, name))
    assert unknown == set(), "give each its field's record (model/schema.py) or list it"
    for group, name in (*SETTINGS, *OWN_TESTS):
        assert name in _groups(addon)[group].bl_rna.properties, (group, name)


def _choices(prop):
    return tuple((item.identifier, item.name, item.description) for item in prop.enum_items)


def test_every_property_of_a_setting_is_its_field(addon):
    schema = _core(addon, "model.schema")
    for (group, name), (module, cls_name, field, how) in SETTINGS.items():
        cls = getattr(_core(addon, module), cls_name)
        prop, info = _rna(addon, group, name), schema.setting_of(cls, field)
        start, (low, high) = schema.start_of(cls, field), schema.bounds(cls, field)
        where = f"{group}.{name} vs {cls_name}.{field}"
        assert info.help in prop.description, where
        if how == RANGE_END:
            end = ("range_min", "range_max").index(name)
            start = start[end]
            assert prop.name == ("Minimum", "Maximum")[end], where
        else:
            assert prop.name == info.label, where
        if how == UNSET_IS_ZERO:
            assert schema.default_of(cls, field) is None and prop.default == 0.0, where
            assert prop.soft_min == 0.0 and _close(prop.soft_max, high), where
            assert "0 (the default)" in prop.description, where
        elif prop.type == "ENUM":
            offered = tuple(item for item in info.choices if how != ONLY or item[0] in
                            ("local", "warp"))
            assert _choices(prop) == offered and prop.default == start, where
            assert f"default {start}" in prop.description, where
        elif prop.type == "STRING":
            assert prop.default == start and f"default {start!r}" in prop.description, where
        elif prop.type == "BOOLEAN":
            assert prop.default == start, where
            assert f"default {'on' if start else 'off'}" in prop.description, where
        else:
            assert _close(prop.default, start), where
            # an unbounded side slides over the type's whole range
            high = prop.hard_max if high is None else high
            assert _close(prop.soft_min, low) and _close(prop.soft_max, high), where
            shown = math.degrees(start) if prop.subtype == "ANGLE" else start
            assert f"default {shown:g}" in prop.description, (where, prop.description)
        _unclamped(prop)


def test_a_field_without_a_default_starts_at_its_records_start(addon):
    import dataclasses

    schema, spec = _core(addon, "model.schema"), _core(addon, "model.spec")
    for name, cls, field, start in (
            ("elastic_k", spec.VirtualMuscle, "elastic_k_per_m", 20.0),
            ("viscous_b", spec.VirtualMuscle, "viscous_b_s_per_m", 1.0),
            ("max_force", spec.VirtualMuscle, "max_force_n", 20.0),
            ("wrap_radius", spec.WrapCylinder, "radius_m", 0.005),
            ("range_min", spec.HingeJoint, "range_rad", -1.0),
            ("range_max", spec.HingeJoint, "range_rad", 1.0)):
        assert schema.default_of(cls, field) is dataclasses.MISSING, field
        assert _close(_rna(addon, "FrogObjectProperties", name).default, start), name
    # Set Mass off is the core's None; the mass field then starts a body at 0.1 kg
    assert schema.default_of(spec.Body, "mass_kg") is None
    assert _close(_rna(addon, "FrogObjectProperties", "mass").default, 0.1)
    assert _rna(addon, "FrogJumpSettings", "model_name").default == "frog"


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


def test_the_scene_reads_into_the_cores_defaults(addon):
    import bpy

    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    spec, run_settings = _core(addon, "model.spec"), _core(addon, "evolve.run_settings")
    assert addon.adapters.blender_to_core.run_settings(scene) == run_settings.RunSettings()
    session = run_settings.SessionSettings()
    evolution = scene.frog_jump.evolution
    assert (evolution.threads, evolution.backend, evolution.preview_every,
            evolution.fps_mode) == (session.threads, session.backend, session.preview_every,
                                    session.fps_mode)
    settings, schema = scene.frog_jump, _core(addon, "model.schema")
    assert (settings.control_mode, settings.symmetric, settings.servo_limit) == tuple(
        schema.default_of(spec.FrogSpec, name) for name in ("control_mode", "symmetric",
                                                             "servo_limit"))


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


def test_the_evolution_panel_lists_only_the_chosen_algorithms_options(addon):
    import bpy

    bpy.ops.wm.read_homefile(use_empty=True)
    evolution = bpy.context.scene.frog_jump.evolution
    panel = importlib.import_module(f"{addon.__name__}.panels.evolution")
    schema, run_settings = _core(addon, "model.schema"), _core(addon, "evolve.run_settings")
    properties = importlib.import_module(f"{addon.__name__}.properties.evolution")
    # the panel's map to the fields is the properties' own
    for name, field in properties.RUN_FIELDS.items():
        info = schema.setting_of(run_settings.RunSettings, field)
        assert info.help in _rna(addon, "FrogEvolutionSettings", name).description, name
    esp_only = {name for name, field in properties.RUN_FIELDS.items()
                if schema.setting_of(run_settings.RunSettings, field).algorithm == "esp"}
    assert esp_only == {"subpop_size", "trials_per_neuron", "stagnation"}
    assert evolution.algorithm == "esp"
    assert panel.shown_settings(evolution) == panel.LISTED_SETTINGS
    assert panel.hidden_note(evolution) is None
    for algorithm, label in (("cosyne", "CoSyNE"), ("cmaes", "CMA-ES")):
        evolution.algorithm = algorithm
        shown = panel.shown_settings(evolution)
        assert shown == tuple(n for n in panel.LISTED_SETTINGS if n not in esp_only), algorithm
        assert panel.hidden_note(evolution) == f"{label} uses its own settings; ESP's do not apply"


def test_the_operators_options_of_a_setting_take_its_choices(addon):
    # Export MJCF's control: the scene's, or one of the record's modes
    spec = _core(addon, "model.spec")
    prop = bpy.ops.frog.export_mjcf.get_rna_type().properties["mode"]
    info = _core(addon, "model.schema").setting_of(spec.FrogSpec, "control_mode")
    assert prop.name == info.label and prop.default == "SCENE"
    assert _choices(prop)[1:] == info.choices
    # Create Paper Frog: every preset the command line's --preset takes
    variants = _core(addon, "sim.variants")
    prop = bpy.ops.frog.create_paper_frog.get_rna_type().properties["preset"]
    assert [item.identifier for item in prop.enum_items] == list(variants.PRESETS)
    assert prop.default == variants.DEFAULT_PRESET
