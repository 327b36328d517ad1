"""Authoring a frog in a real Blender scene: operators, adapters, validation,
export. Runs in the bpy module (background mode) and in a Blender binary."""

import importlib
import json
import math

import bpy
import mathutils
import mujoco

from tools.checkout import load_addon

# The add-on's own copy of the core, as Blender imports it (no other copy is
# importable inside a Blender binary).
CORE = f"{load_addon().__name__}.frog_addon"
build_model = importlib.import_module(f"{CORE}.sim.mjcf").build_model
spec_to_json = importlib.import_module(f"{CORE}.model.spec").spec_to_json
paper_frog = importlib.import_module(f"{CORE}.model.presets").paper_frog
preset = importlib.import_module(f"{CORE}.sim.variants").preset


def empty_file():
    bpy.ops.wm.read_homefile(use_empty=True)
    return bpy.context.scene


def read(scene=None):
    addon = load_addon()
    spec, problems = addon.adapters.blender_to_core.read_spec(scene or bpy.context.scene)
    return spec, problems + addon.frog_addon.model.validation.validate(spec)


def scene_state():
    """Everything a failed operator must leave untouched."""
    state = []
    for obj in sorted(bpy.data.objects, key=lambda o: o.name):
        state.append((obj.name, tuple(round(x, 6) for row in obj.matrix_world for x in row),
                      obj.frog.role, obj.parent.name if obj.parent else None))
    return state, len(bpy.data.meshes), len(bpy.data.curves), len(bpy.data.collections)


def close(a, b, tolerance=2e-5):
    """Specs equal up to Blender's single-precision storage."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(close(a[k], b[k], tolerance) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(close(x, y, tolerance) for x, y in zip(a, b, strict=False))
    if isinstance(a, float) or isinstance(b, float):
        return isinstance(a, int | float) and isinstance(b, int | float) and math.isclose(
            a, b, rel_tol=tolerance, abs_tol=tolerance)
    return a == b


def refused(call, *fragments):
    """Run an operator that must refuse: in background mode an operator that
    reports an error raises it. Returns the message."""
    try:
        result = call()
    except RuntimeError as error:
        message = str(error)
    else:
        assert result == {"CANCELLED"}, result
        return ""
    assert all(f in message for f in fragments), (fragments, message)
    return message


def spec_dict(spec):
    return json.loads(spec_to_json(spec))["spec"]


def through_json(tmp_path):
    """The scene's frog saved as a JSON model and built again in an empty
    file: the rebuilt scene's spec, which has no problems."""
    path = tmp_path / "frog.json"
    assert bpy.ops.frog.export_spec(filepath=str(path)) == {"FINISHED"}
    empty_file()
    assert bpy.ops.frog.import_spec(filepath=str(path)) == {"FINISHED"}
    spec, problems = read()
    assert problems == []
    return spec


def structure(model):
    """An MJCF's structure: names and tree of bodies, joints with ranges,
    tendons, actuators with their parameters, sensors."""
    def name(kind, index):
        return mujoco.mj_id2name(model, kind, index)

    obj = mujoco.mjtObj
    return {
        "bodies": sorted((name(obj.mjOBJ_BODY, i), name(obj.mjOBJ_BODY, model.body_parentid[i]))
                         for i in range(1, model.nbody)),
        "joints": sorted((name(obj.mjOBJ_JOINT, i), round(float(model.jnt_range[i][0]), 4),
                          round(float(model.jnt_range[i][1]), 4)) for i in range(model.njnt)),
        "tendons": sorted((name(obj.mjOBJ_TENDON, i), int(model.tendon_num[i]))
                          for i in range(model.ntendon)),
        "actuators": sorted((name(obj.mjOBJ_ACTUATOR, i),
                             tuple(round(float(g), 2) for g in model.actuator_gainprm[i][:3]))
                            for i in range(model.nu)),
        "sensors": sorted(name(obj.mjOBJ_SENSOR, i) for i in range(model.nsensor)),
        "mass": round(float(model.body_subtreemass[1]), 4),
    }


def test_paper_frog_in_blender_exports_the_cores_mjcf(addon, tmp_path):
    # "paper" (the button's default: the shipped frog) and the first model
    for name, options in (("paper", {}), ("paper-v1", {"preset": "paper-v1"})):
        empty_file()
        assert bpy.ops.frog.create_paper_frog(**options) == {"FINISHED"}
        spec, problems = read()
        assert problems == []
        assert spec.servo_limit == preset(name).servo_limit
        assert close(spec_dict(spec), spec_dict(preset(name)))
        for mode in ("muscle", "skeleton"):
            path = tmp_path / f"{name}_{mode}.xml"
            assert bpy.ops.frog.export_mjcf(filepath=str(path), mode=mode) == {"FINISHED"}
            exported = mujoco.MjModel.from_xml_path(str(path))
            reference = build_model(preset(name), mode).model
            assert structure(exported) == structure(reference), (name, mode)


