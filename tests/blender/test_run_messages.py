"""What the panel and the operators say about a run: no "best 0.00 m" for a run
whose every simulation diverged, previews that follow a renamed scene, and
refusals in Blender's words (bpy module or Blender binary)."""

import blender_harness
import bpy

from tools.checkout import load_addon


def tiny_frog(tmp_path, generations=2, preview_every=0):
    """A smaller budget still: these runs need only to end."""
    return blender_harness.tiny_frog(
        tmp_path, generations, episode_steps=20, trials_per_neuron=1, hidden_units=2, threads=1,
        preview_every=preview_every)


def refusal(call):
    try:
        call()
    except RuntimeError as error:
        return str(error)
    raise AssertionError("not refused")


def test_a_run_whose_every_simulation_diverged_shows_no_best(addon, tmp_path):
    scene = tiny_frog(tmp_path)
    plausibility = load_addon().frog_addon.model.plausibility
    spec, _ = load_addon().adapters.blender_to_core.read_spec(scene)
    weight = plausibility.creature_weight_n(spec)
    # 50 body weights each: no validation error, yet every probe episode diverged
    for obj in scene.objects:
        if obj.frog.role == "MUSCLE":
            obj.frog.max_force = 50 * weight
    assert bpy.ops.frog.evolve_start(name="strong") == {"FINISHED"}
    progress = bpy.context.window_manager.frog_progress
    assert progress.state == "finished" and not progress.has_best
    line = addon.panels.evolution.progress_line(progress)
    assert "no best, every simulation diverged" in line and "0.00" not in line
    assert "the model is unstable" in progress.message
    log = addon.operators.session.best_text(float("inf"), 0)
    assert log == "no best yet"


def test_previews_follow_a_renamed_scene(addon, tmp_path):
    scene = tiny_frog(tmp_path, generations=2, preview_every=1)
    sessions = addon.operators.session
    assert bpy.ops.frog.evolve_start(name="renamed", wait=False) == {"FINISHED"}
    scene.name = "Frog renamed"
    session = sessions.SESSIONS.active
    # the line a cancel at generation 0 prints: no "best inf m"
    run_module = load_addon().frog_addon.evolve.run
    session.show(bpy.context.window_manager.frog_progress,
                 run_module.ProgressEvent("cancelled", 0, 2, 0, float("inf")))
    assert session.log[-1] == "frog: generation 0/2, no best yet, cancelled"
    sessions.pump_to_end(session)
    torso = scene.objects["torso"]
    assert torso.animation_data is not None and torso.animation_data.action is not None
    assert "preview not baked" not in bpy.context.window_manager.frog_progress.message


def test_refusals_say_what_to_do_in_blender(addon, tmp_path):
    scene = tiny_frog(tmp_path, generations=1)
    assert bpy.ops.frog.evolve_start(name="once") == {"FINISHED"}
    message = refusal(lambda: bpy.ops.frog.evolve_start(name="once"))
    assert "exists already" in message and "Run Name" in message and "--resume" not in message
    folder = tmp_path / "frog_frog_runs" / "gone"
    scene.frog_jump.evolution.run_folder = str(folder)
    message = refusal(lambda: bpy.ops.frog.bake())
    assert f"{folder} is missing" in message and "evolve first" not in message


def test_fields_keep_what_is_typed_and_validate_names_the_problem(addon, tmp_path):
    scene = tiny_frog(tmp_path)
    evolution = scene.frog_jump.evolution
    environment = scene.frog_jump.environment
    evolution.subpop_size = 2
    environment.friction = -1.0
    environment.control_rate = 0.0
    assert (evolution.subpop_size, environment.friction, environment.control_rate) == (2, -1, 0)
    assert bpy.ops.frog.validate() == {"FINISHED"}
    listed = [p.message for p in bpy.context.window_manager.frog_problems]
    assert any("Neurons per Subpopulation is 2; make it at least 4" in m for m in listed)
    assert any("friction -1" in m and "make it > 0" in m for m in listed)
    assert any("Control Rate is 0 Hz; make it > 0" in m for m in listed)
    message = refusal(lambda: bpy.ops.frog.evolve_start(name="small"))
    assert "Neurons per Subpopulation is 2" in message
    # Blender's own Unit Scale clamps (docs/blender.md says so): never to 0
    scene.unit_settings.scale_length = 0.0
    assert scene.unit_settings.scale_length > 0
