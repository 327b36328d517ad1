"""Baking evolved runs into keyframes: ``frog.bake`` (a run's best frog),
``frog.bake_comparison`` (the best skeleton frog and the best muscle frog
side by side in a scene of their own) and ``frog.clear_bake``.

The core replays a run's best network where the run has no trajectory of it
yet, none or a stale one (``evolve/run.py``'s ``best_trajectory``); the
adapter (``core_to_blender``) writes the keyframes. A run folder the core
refuses (a missing, damaged or hand-edited file, a run evolved on other
physics, one whose simulations nearly all diverged) is reported as the
operator's error, with the core's message, and nothing is baked.
"""

import bpy
from bpy.props import StringProperty

from ..adapters import blender_to_core, core_to_blender, stage

# What reading a run folder raises for a user's file (the message names it):
# RunFolderError, TrajectoryFormatError, SpecFormatError and ModelError are
# ValueErrors, FolderBusyError and the file system's errors OSErrors. Anything
# else is a bug and keeps its traceback.
RUN_FOLDER_ERRORS = (ValueError, OSError)


class FROG_OT_bake(bpy.types.Operator):
    """Bake a run's best frog into keyframes (replacing an earlier bake)"""

    bl_idname = "frog.bake"
    bl_label = "Bake Best Frog"
    bl_options = {"REGISTER", "UNDO"}

    run_folder: StringProperty(name="Run Folder", subtype="DIR_PATH", default="",
                               description="The run to bake; empty: the last run")

    def execute(self, context):
        folder = blender_to_core.run_folder(context.scene, self.run_folder)
        if folder is None:
            chosen = self.run_folder or context.scene.frog_jump.evolution.run_folder
            if chosen:
                self.report({"ERROR"}, f"The run folder {bpy.path.abspath(chosen)} is missing"
                            " (deleted or moved); pick the run's folder in Run Folder, or"
                            " evolve again")
            else:
                self.report({"ERROR"}, "No run to bake; evolve first or pick a run folder")
            return {"CANCELLED"}
        from ..frog_addon.evolve.run import best_trajectory

        try:
            trajectory, spec = best_trajectory(folder)
            summary = core_to_blender.bake_trajectory(
                context, trajectory, spec, context.scene.frog_jump.evolution.fps_mode
            )
        except (core_to_blender.BakeError, *RUN_FOLDER_ERRORS) as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        stage.ensure_camera(context.scene)
        self.report({"INFO"}, f"Baked {summary['bodies']} bodies and {summary['muscles']}"
                    f" muscles over {summary['frames']} frames (fitness {trajectory.fitness:.2f})")
        from ..frog_addon.sim.metrics import implausible_speed_message

        too_fast = implausible_speed_message(trajectory, spec)
        if too_fast is not None:
            self.report({"WARNING"}, f"Baked, but {too_fast}")
        return {"FINISHED"}


COMPARISON_SCENE = "Frog comparison"
COMPARISON_SPACING_M = 0.4


class FROG_OT_bake_comparison(bpy.types.Operator):
    """Bake the best skeleton frog and the best muscle frog side by side in a new scene"""

    bl_idname = "frog.bake_comparison"
    bl_label = "Bake Comparison"
    bl_options = {"REGISTER", "UNDO"}

    skeleton_run: StringProperty(name="Skeleton Run", subtype="DIR_PATH", default="",
                                 description="Run folder of a skeleton-mode evolution")
    muscle_run: StringProperty(name="Muscle Run", subtype="DIR_PATH", default="",
                               description="Run folder of a muscle-mode evolution")

    def execute(self, context):
        from ..frog_addon.evolve.run import best_trajectory
        from ..frog_addon.model.spec import relabelled
        from ..frog_addon.sim.trajectory import relabelled_trajectory

        runs = []
        for mode, folder in (("skeleton", self.skeleton_run), ("muscle", self.muscle_run)):
            folder = blender_to_core.existing_folder(folder)
            if folder is None:
                self.report({"ERROR"}, f"Pick the {mode} run's folder")
                return {"CANCELLED"}
            try:
                trajectory, spec = best_trajectory(folder)
            except RUN_FOLDER_ERRORS as error:
                self.report({"ERROR"}, str(error))
                return {"CANCELLED"}
            if trajectory.mode != mode:
                self.report({"ERROR"}, f"{folder} is a {trajectory.mode}-mode run, not {mode}")
                return {"CANCELLED"}
            runs.append((mode, trajectory, spec))
        scene = core_to_blender.new_scene(COMPARISON_SCENE)
        summaries = []
        for side, (mode, trajectory, spec) in zip((1.0, -1.0), runs, strict=True):
            prefix = f"{mode}/"
            offset = (0.0, side * COMPARISON_SPACING_M / 2, 0.0)
            with context.temp_override(scene=scene):
                core_to_blender.build_frog(bpy.context, relabelled(spec, prefix, offset),
                                           collection_name=f"{mode} frog",
                                           light_name=f"{prefix}frog_light")
                core_to_blender.bake_trajectory(
                    bpy.context, relabelled_trajectory(trajectory, prefix, offset),
                    relabelled(spec, prefix, offset), "SET_60",
                    head_path_name=f"{prefix}{core_to_blender.HEAD_PATH_NAME}",
                )
            summaries.append(f"{mode} {trajectory.fitness:.1f}")
        stage.ensure_camera(scene)
        if context.window is not None:
            context.window.scene = scene
        self.report({"INFO"}, f"Scene '{scene.name}': fitness {', '.join(summaries)}"
                    f" (lower is better); the skeleton frog {COMPARISON_SPACING_M / 2:.2f} m to +y,"
                    " the muscle frog to -y")
        return {"FINISHED"}


class FROG_OT_clear_bake(bpy.types.Operator):
    """Remove the baked motion; the bodies go back to their modelled pose"""

    bl_idname = "frog.clear_bake"
    bl_label = "Clear Bake"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        removed = core_to_blender.clear_bake(context)
        self.report({"INFO"}, f"Removed {removed} baked actions")
        return {"FINISHED"}


classes = (
    FROG_OT_bake,
    FROG_OT_bake_comparison,
    FROG_OT_clear_bake,
)

register, unregister = bpy.utils.register_classes_factory(classes)
