"""Quick Check (``frog.quick_check``): the scene's run's best controller
replayed on the model as it is now edited, its head path and fitness shown
beside the run's own (see the core's ``evolve/quick_check.py``). No
evolution: two replays, about a second for the paper frog.

The head paths become the curves ``frog_quick_check:old`` (grey) and
``frog_quick_check:new`` (yellow); the fitnesses are shown in the Muscle
Analysis panel (``WindowManager.frog_quick_check_*``, session state).
"""

import bpy
from bpy.props import FloatProperty, IntProperty

from ..adapters import blender_to_core, core_to_blender
from .problems import structurally_valid_spec

PATH_COLOURS = {"old": (0.6, 0.6, 0.6, 1.0), "new": (1.0, 0.8, 0.1, 1.0)}


def head_path_name(which):
    return f"frog_quick_check:{which}"


class FROG_OT_quick_check(bpy.types.Operator):
    """Replay the last run's best controller on the edited model and show its head path and
fitness next to the run's own"""

    bl_idname = "frog.quick_check"
    bl_label = "Quick Check"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        scene = context.scene
        folder = blender_to_core.run_folder(scene)
        if folder is None:
            self.report({"ERROR"}, "No run to check against; evolve first (or set the run folder)")
            return {"CANCELLED"}
        # a moment-arm flip is what one may want to try
        spec = structurally_valid_spec(self, scene)
        if spec is None:
            return {"CANCELLED"}
        from ..frog_addon.evolve.quick_check import QuickCheckError, quick_check
        from ..frog_addon.evolve.run_folder import RunFolderError

        try:
            check = quick_check(folder, spec)
        except (QuickCheckError, RunFolderError, OSError) as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        scale = blender_to_core.metres_per_unit(scene)
        for which, trajectory in (("old", check.old), ("new", check.new)):
            path = core_to_blender.build_head_path(context, trajectory, scale,
                                                   head_path_name(which))
            path.color = PATH_COLOURS[which]
        wm = context.window_manager
        wm.frog_quick_check_generation = check.generation
        wm.frog_quick_check_old = check.old.fitness
        wm.frog_quick_check_new = check.new.fitness
        self.report({"INFO"}, f"Quick Check (generation {check.generation}'s best): fitness"
                    f" {check.new.fitness:.2f} on the edited model, {check.old.fitness:.2f} on the"
                    " run's (lower is better)")
        return {"FINISHED"}


classes = (FROG_OT_quick_check,)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    wm = bpy.types.WindowManager
    wm.frog_quick_check_generation = IntProperty(default=0)
    wm.frog_quick_check_old = FloatProperty(name="Run's Model", precision=2,
                                            description="Fitness of the run's best on its model")
    wm.frog_quick_check_new = FloatProperty(name="Edited Model", precision=2,
                                            description="Fitness of the run's best on the edit")


def unregister():
    wm = bpy.types.WindowManager
    del wm.frog_quick_check_new
    del wm.frog_quick_check_old
    del wm.frog_quick_check_generation
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
