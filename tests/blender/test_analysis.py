"""What Validate and Export know beyond the structure: deleted elements, a
hinge far from its bodies, moment-arm flips. bpy module or Blender binary."""

import dataclasses
import importlib
import math

import bpy
import mathutils
import numpy as np
from test_authoring import CORE, empty_file, paper_frog, refused

analyse = importlib.import_module(f"{CORE}.sim.analysis").analyse


def problems_listed():
    return [(p.severity, p.message, p.object_name)
            for p in bpy.context.window_manager.frog_problems]


def delete_with_x(obj):
    """What X in the viewport does: bpy.ops.object.delete on the selection."""
    for other in bpy.context.selected_objects:
        other.select_set(False)
    obj.select_set(True)
    bpy.context.view_layer.objects.active = obj
    assert bpy.ops.object.delete() == {"FINISHED"}


def test_a_via_point_deleted_with_x_fails_validation_and_export(addon, tmp_path):
    empty_file()
    bpy.ops.frog.create_paper_frog()
    out = tmp_path / "frog.xml"
    assert bpy.ops.frog.export_mjcf(filepath=str(out)) == {"FINISHED"}
    exported = out.read_text()
    via = bpy.data.objects["knee_extensor.L:p1"]
    delete_with_x(via)
    # X unlinks it; the muscle's pointer keeps it in bpy.data (the ghost)
    assert "knee_extensor.L:p1" in bpy.data.objects
    assert not bpy.data.objects["knee_extensor.L:p1"].users_scene
    assert bpy.ops.frog.validate() == {"FINISHED"}
    (ghost,) = [p for p in problems_listed() if "was deleted" in p[1]]
    assert ghost[0] == "error" and ghost[2] == "knee_extensor.L"
    assert "muscle 'knee_extensor.L': point 2 (knee_extensor.L:p1) was deleted" in ghost[1]
    refused(lambda: bpy.ops.frog.export_mjcf(filepath=str(out)), "Not exported",
            "point 2 (knee_extensor.L:p1) was deleted")
    assert out.read_text() == exported
    # it survives saving and opening the file, and so does the refusal
    blend = tmp_path / "ghost.blend"
    bpy.context.view_layer.objects.active = bpy.data.objects["knee.L"]
    addon.panels.analysis.LIVE.refresh(bpy.context)
    assert addon.panels.analysis.LIVE.target == "knee.L"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    bpy.ops.wm.open_mainfile(filepath=str(blend))
    # the panel forgets the curves of the file it showed
    assert addon.panels.analysis.LIVE.target == "" and addon.panels.analysis.LIVE.curves == []
    assert bpy.ops.frog.validate() == {"FINISHED"}
    assert any("knee_extensor.L:p1) was deleted" in p[1] for p in problems_listed())
    refused(lambda: bpy.ops.frog.export_mjcf(filepath=str(out)), "Not exported")
    assert out.read_text() == exported


def test_a_wrap_deleted_with_x_is_noticed(addon, tmp_path):
    empty_file()
    bpy.ops.frog.create_paper_frog()
    bpy.context.view_layer.objects.active = bpy.data.objects["hip_flexor.L"]
    assert bpy.ops.frog.add_wrap_cylinder(joint="hip.L") == {"FINISHED"}
    delete_with_x(bpy.data.objects["hip_flexor.L:wrap0"])
    bpy.ops.frog.validate()
    assert any(p[2] == "hip_flexor.L" and "wrapping cylinder 1 was deleted" in p[1]
               for p in problems_listed())


def test_a_hinge_far_from_its_bodies_is_a_warning_and_export_goes_on(addon, tmp_path):
    empty_file()
    bpy.ops.frog.create_paper_frog()
    knee = bpy.data.objects["knee.L"]
    # along its own axis (world y): the same motion, 30 cm from both bodies
    knee.location.y += 0.3
    bpy.context.view_layer.update()
    assert bpy.ops.frog.validate() == {"FINISHED"}
    far = [p for p in problems_listed() if "farther from both its bodies" in p[1]]
    assert [(p[0], p[2]) for p in far] == [("warning", "knee.L")]
    assert "joint 'knee.L'" in far[0][1] and "'thigh.L'" in far[0][1]
    out = tmp_path / "frog.xml"
    assert bpy.ops.frog.export_mjcf(filepath=str(out)) == {"FINISHED"}
    assert out.exists()


