"""Import MJCF in a real Blender scene (frog.import_mjcf): gymnasium's models
from the installed package become editable frog objects that read back into
a model MuJoCo compiles with the file's masses and hinges; the add-on's own
export comes back as the model it was; bad input leaves the scene as it was."""

import importlib
import importlib.util
import math
from pathlib import Path

import bpy
import mujoco
from test_authoring import close, empty_file, read, refused, scene_state

from tools.checkout import load_addon

CORE = f"{load_addon().__name__}.frog_addon"
mjcf = importlib.import_module(f"{CORE}.sim.mjcf")
muscle_law_module = importlib.import_module(f"{CORE}.model.muscle")
spec_module = importlib.import_module(f"{CORE}.model.spec")
paper_frog = importlib.import_module(f"{CORE}.model.presets").paper_frog
import_mjcf = importlib.import_module(f"{CORE}.sim.mjcf_import").import_mjcf

FOREIGN = ("hopper", "walker2d", "half_cheetah", "ant", "swimmer")


def gymnasium_assets() -> Path:
    found = importlib.util.find_spec("gymnasium")
    assert found is not None, (
        "gymnasium is not installed: it is in requirements/*.txt; run tools/setup_venvs.sh")
    return Path(found.origin).parent / "envs" / "mujoco" / "assets"


def test_five_foreign_models_import_and_export_with_their_masses_and_hinges(addon):
    for name in FOREIGN:
        empty_file()
        path = gymnasium_assets() / f"{name}.xml"
        assert bpy.ops.frog.import_mjcf(filepath=str(path)) == {"FINISHED"}, name
        spec, problems = read()
        assert [p for p in problems if p.severity == "error"] == [], (name, problems)
        model = mjcf.build_model(spec).model
        original = mujoco.MjModel.from_xml_path(str(path))
        names = {original.body(i).name or f"body{i}": i for i in range(1, original.nbody)}
        for body in spec.bodies:
            assert math.isclose(model.body(body.name).mass[0],
                                original.body_mass[names[body.name]], rel_tol=1e-6), body.name
        hinges = [original.joint(i).name for i in range(original.njnt)
                  if original.jnt_type[i] == mujoco.mjtJoint.mjJNT_HINGE
                  and original.jnt_bodyid[i] != names[spec.bodies[0].name]]
        renamed = import_mjcf(path)[1].renamed  # half_cheetah's joints are named as bodies
        assert sorted(renamed.get(j.name, j.name) for j in spec.joints) == sorted(hinges), name
        for joint in spec.joints:
            low, high = original.joint(renamed.get(joint.name, joint.name)).range
            assert math.isclose(model.joint(joint.name).range[0], low, abs_tol=1e-6)
            assert math.isclose(model.joint(joint.name).range[1], high, abs_tol=1e-6)
    # the file's light and camera come with it
    empty_file()
    assert bpy.ops.frog.import_mjcf(filepath=str(gymnasium_assets() / "hopper.xml")) \
        == {"FINISHED"}
    assert "mjcf:track" in bpy.data.objects and bpy.data.objects["mjcf:track"].type == "CAMERA"
    assert any(o.type == "LIGHT" and o.name.startswith("mjcf:") for o in bpy.data.objects)


def test_the_addons_own_export_comes_back_as_its_model(addon, tmp_path):
    spec = paper_frog()
    path = mjcf.write_mjcf(mjcf.build_model(spec), tmp_path / "paper.xml")
    empty_file()
    assert bpy.ops.frog.import_mjcf(filepath=str(path), strict=True) == {"FINISHED"}
    again, problems = read()
    assert problems == []
    # the geometry, joints and eyes as they were (to Blender's single precision),
    # in the file's body order; K, B and U as the same affine law
    first = spec_module.spec_to_dict(spec)["spec"]
    second = spec_module.spec_to_dict(again)["spec"]
    for key in ("bodies", "joints", "eyes"):
        by_name = ({item["name"]: item for item in first[key]},
                   {item["name"]: item for item in second[key]})
        assert close(*by_name), key
    for key in ("light", "head_body", "control_mode", "environment"):
        assert close(first[key], second[key]), key
    muscles = {m.name: m for m in again.muscles}
    for muscle in spec.muscles:
        law = muscle_law_module.muscle_law(spec, muscle.name, 0.1)
        back = muscle_law_module.muscle_law(again, muscle.name, 0.1)
        gains = [list(muscle_law_module.affine_gain(x)) for x in (law, back)]
        assert close(*gains, 1e-4)
        assert close([list(p.position_m) for p in muscle.path],
                     [list(p.position_m) for p in muscles[muscle.name].path])


def test_bad_input_is_refused_and_changes_nothing(addon, tmp_path):
    empty_file()
    bpy.ops.mesh.primitive_cube_add()
    before = scene_state()
    not_mjcf = tmp_path / "robot.xml"
    not_mjcf.write_text("<robot name='r'/>")
    broken = tmp_path / "broken.xml"
    broken.write_text("<mujoco><worldbody><geom type='bogus'/></worldbody></mujoco>")
    for path, fragment in ((tmp_path / "none.xml", "no such file"),
                           (not_mjcf, "not MJCF"), (broken, "MuJoCo cannot load it"),
                           (gymnasium_assets() / "humanoid.xml", "--strict")):
        refused(lambda p=path: bpy.ops.frog.import_mjcf(filepath=str(p), strict=True), fragment)
        assert scene_state() == before


def test_the_import_is_in_the_file_import_menu(addon):
    menu = load_addon().operators.mjcf_import.menu_import
    assert menu in bpy.types.TOPBAR_MT_file_import._dyn_ui_initialize()
