"""The installed extension in the Blender program, with Blender's own Python:
register, author, validate, export, evolve, bake, render, save, reopen, F12,
Load Example Run and Quick Check, each through its operator."""

import json
import sys
from pathlib import Path

import bpy
from blender_harness import tiny_frog  # tests/blender's: the runner puts it on sys.path


def key_counts(obj):
    """Keyframes per F-curve of obj's action, on either kind of action: the
    plain one before Blender 4.4, the slotted, layered one from 4.4."""
    action = obj.animation_data.action
    if not hasattr(action, "slots"):
        return [len(curve.keyframe_points) for curve in action.fcurves]
    bag = action.layers[0].strips[0].channelbag(obj.animation_data.action_slot)
    return [len(curve.keyframe_points) for curve in bag.fcurves]


def test_the_add_on_is_the_installed_extension_with_its_bundled_wheels(installed):
    assert installed.__name__ == "bl_ext.user_default.frog_jump"
    extensions = Path(bpy.utils.user_resource("EXTENSIONS")).resolve()
    assert Path(installed.__file__).resolve().is_relative_to(extensions), installed.__file__
    assert not Path(installed.__file__).resolve().is_relative_to(Path.cwd().resolve())
    import cma
    import mujoco
    import numpy

    for module in (mujoco, cma):  # unpacked from the zip's wheels at install
        assert Path(module.__file__).resolve().is_relative_to(extensions), module.__file__
    assert not Path(numpy.__file__).resolve().is_relative_to(extensions)  # Blender's own
    assert bpy.app.binary_path and sys.version_info[:2] == (3, 13)
    for operator in ("create_paper_frog", "validate", "export_mjcf", "evolve_start",
                     "evolve_cancel", "bake", "render_animation", "load_example_run",
                     "quick_check", "check_engine"):
        assert hasattr(bpy.ops.frog, operator), operator
    assert bpy.ops.frog.check_engine() == {"FINISHED"}


def test_authoring_validation_and_export(installed, tmp_path):
    import mujoco

    bpy.ops.wm.read_homefile(use_empty=True)
    assert bpy.ops.frog.create_paper_frog() == {"FINISHED"}
    scene = bpy.context.scene
    assert {"torso", "shank.L", "hip.L", "hip_extensor.L"} <= set(scene.objects.keys())
    assert bpy.ops.frog.validate() == {"FINISHED"}
    path = tmp_path / "frog.xml"
    assert bpy.ops.frog.export_mjcf(filepath=str(path)) == {"FINISHED"}
    model = mujoco.MjModel.from_xml_path(str(path))
    assert model.njnt >= 14 and model.nu > 0
    # a deleted via point is listed against its muscle, and export is refused
    exported = path.read_text()
    via = scene.objects["knee_extensor.L:p1"]
    for other in bpy.context.selected_objects:
        other.select_set(False)
    via.select_set(True)
    bpy.context.view_layer.objects.active = via
    assert bpy.ops.object.delete() == {"FINISHED"}
    assert bpy.ops.frog.validate() == {"FINISHED"}
    problems = [(p.severity, p.object_name) for p in bpy.context.window_manager.frog_problems]
    assert ("error", "knee_extensor.L") in problems, problems
    try:
        bpy.ops.frog.export_mjcf(filepath=str(path))
    except RuntimeError as error:  # bpy raises an operator's ERROR report
        assert "Not exported" in str(error), error
    else:
        raise AssertionError("a muscle with a deleted point was exported")
    assert path.read_text() == exported