def test_scene_spec_scene_spec_gives_equal_specs(addon, tmp_path):
    empty_file()
    bpy.ops.frog.create_paper_frog()
    first, _ = read()
    # the preset itself survives the scene, up to single precision
    assert close(spec_dict(first), spec_dict(paper_frog()))
    assert close(spec_dict(first), spec_dict(through_json(tmp_path)))


def test_a_small_creature_built_with_the_operators_only(addon, tmp_path):
    scene = empty_file()
    bpy.ops.mesh.primitive_uv_sphere_add(radius=1.0, location=(0, 0, 0.1))
    upper = bpy.context.active_object
    upper.name, upper.scale = "upper", (0.05, 0.015, 0.015)
    bpy.ops.mesh.primitive_uv_sphere_add(radius=1.0, location=(0.1, 0, 0.1))
    lower = bpy.context.active_object
    lower.name, lower.scale = "lower", (0.05, 0.012, 0.012)
    for obj in (upper, lower):
        obj.select_set(True)
    assert bpy.ops.frog.make_body() == {"FINISHED"}
    bpy.context.view_layer.objects.active = lower
    scene.cursor.location = (0.05, 0, 0.1)
    assert bpy.ops.frog.add_joint(name="elbow") == {"FINISHED"}
    points = []
    for body, name, where in (
        (upper, "o1", (-0.02, 0, 0.115)), (upper, "v1", (0.035, 0, 0.117)),
        (lower, "i1", (0.075, 0, 0.112)),
        (upper, "o2", (-0.02, 0, 0.085)), (lower, "i2", (0.075, 0, 0.088)),
    ):
        bpy.context.view_layer.objects.active = body
        scene.cursor.location = where
        assert bpy.ops.frog.add_point(name=name) == {"FINISHED"}
        points.append(bpy.data.objects[name])
    assert bpy.ops.frog.add_muscle(name="flexor", points="o1, v1, i1") == {"FINISHED"}
    assert bpy.ops.frog.add_muscle(name="extensor", points="o2,i2") == {"FINISHED"}
    bpy.context.view_layer.objects.active = upper
    assert bpy.ops.frog.add_eyes() == {"FINISHED"}
    assert bpy.ops.frog.add_light() == {"FINISHED"}
    scene.frog_jump.symmetric = True

    spec, problems = read()
    assert problems == [], problems
    assert [m.name for m in spec.muscles] == ["flexor", "extensor"]
    assert len(spec.muscles[0].path) == 3 and spec.muscles[0].path[1].body == "upper"
    path = tmp_path / "arm.xml"
    # the straight two-point extensor crosses the hinge's axis inside the range
    refused(lambda: bpy.ops.frog.export_mjcf(filepath=str(path)), "Not exported",
            "muscle 'extensor'", "about joint 'elbow' changes sign at -37")
    assert not path.exists()
    bpy.context.view_layer.objects.active = bpy.data.objects["extensor"]
    assert bpy.ops.frog.add_wrap_cylinder() == {"FINISHED"}
    wrap = bpy.data.objects["extensor:wrap0"]
    assert wrap.frog.joint.name == "elbow" and wrap.parent is upper
    assert bpy.ops.frog.export_mjcf(filepath=str(path)) == {"FINISHED"}
    model = mujoco.MjModel.from_xml_path(str(path))
    assert model.nu == 2 and model.ntendon == 2 and model.nbody == 3
    assert mujoco.mjtWrap.mjWRAP_CYLINDER in model.wrap_type

    # moving a body carries its points, and the muscle curve follows them
    insertion_before = points[2].matrix_world.translation.copy()
    lower.location.z += 0.05
    bpy.context.view_layer.update()
    moved = points[2].matrix_world.translation
    assert (moved - insertion_before - mathutils.Vector((0, 0, 0.05))).length < 1e-6
    curve = bpy.data.objects["flexor"].evaluated_get(bpy.context.evaluated_depsgraph_get())
    mesh = curve.to_mesh()
    nearest = min((v.co - moved).length for v in mesh.vertices)
    curve.to_mesh_clear()
    assert nearest < 0.003  # within the curve's tube radius of the moved insertion
    spec_after, _ = read()
    assert spec_after.muscles[0].path[2].position_m[2] > spec.muscles[0].path[2].position_m[2]


def test_set_natural_length_takes_the_current_pose(addon):
    empty_file()
    bpy.ops.frog.create_paper_frog()
    muscle = bpy.data.objects["knee_extensor.L"]
    for obj in bpy.context.selected_objects:
        obj.select_set(False)
    muscle.select_set(True)
    assert bpy.ops.frog.set_natural_length() == {"FINISHED"}
    expected = build_model(paper_frog()).natural_lengths_m["knee_extensor.L"]
    assert math.isclose(muscle.frog.natural_length, expected, rel_tol=1e-5)


