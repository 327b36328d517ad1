"""Undo steps for what the add-on changes, where Blender records none.

Blender 4.4+ (layered actions) crashes on undo when data-blocks (actions,
objects, curves) were created or removed since the last undo step
(docs/blender.md#undo). An operator clicked in the interface gets its step
after it runs (``UNDO`` in ``bl_options``), and so does a script run from
Blender's text editor or console; an operator a background script calls
(``blender -b``, the bpy module) gets none, nor does a change a timer makes,
such as a live preview Evolve bakes. ``recorded`` gives every undoable
operator of the add-on its step in background mode, ``push_step`` the
previews theirs.

State that must outlive an undo is kept out of ID data: the run folder each
scene evolved in (``RUN_FOLDERS``, by scene name) is written back into the
scene after every undo and redo (``restore_after_undo``), so an undo during
a run does not make the scene forget its run.
"""

import functools

import bpy

from . import app_handlers

RUN_FOLDERS: dict[str, str] = {}
"""Scene name -> the folder of the run last started or resumed in it, this session."""


def push_step(message):
    """An undo step holding the present state, if undo is set up here."""
    if bpy.context.preferences.edit.undo_steps > 0 and bpy.ops.ed.undo_push.poll():
        bpy.ops.ed.undo_push(message=message)


def data_block_counts():
    """How many data-blocks of the kinds the add-on creates the file holds."""
    data = bpy.data
    return tuple(len(c) for c in (data.objects, data.actions, data.curves, data.meshes,
                                  data.scenes, data.collections, data.node_groups))


def recorded(execute):
    """`execute` that, in background mode, ends a finished run with an undo
    step of the operator's name (in the interface Blender pushes it)."""

    @functools.wraps(execute)
    def run(self, context):
        result = execute(self, context)
        if bpy.app.background and "FINISHED" in result:
            push_step(self.bl_label)
        return result

    return run


def record_undoable(classes):
    """Wrap the execute of each of `classes` whose bl_options include UNDO."""
    for cls in classes:
        if "UNDO" in getattr(cls, "bl_options", ()) and not hasattr(cls.execute, "__wrapped__"):
            cls.execute = recorded(cls.execute)


def remember_run(scene, folder):
    RUN_FOLDERS[scene.name] = str(folder)


@bpy.app.handlers.persistent
def restore_after_undo(*_args):
    """Put back each scene's run folder, which an undo or redo may have reverted."""
    for scene_name, folder in RUN_FOLDERS.items():
        scene = bpy.data.scenes.get(scene_name)
        if scene is not None and scene.frog_jump.evolution.run_folder != folder:
            scene.frog_jump.evolution.run_folder = folder


@bpy.app.handlers.persistent
def forget_runs(*_args):
    """Another file: its scenes are not the ones the runs were started in."""
    RUN_FOLDERS.clear()


HANDLERS = (
    (bpy.app.handlers.undo_post, restore_after_undo),
    (bpy.app.handlers.redo_post, restore_after_undo),
    (bpy.app.handlers.load_pre, forget_runs),
)


def register():
    app_handlers.add(HANDLERS)


def unregister():
    app_handlers.remove(HANDLERS)
    RUN_FOLDERS.clear()


classes = ()