def test_the_panel_follows_a_dragged_insertion_as_the_core_computes(addon):
    scene = empty_file()
    bpy.ops.frog.create_paper_frog()
    live = addon.panels.analysis
    point = bpy.data.objects["knee_extensor.L:p2"]  # the insertion, on the shank's lever
    bpy.context.view_layer.objects.active = point
    live.LIVE.refresh(bpy.context)
    (before,) = live.panel_rows(live.LIVE)
    assert before["joint"] == "knee.L" and abs(before["angle_deg"]) < 1e-6

    def core_row(spec):
        # at the panel's angle: 0 up to the rounding of Blender's matrices
        curves = analyse(spec, ["knee.L"]).joint("knee.L")
        now = curves.at(live.LIVE.angles_rad["knee.L"])
        index = curves.muscles.index("knee_extensor.L")
        return curves, 1000 * now["moment_arms_m"][index], now["pulls_n"][index]

    def panel_muscle(row):
        return next(m for m in row["muscles"] if m["muscle"] == "knee_extensor.L")

    spec, _ = addon.adapters.blender_to_core.read_spec(scene)
    curves, arm_mm, pull = core_row(spec)
    assert [m["muscle"] for m in before["muscles"]] == list(curves.muscles)
    assert np.isclose(panel_muscle(before)["moment_arm_mm"], arm_mm, rtol=1e-12)
    assert np.isclose(panel_muscle(before)["pull_n"], pull, rtol=1e-12)
    assert np.isclose(before["extending_nm"], np.interp(
        live.LIVE.angles_rad["knee.L"], curves.angles_rad, curves.extending_torque_nm),
        rtol=1e-12)

    # drag it 5 mm further from the knee, in three steps: three depsgraph
    # updates, one recompute when the debounce timer comes
    knee_anchor = bpy.data.objects["knee.L"].matrix_world.translation
    lever = (point.matrix_world.translation - knee_anchor).normalized() * 0.005
    recomputes = live.LIVE.recomputes
    for _ in range(3):
        point.location += lever / 3
        bpy.context.view_layer.update()
        assert live.LIVE.requested
    assert live.LIVE.recomputes == recomputes
    live.LIVE.flush(bpy.context)
    assert live.LIVE.recomputes == recomputes + 1 and not live.LIVE.requested
    (after,) = live.panel_rows(live.LIVE)
    assert abs(panel_muscle(after)["moment_arm_mm"]) > abs(panel_muscle(before)["moment_arm_mm"])
    # the same move made in the core gives the same numbers (single precision)
    moved = paper_frog()
    muscle = moved.muscle("knee_extensor.L")
    further = np.add(muscle.path[2].position_m, tuple(lever))
    muscle.path[2] = dataclasses.replace(muscle.path[2], position_m=tuple(further))
    _, arm_mm, pull = core_row(moved)
    assert np.isclose(panel_muscle(after)["moment_arm_mm"], arm_mm, rtol=1e-4)
    assert np.isclose(panel_muscle(after)["pull_n"], pull, rtol=1e-4)


def test_the_chart_and_the_overlay_show_the_moment_arms_sign(addon):
    empty_file()
    bpy.ops.frog.create_paper_frog()
    live = addon.panels.analysis
    bpy.context.view_layer.objects.active = bpy.data.objects["knee.L"]
    live.LIVE.refresh(bpy.context)
    (curves,) = live.LIVE.curves
    box = (10, 20, 200, 100)
    lines = live.chart_lines(curves, 0.0, box)
    points = np.array([p for _, segments in lines for p in segments])
    assert points[:, 0].min() >= 10 - 4 and points[:, 0].max() <= 210 + 4
    assert points[:, 1].min() >= 20 and points[:, 1].max() <= 120
    colours = {colour for colour, _ in lines}
    assert {live.EXTENSOR, live.FLEXOR, live.CURRENT} <= colours
    assert live.NEAR_ZERO not in colours  # the paper frog never flips
    overlay = addon.panels.overlay
    assert overlay.muscle_colour(bpy.data.objects["knee_extensor.L"]) == live.EXTENSOR
    assert overlay.muscle_colour(bpy.data.objects["knee_flexor.L"]) == live.FLEXOR
    # a muscle the panel does not show keeps its agonist colour
    assert overlay.muscle_colour(bpy.data.objects["hip_extensor.L"]) == overlay.AGONIST