def test_evolve_bake_render_save_reopen_and_f12(installed, submodule, tmp_path):
    scene = tiny_frog(tmp_path)
    assert bpy.ops.frog.evolve_start(name="tiny", wait=True) == {"FINISHED"}
    folder = tmp_path / "frog_frog_runs" / "tiny"
    history = json.loads((folder / "checkpoint.json").read_text())["history"]
    assert len(history) == 2
    assert bpy.ops.frog.bake() == {"FINISHED"}
    torso = scene.objects["torso"]
    counts = key_counts(torso)
    assert len(counts) == 7 and set(counts) == {31}, counts
    frames = tmp_path / "frames"
    assert bpy.ops.frog.render_animation(
        filepath=str(frames), output="PNG", resolution_x=64, resolution_y=36, frame_step=10
    ) == {"FINISHED"}
    assert sorted(p.name for p in frames.iterdir()) == [
        f"frame_{f:04d}.png" for f in range(scene.frame_start, scene.frame_end + 1, 10)]
    moved = [torso.matrix_world.translation.copy()]
    scene.frame_set(scene.frame_end)
    moved.append(torso.matrix_world.translation.copy())
    saved = tmp_path / "saved.blend"
    assert bpy.ops.wm.save_as_mainfile(filepath=str(saved)) == {"FINISHED"}
    bpy.ops.wm.read_homefile(use_empty=True)
    assert bpy.ops.wm.open_mainfile(filepath=str(saved)) == {"FINISHED"}
    scene = bpy.context.scene
    torso = scene.objects["torso"]
    assert set(key_counts(torso)) == {31}
    scene.frame_set(scene.frame_end)
    assert (torso.matrix_world.translation - moved[1]).length < 1e-6
    # F12 on the reopened file: the stage Render Jump left renders as it is
    assert scene.camera is not None
    scene.render.resolution_x, scene.render.resolution_y = 96, 54
    scene.render.filepath = str(tmp_path / "f12.png")
    assert bpy.ops.render.render(write_still=True) == {"FINISHED"}
    image = bpy.data.images.load(scene.render.filepath)
    pixels = list(image.pixels)
    assert image.size[:] == (96, 54)
    assert max(pixels) - min(pixels) > 0.2  # a picture, not a flat colour
    # the run folder is found again from the reopened file: Quick Check uses it
    assert bpy.ops.frog.quick_check() == {"FINISHED"}
    wm = bpy.context.window_manager
    assert wm.frog_quick_check_generation == 2
    assert abs(wm.frog_quick_check_new - wm.frog_quick_check_old) < 1e-9  # same model


def test_cancel_leaves_a_resumable_run(installed, submodule, tmp_path):
    tiny_frog(tmp_path, generations=100_000)
    sessions = submodule("operators.session").SESSIONS
    assert bpy.ops.frog.evolve_start(name="long", wait=False) == {"FINISHED"}
    try:
        while sessions.active.run.optimizer.generation < 1:
            sessions.active.pump()
        assert bpy.ops.frog.evolve_cancel() == {"FINISHED"}
    finally:
        sessions.stop()
    progress = bpy.context.window_manager.frog_progress
    assert progress.state == "cancelled" and progress.resumable
    bpy.context.scene.frog_jump.evolution.generations = 2
    assert bpy.ops.frog.evolve_start(resume=True) == {"FINISHED"}
    history = json.loads((tmp_path / "frog_frog_runs" / "long" / "checkpoint.json")
                         .read_text())["history"]
    assert len(history) == 2


def test_every_shipped_example_loads_and_bakes(installed, submodule):
    examples = submodule("operators.examples")
    shipped = [folder.name for folder in examples.shipped_examples()]
    assert shipped, "the installed extension ships no example runs"
    for name in shipped:
        bpy.ops.wm.read_homefile(use_empty=True)
        assert bpy.ops.frog.load_example_run(example=name) == {"FINISHED"}, name
        scene = bpy.data.scenes[f"Example {name}"]
        torso = next(o for o in scene.objects if o.name.endswith("torso"))
        assert set(key_counts(torso)) != set(), name
        start = torso.matrix_world.translation.copy()
        scene.frame_set(scene.frame_end)
        assert (torso.matrix_world.translation - start).length > 0.01, name  # it jumped
