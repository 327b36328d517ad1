"""Evolving, baking and rendering in a real Blender scene, on a tiny budget."""

import dataclasses
import importlib
import json

import bpy
import mathutils
from blender_harness import tiny_frog

from tools.checkout import load_addon

TRAJECTORY = importlib.import_module(f"{load_addon().__name__}.frog_addon.sim.trajectory")


def session_module():
    return load_addon().operators.session


def world_matrix_at(obj, frame):
    bpy.context.scene.frame_set(frame)
    return obj.matrix_world.copy()


def baked_fcurves(obj):
    animation = obj.animation_data
    action = animation.action
    if not hasattr(action, "layers"):  # before Blender 4.4 (the 4.3 program): a plain action
        return list(action.fcurves)
    for layer in action.layers:
        for strip in layer.strips:
            bag = strip.channelbag(animation.action_slot)
            if bag is not None:
                return list(bag.fcurves)
    return []


def test_evolve_in_background_mode_then_the_keys_equal_the_trajectory(addon, tmp_path):
    scene = tiny_frog(tmp_path, generations=3)
    assert bpy.ops.frog.evolve_start(name="tiny") == {"FINISHED"}
    folder = tmp_path / "frog_frog_runs" / "tiny"
    assert (folder / "checkpoint.json").exists() and (folder / "trajectory.npz").exists()
    trajectory = TRAJECTORY.load_trajectory(folder)
    assert trajectory.n_frames == 31
    run = json.loads((folder / "checkpoint.json").read_text())
    assert len(run["history"]) == 3
    # one key per control frame at 60 fps
    assert scene.render.fps == 60 and scene.frame_end == scene.frame_start + 30
    for name in ("torso", "shank.L", "foot.R"):
        obj = scene.objects[name]
        index = trajectory.body_index(name)
        curves = baked_fcurves(obj)
        assert len(curves) == 7 and all(len(c.keyframe_points) == 31 for c in curves)
        for frame in (0, 7, 19, 30):
            matrix = world_matrix_at(obj, scene.frame_start + frame)
            expected_position = mathutils.Vector(trajectory.body_position_m[frame, index])
            expected_rotation = mathutils.Quaternion(trajectory.body_quaternion_wxyz[frame, index])
            assert (matrix.translation - expected_position).length < 1e-5
            # q and -q are the same rotation
            assert abs(matrix.to_quaternion().dot(expected_rotation.normalized())) > 1 - 1e-6
    # muscle activations are keyed too, as a property and a colour
    muscle = scene.objects["hip_extensor.L"]
    column = trajectory.actuator_names.index("hip_extensor.L")
    scene.frame_set(scene.frame_start + 12)
    assert abs(muscle["frog_activation"] - trajectory.control[12, column]) < 1e-6
    assert bpy.data.objects.get("frog_head_path") is not None
    # the head path is the trajectory's head, point for point
    points = bpy.data.objects["frog_head_path"].data.splines[0].points
    assert len(points) == 31
    assert (mathutils.Vector(points[30].co[:3])
            - mathutils.Vector(trajectory.head_position_m[30])).length < 1e-6


def evolved_with(tmp_path, algorithm):
    """The tiny frog evolved 2 generations from the panel with `algorithm`:
    its scene, run folder and checkpoint."""
    scene = tiny_frog(tmp_path, generations=2)
    scene.frog_jump.evolution.algorithm = algorithm
    assert bpy.ops.frog.evolve_start(name=algorithm) == {"FINISHED"}
    folder = tmp_path / "frog_frog_runs" / algorithm
    document = json.loads((folder / "checkpoint.json").read_text())
    assert document["optimizer"]["format"] == f"frog_addon.{algorithm}"
    return scene, folder, document


def resumed_to_3_generations(scene, folder):
    """The run resumed from the panel to 3 generations: its checkpoint."""
    scene.frog_jump.evolution.generations = 3
    assert bpy.ops.frog.evolve_start(resume=True) == {"FINISHED"}
    return json.loads((folder / "checkpoint.json").read_text())


def test_the_panel_evolves_with_cosyne_and_resumes_it(addon, tmp_path):
    scene, folder, document = evolved_with(tmp_path, "cosyne")
    assert [entry["evaluations"] for entry in document["history"]] == [40, 100]
    document = resumed_to_3_generations(scene, folder)
    assert [entry["evaluations"] for entry in document["history"]] == [40, 100, 160]