def test_a_flip_changes_colour_along_the_muscles_curve(addon):
    empty_file()
    bpy.ops.frog.create_paper_frog()
    # the knee extensor's via point turned 1.2 rad about the knee's axis: the
    # muscle then crosses the axis inside the knee's range
    point = bpy.data.objects["knee_extensor.L:p1"]
    knee = bpy.data.objects["knee.L"]
    anchor = knee.matrix_world.translation.copy()
    axis = addon.adapters.blender_to_core.joint_axis_world(knee)
    turn = mathutils.Quaternion(axis, 1.2)
    point.location = anchor + turn @ (point.matrix_world.translation - anchor)
    bpy.context.view_layer.update()
    live = addon.panels.analysis
    bpy.context.view_layer.objects.active = bpy.data.objects["knee_extensor.L"]
    live.LIVE.refresh(bpy.context)
    (curves,) = live.LIVE.curves
    row = next(r for r in live.panel_rows(live.LIVE)).get("muscles")
    extensor = next(m for m in row if m["muscle"] == "knee_extensor.L")
    lines = live.chart_lines(curves, 0.0, (0, 0, 100, 100))
    index = curves.muscles.index("knee_extensor.L")
    per_segment = len(curves.angles_rad) - 1
    arm_lines = [c for c, s in lines if len(s) == 2][1:]  # after the zero line
    mine = arm_lines[index * per_segment:(index + 1) * per_segment]
    assert extensor["flips"] == (len(set(mine)) > 1)
    assert extensor["flips"]
    bpy.ops.frog.validate()
    assert any("knee_extensor.L" in p.message and "'knee.L' changes sign" in p.message
               for p in bpy.context.window_manager.frog_problems)
    # the viewport shows the muscle in its colour at the current angle
    colour = addon.panels.overlay.muscle_colour(bpy.data.objects["knee_extensor.L"])
    assert colour == live.arm_colour(curves, extensor["moment_arm_mm"] / 1000)


def test_the_panel_marks_the_joints_angle_now(addon):
    empty_file()
    bpy.ops.frog.create_paper_frog()
    shank, knee = bpy.data.objects["shank.L"], bpy.data.objects["knee.L"]
    for body in (bpy.data.objects["thigh.L"], shank):
        # as a bake does before it moves anything: the modelled pose is kept
        body["frog_rest_matrix"] = [x for row in body.matrix_world for x in row]
    anchor = knee.matrix_world.translation.copy()
    axis = addon.adapters.blender_to_core.joint_axis_world(knee)
    turn = (mathutils.Matrix.Translation(anchor) @ mathutils.Matrix.Rotation(-0.3, 4, axis)
            @ mathutils.Matrix.Translation(-anchor))
    shank.matrix_world = turn @ shank.matrix_world
    bpy.context.view_layer.update()
    assert math.isclose(addon.adapters.blender_to_core.joint_angle_now(knee), -0.3,
                        abs_tol=1e-5)
    live = addon.panels.analysis
    bpy.context.view_layer.objects.active = knee
    live.LIVE.refresh(bpy.context)
    (row,) = live.panel_rows(live.LIVE)
    assert math.isclose(row["angle_deg"], math.degrees(-0.3), abs_tol=1e-3)
    (curves,) = live.LIVE.curves
    index = curves.muscles.index("knee_flexor.L")
    arm = np.interp(-0.3, curves.angles_rad, curves.moment_arms_m[index])
    flexor = next(m for m in row["muscles"] if m["muscle"] == "knee_flexor.L")
    assert math.isclose(flexor["moment_arm_mm"], 1000 * arm, rel_tol=1e-4)


