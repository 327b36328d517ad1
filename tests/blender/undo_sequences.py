"""Undo and redo around the add-on's operators, one sequence a process.

Run by tests/blender/test_undo.py in a child process (the bpy module's
Python, or a Blender binary with ``-b --python``), so that a crash of
Blender is that test's failure, not the end of the test run:

    python tests/blender/undo_sequences.py SEQUENCE WORK_FOLDER

Each sequence starts the way a person's session does: a saved file opened,
undo initialised as a window has it (an undo step, a change, an undo step),
then the operator, then undo and redo, evaluating the scene after each, and
checks that the scene and the add-on agree. The process prints
``SEQUENCE OK`` and exits 0 when every check held; a failed check exits 1,
a crash with the signal's status.
"""

import os
import sys
import traceback
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path[:0] = [str(ROOT), str(Path(__file__).resolve().parent)]

import bpy  # noqa: E402
from blender_harness import tiny_budget  # noqa: E402

from tools.checkout import blender_site, load_addon  # noqa: E402

if blender_site().is_dir():  # a Blender program's Python: pytest and mujoco from there
    sys.path.insert(0, str(blender_site()))

addon = load_addon()
session = addon.operators.session
undo = getattr(addon.operators, "undo", None)  # None: an add-on without undo handling


def frog_file(work, evolve=False, bake=False):
    """A saved file holding the paper frog (evolved and baked if asked), opened."""
    bpy.ops.wm.read_homefile(use_empty=True)
    assert bpy.ops.frog.create_paper_frog() == {"FINISHED"}
    tiny_budget(bpy.context.scene, generations=2)
    path = str(work / "frog.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    if evolve:
        assert bpy.ops.frog.evolve_start(name="tiny") == {"FINISHED"}
        if not bake:
            bpy.ops.frog.clear_bake()
        bpy.ops.wm.save_as_mainfile(filepath=path)
    open_with_undo(path)


def open_with_undo(path):
    bpy.ops.wm.open_mainfile(filepath=path)
    bpy.ops.ed.undo_push(message="opened")
    torso = bpy.context.scene.objects.get("torso")
    if torso is not None:
        torso.color = (0.2, 0.5, 0.9, 1.0)
    else:
        bpy.context.scene.frame_current += 1
    bpy.ops.ed.undo_push(message="a change")


def evaluate():
    """What a window does after each step: redraw the scene at a few frames."""
    scene = bpy.context.scene
    for frame in (scene.frame_start, scene.frame_start + 7, scene.frame_end):
        scene.frame_set(frame)
    bpy.context.view_layer.update()


def undo_redo(times=2, count=lambda: len(bpy.data.actions)):
    """Undo `times` steps, then redo them, evaluating after each; returns
    `count()` (by default the number of actions) after each step."""
    seen = []
    for _ in range(times):
        assert bpy.ops.ed.undo() == {"FINISHED"}
        evaluate()
        seen.append(count())
    for _ in range(times):
        assert bpy.ops.ed.redo() == {"FINISHED"}
        evaluate()
        seen.append(count())
    return seen


def agrees():
    """The add-on's view of the scene holds together: every wrap a muscle
    lists exists and is the muscle's, the run folder is the one the add-on
    remembers, validation runs."""
    scene = bpy.context.scene
    for obj in scene.objects:
        if obj.frog.role == "MUSCLE":
            for item in obj.frog.wraps:
                assert item.wrap is not None and item.wrap.name in scene.objects, obj.name
    remembered = undo.RUN_FOLDERS.get(scene.name) if undo else None
    if remembered is not None:
        assert scene.frog_jump.evolution.run_folder == remembered
    assert bpy.ops.frog.validate() == {"FINISHED"}


def run_folder(work):
    return str(work / "frog_frog_runs" / "tiny")


def seq_bake(work):
    frog_file(work, evolve=True)
    assert len(bpy.data.actions) == 0
    assert bpy.ops.frog.bake(run_folder=run_folder(work)) == {"FINISHED"}
    baked = len(bpy.data.actions)
    assert baked > 0
    evaluate()
    seen = undo_redo(1)
    assert seen == [0, baked], seen
    # a second bake replaces the first, then undo goes back to the first
    assert bpy.ops.frog.bake(run_folder=run_folder(work)) == {"FINISHED"}
    seen = undo_redo(2)
    assert seen == [baked, 0, baked, baked], seen
    agrees()


def seq_clear_bake(work):
    frog_file(work, evolve=True, bake=True)
    baked = len(bpy.data.actions)
    assert bpy.ops.frog.clear_bake() == {"FINISHED"}
    assert undo_redo(1) == [baked, 0]
    agrees()


def seq_evolve_preview(work):
    """Undo while a run goes on and while its live preview is half baked."""
    frog_file(work)
    tiny_budget(bpy.context.scene, generations=4, preview_every=1)
    session.BAKE_SLICE_S = 0.0  # one object a pump: the undo lands inside a preview's bake
    assert bpy.ops.frog.evolve_start(name="live", wait=False) == {"FINISHED"}
    active = session.SESSIONS.active
    folder = str(active.run.folder)
    undos = 0
    pumps = 0
    while active.pump():
        pumps += 1
        if active.baking is not None and undos < 3:
            # the person edits something while the preview bakes, then takes it back
            bpy.context.scene.objects["shank.L"].color = (0.9, 0.1, 0.1, 1.0)
            bpy.ops.ed.undo_push(message="an edit")
            assert bpy.ops.ed.undo() == {"FINISHED"}
            undos += 1
            evaluate()
            # the run goes on in this scene: its folder is not forgotten
            assert bpy.context.scene.frog_jump.evolution.run_folder == folder
        session.time.sleep(session.BACKGROUND_POLL_S)
    session.SESSIONS.active = None
    assert undos == 3, (undos, pumps)
    assert active.run.poll().state == "finished"
    assert len(bpy.data.actions) > 0  # the last preview baked after the undos
    evaluate()
    undo_redo(1)
    assert bpy.context.scene.frog_jump.evolution.run_folder == folder
    agrees()


def seq_load_example(work):
    frog_file(work)
    scenes = len(bpy.data.scenes)
    assert bpy.ops.frog.load_example_run(example="paper-muscle") == {"FINISHED"}
    assert len(bpy.data.scenes) == scenes + 1
    evaluate()
    seen = undo_redo(1, lambda: len(bpy.data.scenes))
    assert seen == [scenes, scenes + 1], seen
    agrees()


def seq_create_paper_frog(work):
    bpy.ops.wm.read_homefile(use_empty=True)
    path = str(work / "empty.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    open_with_undo(path)
    assert bpy.ops.frog.create_paper_frog() == {"FINISHED"}
    count = len(bpy.data.objects)
    evaluate()
    seen = undo_redo(1, lambda: len(bpy.data.objects))
    assert seen == [0, count], seen
    agrees()


def make_active(name):
    obj = bpy.context.scene.objects[name]
    for other in bpy.context.scene.objects:
        other.select_set(False)
    obj.select_set(True)
    bpy.context.view_layer.objects.active = obj
    return obj


def seq_add_wrap_cylinder(work):
    frog_file(work)
    muscle = make_active("knee_extensor.L")
    assert bpy.ops.frog.add_wrap_cylinder() == {"FINISHED"}
    assert len(muscle.frog.wraps) == 1
    evaluate()
    assert bpy.ops.ed.undo() == {"FINISHED"}
    evaluate()
    muscle = bpy.context.scene.objects["knee_extensor.L"]
    assert len(muscle.frog.wraps) == 0 and "knee_extensor.L:wrap0" not in bpy.data.objects
    agrees()
    assert bpy.ops.ed.redo() == {"FINISHED"}
    evaluate()
    muscle = bpy.context.scene.objects["knee_extensor.L"]
    assert len(muscle.frog.wraps) == 1
    assert muscle.frog.wraps[0].wrap == bpy.data.objects["knee_extensor.L:wrap0"]
    agrees()


def seq_mirror(work):
    frog_file(work)
    names = sorted(o.name for o in bpy.data.objects)
    make_active("knee_extensor.L")
    bpy.context.scene.objects["knee_extensor.L"].frog.max_force = 3.0
    bpy.ops.ed.undo_push(message="U")
    assert bpy.ops.frog.mirror() == {"FINISHED"}
    assert bpy.context.scene.objects["knee_extensor.R"].frog.max_force == 3.0
    evaluate()
    assert bpy.ops.ed.undo() == {"FINISHED"}
    evaluate()
    assert sorted(o.name for o in bpy.data.objects) == names
    assert bpy.context.scene.objects["knee_extensor.R"].frog.max_force != 3.0
    assert bpy.ops.ed.redo() == {"FINISHED"}
    evaluate()
    assert bpy.context.scene.objects["knee_extensor.R"].frog.max_force == 3.0
    agrees()


def seq_render_jump(work):
    frog_file(work, evolve=True, bake=True)
    objects = len(bpy.data.objects)
    scene = bpy.context.scene
    assert bpy.ops.frog.render_animation(
        filepath=str(work / "render"), output="PNG", resolution_x=64, resolution_y=36,
        frame_step=15) == {"FINISHED"}
    staged = len(bpy.data.objects)
    assert scene.camera is not None and staged > objects
    evaluate()
    seen = undo_redo(1, lambda: len(bpy.data.objects))
    assert seen == [objects, staged], seen
    assert bpy.context.scene.camera is not None
    agrees()


SEQUENCES = {name[len("seq_"):]: fn for name, fn in globals().items() if name.startswith("seq_")}


def main(argv):
    name, work = argv[0], Path(argv[1])
    addon.register()
    status = 1
    try:
        SEQUENCES[name](work)
        print("SEQUENCE OK", flush=True)
        status = 0
    except Exception:
        traceback.print_exc()
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
        addon.unregister()
    # the status is known: the bpy module's own exit can hang (it does with the add-on left
    # registered), which would turn a verdict into a timeout
    os._exit(status)


if __name__ == "__main__":
    args = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]
    main(args)