def test_the_panel_evolves_with_cmaes_and_resumes_it(addon, tmp_path):
    # pycma is the extension's bundled wheel in an installed add-on (tests/
    # test_extension_install.py), the Blender line's venv's here.
    cmaes = importlib.import_module(f"{addon.__name__}.frog_addon.optimize.cmaes")
    scene, folder, document = evolved_with(tmp_path, "cmaes")
    settings = cmaes.CmaesSettings.from_json(document["optimizer"]["settings"])
    assert settings.n_subpopulations == 3
    per_generation = settings.networks_per_generation  # pycma's 4 + floor(3 ln n)
    assert [entry["evaluations"] for entry in document["history"]] == [
        per_generation, 2 * per_generation
    ]
    assert (folder / "trajectory.npz").exists()
    document = resumed_to_3_generations(scene, folder)
    assert len(document["history"]) == 3 and document["history"][-1]["evaluations"] == (
        3 * per_generation
    )


def test_the_gpu_backend_without_mujoco_warp_is_refused_and_creates_nothing(addon, tmp_path):
    # The venvs of the Blender lines have no warp (it is not bundled either).
    scene = tiny_frog(tmp_path, generations=2)
    evolution = scene.frog_jump.evolution
    evolution.backend = "warp"
    runs = tmp_path / "frog_frog_runs"
    before = sorted(runs.iterdir()) if runs.exists() else []
    state_before = bpy.context.window_manager.frog_progress.state
    try:
        bpy.ops.frog.evolve_start(name="gpu")
    except RuntimeError as error:  # bpy raises an operator's ERROR report
        assert "make setup-gpu" in str(error) and "choose CPU" in str(error), error
    else:
        raise AssertionError("the GPU backend was accepted without MuJoCo Warp")
    assert (sorted(runs.iterdir()) if runs.exists() else []) == before
    assert evolution.run_folder == ""
    assert bpy.context.window_manager.frog_progress.state == state_before
    evolution.backend = "local"
    assert bpy.ops.frog.evolve_start(name="cpu") == {"FINISHED"}
    assert (runs / "cpu" / "checkpoint.json").exists()


def test_the_evolution_settings_offer_only_what_the_engine_accepts(addon):
    run_module = importlib.import_module(f"{addon.__name__}.frog_addon.evolve.run")
    esp_module = importlib.import_module(f"{addon.__name__}.frog_addon.optimize.esp_settings")
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    evolution = scene.frog_jump.evolution
    defaults = run_module.RunSettings()
    assert addon.adapters.blender_to_core.run_settings(scene) == defaults
    # ESP breeds no fewer than 4: the field keeps 2 and Validate names it
    evolution.subpop_size = 2
    assert evolution.subpop_size == 2 and esp_module.MIN_SUBPOP_SIZE == 4
    (problem,) = addon.adapters.blender_to_core.settings_problems(scene)
    assert "Neurons per Subpopulation is 2; make it at least 4" in problem.message
    evolution.subpop_size = 4
    assert addon.adapters.blender_to_core.settings_problems(scene) == []
    assert addon.adapters.blender_to_core.run_settings(scene) == dataclasses.replace(
        defaults, subpop_size=4
    )


# A budget no run can finish before the test's next few calls, whatever the
# machine's speed or load: the cancel below then always meets a running run.
ENDLESS_GENERATIONS = 100_000


def test_a_second_start_is_refused_and_cancel_leaves_a_resumable_run(addon, tmp_path):
    scene = tiny_frog(tmp_path, generations=ENDLESS_GENERATIONS)
    sessions = session_module().SESSIONS
    assert bpy.ops.frog.evolve_start(name="long", wait=False) == {"FINISHED"}
    try:
        session = sessions.active
        while session.run.optimizer.generation < 1:
            session.pump()
        try:
            bpy.ops.frog.evolve_start(name="second", wait=False)
        except RuntimeError as error:
            assert "running already" in str(error)
        else:
            raise AssertionError("a second start was not refused")
        assert bpy.ops.frog.evolve_cancel() == {"FINISHED"}
    finally:
        sessions.stop()
    progress = bpy.context.window_manager.frog_progress
    assert progress.state == "cancelled" and progress.resumable
    folder = tmp_path / "frog_frog_runs" / "long"
    stopped_at = len(json.loads((folder / "checkpoint.json").read_text())["history"])
    assert 1 <= stopped_at < ENDLESS_GENERATIONS
    # the scene is consistent: bodies at their modelled pose, the model still valid
    spec, problems = load_addon().adapters.blender_to_core.read_spec(scene)
    assert problems == []
    # resume to a shorter total, which ends it
    scene.frog_jump.evolution.generations = stopped_at + 1
    assert bpy.ops.frog.evolve_start(resume=True) == {"FINISHED"}
    history = json.loads((folder / "checkpoint.json").read_text())["history"]
    assert len(history) == stopped_at + 1
    assert (folder / "trajectory.npz").exists()