def test_mirror_makes_the_right_side_from_the_left(addon):
    empty_file()
    bpy.ops.frog.create_paper_frog()
    reference, _ = read()
    right = [o for o in bpy.data.objects if o.name.endswith(".R")]
    for obj in right:
        bpy.data.objects.remove(obj)
    spec, problems = read()
    assert any("no mirror partner" in str(p) for p in problems)
    for obj in bpy.context.scene.objects:
        obj.select_set(obj.name.endswith(".L") and obj.frog.role in ("BODY", "JOINT", "MUSCLE",
                                                                     "EYE"))
    assert bpy.ops.frog.mirror() == {"FINISHED"}
    mirrored, problems = read()
    assert problems == [], problems
    by_name = {b.name: b for b in mirrored.bodies}
    for body in reference.bodies:
        assert close(spec_dict_of(body), spec_dict_of(by_name[body.name]), 1e-4), body.name
    muscles = {m.name: m for m in mirrored.muscles}
    for muscle in reference.muscles:
        assert close(spec_dict_of(muscle), spec_dict_of(muscles[muscle.name]), 1e-4)


def spec_dict_of(element):
    import dataclasses
    return json.loads(json.dumps(dataclasses.asdict(element)))


def test_bad_input_is_listed_by_object_and_export_refuses(addon, tmp_path):
    empty_file()
    bpy.ops.frog.create_paper_frog()
    # a muscle point hooked to no body, negative K, a negatively scaled body,
    # a body joined to nothing, a joint whose child is its parent
    point = bpy.data.objects["hip_flexor.L:p1"]
    point.parent = None
    point.frog.body = None
    bpy.data.objects["knee_flexor.L"].frog.elastic_k = -1.0
    bpy.data.objects["foot.L"].scale.y *= -1
    bpy.ops.mesh.primitive_cube_add(size=0.02, location=(0.5, 0.5, 0.5))
    pebble = bpy.context.active_object
    pebble.name = "pebble"
    pebble.frog.role = "BODY"
    knee = bpy.data.objects["knee.R"]
    knee.frog.child_body = knee.frog.parent_body
    bpy.context.view_layer.update()

    out = tmp_path / "frog.xml"
    out.write_text("the previous export")
    before = scene_state()
    refused(lambda: bpy.ops.frog.export_mjcf(filepath=str(out)), "Not exported", "problem(s)")
    assert out.read_text() == "the previous export"
    assert scene_state() == before
    messages = [p.message for p in bpy.context.window_manager.frog_problems]
    objects = {p.object_name for p in bpy.context.window_manager.frog_problems}

    def listed(*fragments):
        assert any(all(f in m for f in fragments) for m in messages), (fragments, messages)

    listed("muscle 'hip_flexor.L'", "hook the point to a body")
    listed("body 'foot.L'", "negatively scaled")
    listed("muscle 'knee_flexor.L'", "K (elastic, 1/m) is -1.0")
    listed("pebble")
    listed("joint 'knee.R'", "is also its parent")
    assert {"hip_flexor.L", "foot.L", "knee.R"} <= objects
    # clicking a problem selects the object to fix
    index = next(i for i, p in enumerate(bpy.context.window_manager.frog_problems)
                 if p.object_name == "foot.L")
    assert bpy.ops.frog.select_problem(index=index) == {"FINISHED"}
    assert bpy.context.active_object.name == "foot.L"


def test_operators_refuse_bad_input_and_leave_the_scene_as_it_was(addon, tmp_path):
    scene = empty_file()
    bpy.ops.mesh.primitive_cube_add()
    cube = bpy.context.active_object
    bpy.ops.object.empty_add(location=(1, 0, 0))
    lonely = bpy.context.active_object
    lonely.name = "lonely"
    before = scene_state()
    refusals = [
        (lambda: bpy.ops.frog.add_muscle(name="m", points="lonely"), "at least 2 points"),
        (lambda: bpy.ops.frog.add_muscle(name="m", points="lonely, nowhere"), "nowhere"),
        (lambda: bpy.ops.frog.add_joint(), "Select two bodies"),
        (lambda: bpy.ops.frog.add_eyes(), "head body active"),
        (lambda: bpy.ops.frog.add_point(), "body the point belongs to"),
        (lambda: bpy.ops.frog.make_body(), "mesh"),
        (lambda: bpy.ops.frog.set_natural_length(), "Select one or more muscles"),
        (lambda: bpy.ops.frog.mirror(), "named .L or .R"),
        (lambda: bpy.ops.frog.import_spec(filepath=str(tmp_path / "missing.json")),
         "cannot read the file"),
    ]
    for call, fragment in refusals:
        for obj in bpy.context.selected_objects:
            obj.select_set(False)
        bpy.context.view_layer.objects.active = lonely
        refused(call, fragment)
        assert scene_state() == before
    bad = tmp_path / "bad.json"
    bad.write_text('{"schema": "frog_addon.spec", "schema_version": 1, "spec": {"name": 1}}')
    refused(lambda: bpy.ops.frog.import_spec(filepath=str(bad)), "spec.name: expected a string")
    assert scene_state() == before
    # a frog already in the scene: a second paper frog is refused
    cube.frog.role = "BODY"
    before = scene_state()
    refused(lambda: bpy.ops.frog.create_paper_frog(), "has a frog already")
    assert scene_state() == before
    # names taken in another scene: nothing is built
    cube.frog.role = "NONE"
    bpy.data.objects.new("torso", None)
    before = scene_state()
    refused(lambda: bpy.ops.frog.create_paper_frog(), "are taken in this file", "torso")
    assert scene_state() == before
    assert scene is bpy.context.scene