def test_the_panel_says_what_to_fix_when_the_model_is_broken(addon):
    empty_file()
    bpy.ops.frog.create_paper_frog()
    live = addon.panels.analysis
    delete_with_x(bpy.data.objects["knee_extensor.L:p1"])
    bpy.context.view_layer.objects.active = bpy.data.objects["knee_extensor.L"]
    live.LIVE.refresh(bpy.context)
    assert live.LIVE.curves == []
    assert "Fix the model first" in live.LIVE.message and "was deleted" in live.LIVE.message
    bpy.context.view_layer.objects.active = bpy.data.objects["thigh.L"]
    live.LIVE.refresh(bpy.context)
    assert live.LIVE.message == "Make a joint, muscle, point or wrap active"


def test_quick_check_replays_the_runs_best_on_the_edited_model(addon, tmp_path):
    run_module = importlib.import_module(f"{CORE}.evolve.run")
    scene = empty_file()
    bpy.ops.frog.create_paper_frog()
    refused(bpy.ops.frog.quick_check, "No run to check against")
    spec, _ = addon.adapters.blender_to_core.read_spec(scene)
    spec.environment.episode_steps = 30
    settings = run_module.RunSettings(generations=1, subpop_size=4, trials_per_neuron=1,
                                      n_hidden=4)
    run = run_module.EvolutionRun.create(tmp_path / "run", spec, settings, nthread=1)
    run.run()
    scene.frog_jump.evolution.run_folder = str(tmp_path / "run")
    wm = bpy.context.window_manager

    assert bpy.ops.frog.quick_check() == {"FINISHED"}
    # nothing edited: the very jump the run evolved
    assert wm.frog_quick_check_generation == 1
    assert wm.frog_quick_check_old == wm.frog_quick_check_new
    assert math.isclose(wm.frog_quick_check_old, run.best_fitness, rel_tol=1e-6)
    old_path = bpy.data.objects["frog_quick_check:old"]
    new_path = bpy.data.objects["frog_quick_check:new"]
    assert len(old_path.data.splines[0].points) == 31

    def path_points(obj):
        return [tuple(p.co) for p in obj.data.splines[0].points]

    assert path_points(old_path) == path_points(new_path)
    point = bpy.data.objects["knee_extensor.L:p2"]
    knee_anchor = bpy.data.objects["knee.L"].matrix_world.translation
    lever = (point.matrix_world.translation - knee_anchor).normalized() * 0.005
    for side in ("L", "R"):
        bpy.data.objects[f"knee_extensor.{side}:p2"].location += lever * mathutils.Vector(
            (1, 1 if side == "L" else -1, 1))
    bpy.context.view_layer.update()
    assert bpy.ops.frog.quick_check() == {"FINISHED"}
    assert math.isclose(wm.frog_quick_check_old, run.best_fitness, rel_tol=1e-6)
    assert wm.frog_quick_check_new != wm.frog_quick_check_old
    assert path_points(bpy.data.objects["frog_quick_check:new"]) != path_points(
        bpy.data.objects["frog_quick_check:old"])


def test_wraps_are_mirrored_and_survive_a_json_round_trip(addon, tmp_path):
    from test_authoring import close, read, spec_dict, through_json

    empty_file()
    bpy.ops.frog.create_paper_frog()
    bpy.context.view_layer.objects.active = bpy.data.objects["hip_flexor.L"]
    assert bpy.ops.frog.add_wrap_cylinder(joint="hip.L") == {"FINISHED"}
    for _ in range(2):  # mirroring again replaces the partner's wrap, adds none
        for obj in bpy.context.selected_objects:
            obj.select_set(False)
        bpy.data.objects["hip_flexor.L"].select_set(True)
        assert bpy.ops.frog.mirror() == {"FINISHED"}
    assert [o.name for o in bpy.data.objects if ":wrap" in o.name] == [
        "hip_flexor.L:wrap0", "hip_flexor.R:wrap0"]
    spec, problems = read()
    assert problems == []
    left, right = spec.muscle("hip_flexor.L").wraps, spec.muscle("hip_flexor.R").wraps
    assert [w.joint for w in left + right] == ["hip.L", "hip.R"]
    x, y, z = left[0].side_point_m
    assert close(list(right[0].side_point_m), [x, -y, z], 1e-4)
    assert close(spec_dict(through_json(tmp_path)), spec_dict(spec))
