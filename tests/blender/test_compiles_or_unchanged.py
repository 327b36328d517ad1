"""Every operator either leaves a model MuJoCo compiles or changes nothing,
and a model MuJoCo refuses is a validation problem naming the object, never
a traceback: a second wrap on a joint, made by Add Wrap Cylinder or by hand."""

import importlib

import bpy
from test_authoring import CORE, empty_file, refused

mjcf = importlib.import_module(f"{CORE}.sim.mjcf")
presets = importlib.import_module(f"{CORE}.model.presets")


def problems_listed():
    return [(p.severity, p.message, p.object_name)
            for p in bpy.context.window_manager.frog_problems]


def make_active(name):
    obj = bpy.data.objects[name]
    bpy.context.view_layer.objects.active = obj
    return obj


def scene_state():
    return sorted((o.name, tuple(round(x, 9) for x in o.matrix_world.translation),
                   len(o.frog.wraps)) for o in bpy.context.scene.objects)


def no_traceback(message):
    assert "Traceback" not in message and "MJCFBuildError" not in message, message


def test_a_second_wrap_cylinder_on_the_same_joint_is_refused_and_changes_nothing(addon):
    empty_file()
    bpy.ops.frog.create_paper_frog()
    muscle = make_active("knee_extensor.L")
    assert bpy.ops.frog.add_wrap_cylinder() == {"FINISHED"}
    before = scene_state()
    message = refused(lambda: bpy.ops.frog.add_wrap_cylinder(), "knee_extensor.L has a wrap on"
                      " knee.L already (knee_extensor.L:wrap0)")
    no_traceback(message)
    assert scene_state() == before and len(muscle.frog.wraps) == 1
    assert "knee_extensor.L:wrap1" not in bpy.data.objects
    # the model still compiles: validation and export go on
    assert bpy.ops.frog.validate() == {"FINISHED"}
    assert not [p for p in problems_listed() if p[0] == "error" and "wrap" in p[1]]


def duplicate_wrap_by_hand():
    """A second wrap on the muscle's joint, as a person could make one
    (Shift+D on the wrap, then listed in the muscle's wraps)."""
    muscle = make_active("knee_extensor.L")
    assert bpy.ops.frog.add_wrap_cylinder() == {"FINISHED"}
    first = bpy.data.objects["knee_extensor.L:wrap0"]
    second = first.copy()
    second.name = "knee_extensor.L:wrap1"
    bpy.context.scene.collection.objects.link(second)
    muscle.frog.wraps.add().wrap = second
    bpy.context.view_layer.update()
    return muscle


def test_a_model_mujoco_refuses_is_a_validation_problem_in_every_operator(addon, tmp_path):
    empty_file()
    bpy.ops.frog.create_paper_frog()
    duplicate_wrap_by_hand()
    assert bpy.ops.frog.validate() == {"FINISHED"}
    listed = [p for p in problems_listed() if p[2] == "knee_extensor.L" and p[0] == "error"]
    assert listed and "2 wraps around joint 'knee.L'" in listed[0][1], problems_listed()
    out = tmp_path / "frog.xml"
    no_traceback(refused(lambda: bpy.ops.frog.export_mjcf(filepath=str(out)), "Not exported",
                         "knee_extensor.L"))
    assert not out.exists()
    assert bpy.ops.frog.export_spec(filepath=str(tmp_path / "frog.json")) == {"FINISHED"}
    no_traceback(refused(lambda: bpy.ops.frog.evolve_start(name="x"), "Fix the model first",
                         "knee_extensor.L"))
    make_active("hip_flexor.L")
    before = scene_state()
    no_traceback(refused(lambda: bpy.ops.frog.add_wrap_cylinder(), "knee_extensor.L"))
    assert scene_state() == before
    live = addon.panels.analysis.LIVE
    make_active("knee.L")
    live.refresh(bpy.context)
    assert live.curves == [] and "Fix the model first" in live.message
    assert "knee_extensor.L" in live.message


def test_mujocos_refusal_becomes_a_problem_naming_the_muscle(addon):
    # validation stops a second wrap on a joint; handed to MuJoCo all the same
    # (the wrap's geom written twice into the tendon), MuJoCo refuses it
    spec = presets.paper_frog()
    muscle = spec.muscle("knee_extensor.L")
    muscle.wraps.append(
        importlib.import_module(f"{CORE}.sim.analysis").suggested_wrap(spec, muscle.name))
    xml = mjcf.build_model(spec, "muscle").xml
    geom = next(line for line in xml.splitlines() if "<geom geom=" in line)
    try:
        mjcf._compile(xml.replace(geom, geom + "\n" + geom))
    except mjcf.MJCFBuildError as error:
        problem = addon.operators.problems.compile_problem(spec, error)
    else:
        raise AssertionError("MuJoCo compiled a tendon with two wraps in one segment")
    assert (problem.kind, problem.element, problem.severity) == (
        "muscle", "knee_extensor.L", "error")
    assert "not bracketed by sites" in problem.message and "MuJoCo cannot compile" in str(problem)