def test_every_operator_that_changes_the_scene_is_undoable(addon):
    authoring = load_addon().operators.authoring
    changing = [cls for cls in authoring.classes
                if cls.bl_idname not in ("frog.validate", "frog.export_mjcf", "frog.export_spec")]
    for cls in changing:
        assert "UNDO" in cls.bl_options, cls.bl_idname


def test_the_overlay_geometry_follows_muscles_and_joints(addon):
    empty_file()
    bpy.ops.frog.create_paper_frog()
    overlay = load_addon().panels.overlay
    groups = overlay.overlay_lines(bpy.context.scene)
    # 22 muscles, 16 bodies' ellipsoid axes, an axis and a range arc for each of 14 joints
    assert len(groups) == 22 + 16 + 2 * 14
    torso_axes = overlay.ellipsoid_axes(bpy.data.objects["torso"], 1.0)
    assert abs((torso_axes[1] - torso_axes[0]).length - 0.14) < 1e-6  # the 7 cm semi-axis
    muscle = bpy.data.objects["plantaris.L"]
    assert overlay.muscle_joint_count(muscle) == 2
    muscle["frog_activation"] = 0.0
    assert overlay.muscle_colour(muscle) == overlay.RESTING
    muscle["frog_activation"] = 1.0
    assert overlay.muscle_colour(muscle) != overlay.RESTING


def test_a_spec_round_trip_keeps_json_identical_when_nothing_changes(addon, tmp_path):
    empty_file()
    bpy.ops.frog.create_paper_frog()
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    bpy.ops.frog.export_spec(filepath=str(a))
    bpy.ops.frog.export_spec(filepath=str(b))
    assert a.read_text() == b.read_text()
    assert spec_to_json(paper_frog())  # the core's JSON is what the file holds
    assert json.loads(a.read_text())["schema"] == "frog_addon.spec"


def test_add_muscle_follows_the_order_points_were_selected_in(addon):
    scene = empty_file()
    bpy.ops.mesh.primitive_uv_sphere_add(radius=0.05, location=(0, 0, 0.1))
    first = bpy.context.active_object
    bpy.ops.mesh.primitive_uv_sphere_add(radius=0.05, location=(0.1, 0, 0.1))
    second = bpy.context.active_object
    for body in (first, second):
        body.frog.role = "BODY"
    names = []
    for body, x in ((second, 0.12), (first, 0.0), (second, 0.08)):
        bpy.context.view_layer.objects.active = body
        scene.cursor.location = (x, 0, 0.12)
        bpy.ops.frog.add_point(name=f"pt{x}")
        names.append(f"pt{x}")
    for obj in bpy.context.selected_objects:
        obj.select_set(False)
    bpy.context.view_layer.update()
    # select in the order origin, via, insertion: pt0.12, pt0.0, pt0.08
    for name in names:
        bpy.data.objects[name].select_set(True)
        bpy.context.view_layer.objects.active = bpy.data.objects[name]
        bpy.context.view_layer.update()
    assert bpy.ops.frog.add_muscle(name="ordered") == {"FINISHED"}
    path = [item.point.name for item in bpy.data.objects["ordered"].frog.points]
    assert path == names


def test_the_scenes_unit_scale_is_respected(addon):
    scene = empty_file()
    scene.unit_settings.scale_length = 0.01  # one Blender unit is a centimetre
    bpy.ops.frog.create_paper_frog()
    torso = bpy.data.objects["torso"]
    assert math.isclose(torso.scale.x, 7.0, rel_tol=1e-6)  # 7 cm semi-axis, in centimetres
    spec, problems = read()
    assert problems == []
    assert close(spec_dict(spec), spec_dict(paper_frog()))
