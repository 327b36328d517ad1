"""The scene is what is simulated: what the scene shows but the model would
not (re-parented points and bodies, sheared bodies, other objects used as
muscle points, a light riding on the frog) is an error or a warning naming
the object and the fix. bpy module or Blender binary."""

import bpy
import mathutils

from tools.checkout import load_addon


def paper_frog():
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.frog.create_paper_frog()
    return bpy.context.scene


def problems_about(name):
    addon = load_addon()
    spec, problems = addon.adapters.blender_to_core.read_spec(bpy.context.scene)
    problems += addon.frog_addon.model.validation.validate(spec)
    return [p for p in problems if p.element == name]


def validate_listed():
    bpy.ops.frog.validate()
    listed = bpy.context.window_manager.frog_problems
    return [(p.severity, p.message, p.object_name) for p in listed]


def reparent(obj, parent):
    """Ctrl+P (Object, Keep Transform): the world matrix stays, the parent changes."""
    world = obj.matrix_world.copy()
    obj.parent = parent
    obj.matrix_parent_inverse = parent.matrix_world.inverted()
    obj.matrix_world = world
    bpy.context.view_layer.update()


def test_a_point_reparented_with_ctrl_p_is_an_error_naming_both_bodies(addon):
    paper_frog()
    assert problems_about("knee_extensor.L") == []
    point = bpy.data.objects["knee_extensor.L:p2"]
    old = point.frog.body.name
    reparent(point, bpy.data.objects["foot.L"])
    (problem,) = problems_about("knee_extensor.L")
    assert problem.severity == "error"
    assert "parented to 'foot.L'" in problem.message and f"fixed in {old!r}" in problem.message
    assert "set its Body to 'foot.L'" in problem.message
    # following the parent's advice mends it
    point.frog.body = bpy.data.objects["foot.L"]
    assert [p for p in problems_about("knee_extensor.L") if "parented" in p.message] == []


def test_a_body_under_a_parent_is_refused_at_validate_not_at_bake(addon):
    paper_frog()
    shank = bpy.data.objects["shank.L"]
    reparent(shank, bpy.data.objects["thigh.L"])
    listed = validate_listed()
    assert any(severity == "error" and name == "shank.L" and "parented to 'thigh.L'" in message
               and "Alt+P" in message for severity, message, name in listed)
    try:
        bpy.ops.frog.evolve_start(name="parented")
    except RuntimeError as error:
        assert "parented to 'thigh.L'" in str(error)
    else:
        raise AssertionError("Evolve accepted a parented body")


def test_a_sheared_body_is_an_error_not_a_wrong_thickness(addon):
    paper_frog()
    shank = bpy.data.objects["shank.L"]
    holder = bpy.data.objects.new("holder", None)
    bpy.context.scene.collection.objects.link(holder)
    holder.scale = (1.0, 1.0, 3.0)
    bpy.context.view_layer.update()
    # Ctrl+P without the inverse: the parent's non-uniform scale acts on the
    # rotated shank, whose world matrix is then sheared
    shank.parent = holder
    assert abs(shank.matrix_basis.to_quaternion().angle) > 0.1
    bpy.context.view_layer.update()
    messages = [p.message for p in problems_about("shank.L") if p.severity == "error"]
    assert any("sheared" in m and "Ctrl+A" in m for m in messages)


def test_joints_eyes_and_wraps_are_not_muscle_points(addon):
    scene = paper_frog()
    joint, eye = bpy.data.objects["knee.L"], bpy.data.objects["eye.L"]
    muscle = bpy.data.objects["knee_extensor.L"]
    try:
        bpy.ops.frog.add_muscle(name="odd", points="knee_extensor.L:p1,knee.L")
    except RuntimeError as error:
        assert "knee.L (a joint)" in str(error) and "Add Point" in str(error)
    else:
        raise AssertionError("Add Muscle took a joint as a point")
    assert "odd" not in scene.objects
    # a file or script that put them there anyway: named by Validate
    for obj, role in ((joint, "joint"), (eye, "eye")):
        item = muscle.frog.points[0]
        original = item.point
        item.point = obj  # the field's poll limits the UI's picker, not a script
        assert item.point is obj
        messages = [p.message for p in problems_about("knee_extensor.L")]
        assert any(f"({obj.name}) is a {role}, not a muscle point" in m for m in messages)
        item.point = original
    assert problems_about("knee_extensor.L") == []


def test_a_light_on_the_head_and_eyes_on_two_bodies_are_warnings(addon):
    paper_frog()
    light = next(o for o in bpy.data.objects if o.frog.role == "LIGHT")
    head = bpy.data.objects["head"]
    reparent(light, head)
    (riding,) = problems_about(light.name)
    assert riding.severity == "warning" and "parented to body 'head'" in riding.message
    light.parent = None
    light.matrix_world = mathutils.Matrix.Translation(head.matrix_world.translation)
    bpy.context.view_layer.update()
    found = [p for p in problems_about(light.name) + problems_about("") if p.kind == "light"]
    assert any(p.severity == "warning" and "inside body 'head'" in p.message for p in found)
    paper_frog()
    eye = bpy.data.objects["eye.R"]
    eye.frog.body = bpy.data.objects["torso"]
    reparent(eye, bpy.data.objects["torso"])
    (off,) = problems_about("eye.R")
    assert off.severity == "warning" and "not on the head" in off.message
    assert any("the eyes are on 2 bodies" in message for _, message, _ in validate_listed())


def test_make_body_colours_the_body_as_the_stage_renders_it(addon):
    bpy.ops.wm.read_homefile(use_empty=True)
    mesh = bpy.data.meshes.new("blob")
    obj = bpy.data.objects.new("blob", mesh)
    bpy.context.scene.collection.objects.link(obj)
    obj.select_set(True)
    bpy.context.view_layer.objects.active = obj
    assert bpy.ops.frog.make_body() == {"FINISHED"}
    colour = tuple(round(c, 3) for c in obj.color)
    assert colour == tuple(round(c, 3) for c in addon.adapters.core_to_blender.BODY_COLOUR)