def test_rebake_is_idempotent_and_the_saved_file_keeps_the_animation(addon, tmp_path):
    scene = tiny_frog(tmp_path, generations=2)
    assert bpy.ops.frog.evolve_start(name="bake") == {"FINISHED"}

    def snapshot():
        torso = scene.objects["torso"]
        keys = [tuple(k.co) for c in baked_fcurves(torso) for k in c.keyframe_points]
        return len(bpy.data.actions), len(bpy.data.curves), keys, world_matrix_at(torso, 20)

    first = snapshot()
    assert bpy.ops.frog.bake() == {"FINISHED"}
    assert bpy.ops.frog.bake() == {"FINISHED"}
    assert snapshot() == first
    path = tmp_path / "baked.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.wm.open_mainfile(filepath=str(path))
    scene = bpy.context.scene
    reopened = snapshot()
    assert reopened[0] == first[0] and reopened[2] == first[2]
    assert (reopened[3].translation - first[3].translation).length < 1e-6
    # clearing the bake puts the bodies back where they were modelled
    rest = load_addon().adapters.blender_to_core.rest_matrix(scene.objects["torso"])
    assert bpy.ops.frog.clear_bake() == {"FINISHED"}
    assert scene.objects["torso"].animation_data.action is None
    after = world_matrix_at(scene.objects["torso"], 20)
    assert (after.translation - rest.translation).length < 1e-6


def test_bake_replays_again_when_the_trajectory_is_of_an_earlier_best(addon, tmp_path):
    tiny_frog(tmp_path, generations=1)
    assert bpy.ops.frog.evolve_start(name="stale") == {"FINISHED"}
    folder = tmp_path / "frog_frog_runs" / "stale"
    core = f"{load_addon().__name__}.frog_addon.evolve"
    run_module = importlib.import_module(f"{core}.run")
    folder_module = importlib.import_module(f"{core}.run_folder")
    stale = TRAJECTORY.load_trajectory(folder)
    # as `evolve --resume --generations 8 --no-replay` leaves it
    run = run_module.EvolutionRun.resume(folder, generations=8)
    run.run()
    # the case under test: a better network than the replayed one was found
    # (on today's physics the first better one comes in generation 6)
    assert TRAJECTORY.genome_sha256(run.best_genome) != stale.genome_sha256
    assert not folder_module.trajectory_is_current(folder)
    assert bpy.ops.frog.bake(run_folder=str(folder)) == {"FINISHED"}
    assert folder_module.trajectory_is_current(folder)
    baked = TRAJECTORY.load_trajectory(folder)
    assert baked.genome_sha256 == TRAJECTORY.genome_sha256(run.best_genome)
    assert baked.genome_sha256 != stale.genome_sha256


def refusal(operator, **arguments) -> str:
    """The ERROR report of an operator that refused: in background mode bpy
    raises it as a RuntimeError; an exception escaping the operator would
    carry its traceback instead."""
    try:
        result = operator(**arguments)
    except RuntimeError as error:
        assert "Traceback" not in str(error), error
        return str(error)
    raise AssertionError(f"accepted ({result})")


def test_bake_reports_a_damaged_or_changed_run_folder_as_an_error(addon, tmp_path):
    tiny_frog(tmp_path, generations=1)
    assert bpy.ops.frog.evolve_start(name="damaged") == {"FINISHED"}
    folder = tmp_path / "frog_frog_runs" / "damaged"
    intact = {p.name: p.read_bytes() for p in folder.iterdir()}

    def bake_both():
        return (refusal(bpy.ops.frog.bake, run_folder=str(folder)),
                refusal(bpy.ops.frog.bake_comparison, skeleton_run=str(folder),
                        muscle_run=str(folder)))

    # a hand edit of the checkpoint (RunFolderError)
    checkpoint = json.loads((folder / "checkpoint.json").read_text())
    checkpoint["history"][0]["best_fitness_so_far"] = 1.0
    (folder / "checkpoint.json").write_text(json.dumps(checkpoint))
    damaged = {p.name: p.read_bytes() for p in folder.iterdir()}
    for message in bake_both():
        assert "checkpoint.json: its content does not match its SHA-256" in message, message
    assert {p.name: p.read_bytes() for p in folder.iterdir()} == damaged
    (folder / "checkpoint.json").write_bytes(intact["checkpoint.json"])
    # model.xml edited by hand: its checksum in run.json refuses it (no trajectory yet)
    (folder / "trajectory.json").unlink()
    model = intact["model.xml"].decode()
    integrator = "implicitfast" if 'integrator="Euler"' in model else "Euler"
    (folder / "model.xml").write_text(
        model.replace('integrator="Euler"', f'integrator="{integrator}"', 1)
        .replace('integrator="implicitfast"', f'integrator="{integrator}"', 1)
    )
    for message in bake_both():
        assert "model.xml: changed since the run started" in message, message
    assert not (folder / "trajectory.json").exists()
    # put back, the run bakes again
    (folder / "model.xml").write_bytes(intact["model.xml"])
    assert bpy.ops.frog.bake(run_folder=str(folder)) == {"FINISHED"}


def test_render_writes_the_frames_and_the_video_it_promises(addon, tmp_path):
    scene = tiny_frog(tmp_path, generations=1)
    assert bpy.ops.frog.evolve_start(name="render") == {"FINISHED"}
    frames = tmp_path / "frames"
    assert bpy.ops.frog.render_animation(
        filepath=str(frames), output="PNG", resolution_x=64, resolution_y=36, frame_step=10
    ) == {"FINISHED"}
    written = sorted(p.name for p in frames.iterdir())
    assert written == [f"frame_{f:04d}.png" for f in range(scene.frame_start, scene.frame_end + 1,
                                                             10)]
    video = tmp_path / "video" / "jump"
    assert bpy.ops.frog.render_animation(
        filepath=str(video), output="VIDEO", resolution_x=64, resolution_y=36, frame_step=5
    ) == {"FINISHED"}
    videos = list((tmp_path / "video").glob("jump*.mp4"))
    assert len(videos) == 1 and videos[0].stat().st_size > 1000
    # the output settings are put back; the stage's settings stay, for F12
    assert scene.render.image_settings.file_format == "PNG" and scene.frame_step == 1
    assert scene.render.fps == 60 and scene.render.fps_base == 1.0
    assert (scene.render.resolution_x, scene.render.resolution_y) == (64, 36)


def pixel(image, position):
    """(r, g, b) of `image` at camera-view position (x, y in [0, 1])."""
    width, height = image.size
    x = min(width - 1, int(position[0] * width))
    y = min(height - 1, int(position[1] * height))
    start = 4 * (y * width + x)
    return tuple(image.pixels[start:start + 3])


def test_the_saved_file_renders_the_stage_as_it_is(addon, tmp_path):
    """Render Jump leaves a stage in the file: reopened, a plain
    bpy.ops.render.render() shows the floor, the light's marker, the sky and
    the frog's contact shadow where they are."""
    from bpy_extras.object_utils import world_to_camera_view

    stage = load_addon().adapters.stage
    scene = tiny_frog(tmp_path, generations=1)
    assert bpy.ops.frog.evolve_start(name="stage") == {"FINISHED"}
    for _ in range(2):  # twice: one stage, not two
        assert bpy.ops.frog.render_animation(
            filepath=str(tmp_path / "frames"), output="PNG", resolution_x=320,
            resolution_y=180, frame_step=100, framing="WHOLE_PATH") == {"FINISHED"}
    assert sorted(o.name for o in bpy.data.collections[stage.STAGE_COLLECTION].objects) == sorted(
        [stage.MARKER_NAME, stage.SUN_NAME, stage.SHADOW_NAME, *stage.FLOOR_NAMES])
    assert [o.name for o in bpy.data.objects if o.type == "CAMERA"] == [stage.CAMERA_NAME]
    path = tmp_path / "staged.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.wm.open_mainfile(filepath=str(path))
    scene = bpy.context.scene
    assert scene.camera is not None and scene.camera.name == stage.CAMERA_NAME
    assert scene.camera.get(stage.CAMERA_MARK)
    scene.frame_set(scene.frame_start)
    scene.render.filepath = str(tmp_path / "f12.png")
    assert bpy.ops.render.render(write_still=True) == {"FINISHED"}
    image = bpy.data.images.load(scene.render.filepath)
    camera = scene.camera

    def seen(world_point):
        view = world_to_camera_view(scene, camera, mathutils.Vector(world_point))
        assert 0 < view.x < 1 and 0 < view.y < 1 and view.z > 0, (world_point, view)
        return pixel(image, view)

    marker = seen(scene.objects["frog_light"].matrix_world.translation)
    assert marker[0] > 0.45 and marker[2] < 0.75 * marker[0], marker  # yellow: not floor, sky
    sky = pixel(image, (0.5, 0.97))
    assert sky[2] > sky[0] and min(sky) > 0.3, sky  # blue, not black
    torso = scene.objects["torso"].matrix_world.translation
    light = scene.objects["frog_light"].matrix_world.translation
    # two neighbouring tiles half-way to the light: light grey and a darker grey
    tile = stage.TILE_M
    centre = (round(0.5 * (torso.x + light.x) / tile) + 0.5) * tile
    tiles = [seen((centre + offset, 0.5 * tile, 0.0)) for offset in (0.0, tile)]
    for colour in tiles:
        assert min(colour) > 0.3 and max(colour) - min(colour) < 0.1, tiles  # grey
    assert abs(sum(tiles[0]) - sum(tiles[1])) > 0.05, tiles  # a checker
    # the contact shadow straight below the torso is darker than either tile
    for obj in scene.objects:  # the frog hidden, to see the floor under it
        if obj.frog.role in ("BODY", "MUSCLE") or obj.get("frog_head_path"):
            obj.hide_render = True
    scene.render.filepath = str(tmp_path / "shadow.png")
    assert bpy.ops.render.render(write_still=True) == {"FINISHED"}
    image = bpy.data.images.load(scene.render.filepath)
    under = seen((torso.x, torso.y, 0.0))
    assert max(under) < min(min(colour) for colour in tiles) - 0.1, (under, tiles)


def test_the_best_skeleton_and_muscle_frogs_baked_side_by_side(addon, tmp_path):
    folders = {}
    for mode in ("skeleton", "muscle"):
        scene = tiny_frog(tmp_path, generations=1)
        scene.frog_jump.control_mode = mode
        bpy.ops.wm.save_as_mainfile(filepath=str(tmp_path / f"{mode}.blend"))
        assert bpy.ops.frog.evolve_start(name=mode) == {"FINISHED"}
        folders[mode] = tmp_path / f"{mode}_frog_runs" / mode
    assert bpy.ops.frog.bake_comparison(
        skeleton_run=str(folders["skeleton"]), muscle_run=str(folders["muscle"])
    ) == {"FINISHED"}
    scene = bpy.data.scenes["Frog comparison"]
    for mode in ("skeleton", "muscle"):
        trajectory = TRAJECTORY.load_trajectory(folders[mode])
        torso = scene.objects[f"{mode}/torso"]
        side = 1.0 if mode == "skeleton" else -1.0
        with bpy.context.temp_override(scene=scene):
            scene.frame_set(scene.frame_start + 20)
        expected = mathutils.Vector(trajectory.body_position_m[20, trajectory.body_index("torso")])
        expected.y += side * 0.2
        assert (torso.matrix_world.translation - expected).length < 1e-5
        assert scene.objects.get(f"{mode}/frog_head_path") is not None
    assert scene.camera is not None  # F12 renders the comparison
    # baking the comparison again replaces it
    actions = len(bpy.data.actions)
    assert bpy.ops.frog.bake_comparison(
        skeleton_run=str(folders["skeleton"]), muscle_run=str(folders["muscle"])
    ) == {"FINISHED"}
    assert len(bpy.data.actions) == actions
    try:
        bpy.ops.frog.bake_comparison(skeleton_run=str(folders["muscle"]),
                                     muscle_run=str(folders["muscle"]))
    except RuntimeError as error:
        assert "muscle-mode run, not skeleton" in str(error)
    else:
        raise AssertionError("a muscle run was accepted as the skeleton run")


def test_loading_another_file_or_unregistering_cancels_the_run_and_joins_it(addon, tmp_path):
    module = session_module()
    tiny_frog(tmp_path, generations=ENDLESS_GENERATIONS)
    assert bpy.ops.frog.evolve_start(name="loaded", wait=False) == {"FINISHED"}
    session = module.SESSIONS.active
    # what Blender's timer calls: it asks to be called again while the run goes on
    assert module.timer_pump() == module.TIMER_INTERVAL_S
    bpy.ops.wm.read_homefile(use_empty=True)  # load_pre stops the run
    assert module.SESSIONS.active is None
    assert not session.run._thread.is_alive()
    assert session.run.poll().state == "cancelled"
    assert module.timer_pump() is None  # and the timer ends itself

    tiny_frog(tmp_path, generations=ENDLESS_GENERATIONS)
    assert bpy.ops.frog.evolve_start(name="unregistered", wait=False) == {"FINISHED"}
    session = module.SESSIONS.active
    addon.unregister()
    try:
        assert not session.run._thread.is_alive()
        assert session.run.poll().state == "cancelled"
    finally:
        addon.register()
