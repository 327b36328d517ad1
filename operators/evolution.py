"""Evolve in the background: ``frog.evolve_start`` and ``frog.evolve_cancel``.

``frog.evolve_start`` reads the scene's frog and its settings (through the
adapter), creates or resumes the core's ``EvolutionRun`` and hands it to an
evolution session (``session.py``: the worker thread's events drained on the
main thread, progress, live previews). In the interface a timer pumps the
session; in background mode (``blender -b``, the bpy module) the operator
pumps it until the run ends, printing progress. ``frog.evolve_cancel`` stops
a run, which stays resumable.
"""

from datetime import datetime

import bpy
from bpy.props import BoolProperty, StringProperty

from ..adapters import blender_to_core
from . import session as sessions
from . import undo
from .problems import first_lines, mujoco_missing, valid_spec
from .session import SESSIONS


class FROG_OT_evolve_start(bpy.types.Operator):
    """Evolve a controller for the scene's frog in the background (ESP on MuJoCo)"""

    bl_idname = "frog.evolve_start"
    bl_label = "Evolve"
    bl_options = {"REGISTER"}

    resume: BoolProperty(name="Resume", default=False,
                         description="Go on with the last run instead of starting a new one")
    name: StringProperty(name="Run Name", default="",
                         description="Folder name of the new run; empty: the date and time")
    wait: BoolProperty(
        name="Wait", default=True, options={"SKIP_SAVE"},
        description="In background mode, run to the end before returning; off: return at once"
        " and let the caller poll (SESSIONS.active.pump())",
    )

    def execute(self, context):
        if SESSIONS.running():
            self.report({"ERROR"}, "An evolution is running already; cancel it first")
            return {"CANCELLED"}
        try:
            from ..frog_addon.evolve.run import RUN_FILE, EvolutionRun, RunFolderError
        except ImportError as error:
            self.report({"ERROR"}, mujoco_missing(error))
            return {"CANCELLED"}
        evolution = context.scene.frog_jump.evolution
        backend = self.chosen_backend(evolution)
        if backend is False:
            return {"CANCELLED"}
        try:
            if self.resume:
                folder = blender_to_core.run_folder(context.scene)
                if folder is None:
                    self.report({"ERROR"}, "No run to resume; start one first")
                    return {"CANCELLED"}
                run = EvolutionRun.resume(folder, evolution.generations,
                                          nthread=evolution.threads, backend=backend)
            else:
                refused = blender_to_core.settings_problems(context.scene)
                if refused:
                    self.report({"ERROR"}, f"Fix the settings first: {first_lines(refused)}")
                    return {"CANCELLED"}
                spec = valid_spec(self, context)
                if spec is None:
                    return {"CANCELLED"}
                name = self.name or datetime.now().strftime("run-%Y%m%d-%H%M%S")
                folder = sessions.runs_root(context) / name
                if (folder / RUN_FILE).exists():
                    self.report({"ERROR"}, f"A run named {name!r} exists already ({folder});"
                                " give Evolve another Run Name (empty: the date and time), or"
                                " make it the scene's Run Folder and press Resume")
                    return {"CANCELLED"}
                run_settings = blender_to_core.run_settings(context.scene)
                run = EvolutionRun.create(folder, spec, run_settings, nthread=evolution.threads,
                                          backend=backend)
        except (RunFolderError, ValueError, OSError) as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        evolution.run_folder = str(run.folder)
        undo.remember_run(context.scene, run.folder)
        try:
            session = sessions.begin(context, run, evolution.preview_every, evolution.fps_mode)
        except (RunFolderError, OSError) as error:  # another process holds the run
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        if bpy.app.background and not self.wait:
            self.report({"INFO"}, f"Evolving; poll the session to progress ({run.folder})")
            return {"FINISHED"}
        if bpy.app.background:
            # no timers fire: pump the same session until the run is over
            status = sessions.pump_to_end(session)
            self.report({"INFO"}, f"Evolution {status.state}: {status.generation} generations,"
                        f" {sessions.best_text(status.best_fitness, status.generation)},"
                        f" run in {run.folder}")
            return {"FINISHED"}
        sessions.start_timer()
        self.report({"INFO"}, f"Evolving in the background; run in {run.folder}")
        return {"FINISHED"}

    def chosen_backend(self, evolution):
        """None (the CPU), a WarpBackend, or False after reporting why the GPU
        cannot be used (nothing created then)."""
        if evolution.backend != "warp":
            return None
        from ..frog_addon.sim.warp_backend import WarpBackend, WarpUnavailable, import_warp

        try:
            import_warp()
        except WarpUnavailable as error:
            self.report({"ERROR"}, f"Simulate On: GPU: {error}. Install them into Blender's"
                        " Python yourself (the extension does not bundle them), or choose CPU")
            return False
        return WarpBackend()


class FROG_OT_evolve_cancel(bpy.types.Operator):
    """Stop the running evolution (it can be resumed later)"""

    bl_idname = "frog.evolve_cancel"
    bl_label = "Cancel Evolution"
    bl_options = {"REGISTER"}

    def execute(self, context):
        if not SESSIONS.running():
            self.report({"ERROR"}, "No evolution is running")
            return {"CANCELLED"}
        session = SESSIONS.active
        session.cancel(wait=True)
        session.pump()
        SESSIONS.active = None
        context.window_manager.frog_progress.state = "cancelled"
        context.window_manager.frog_progress.resumable = True
        self.report({"INFO"}, f"Cancelled at generation {session.run.optimizer.generation}; resume"
                    " from the panel")
        return {"FINISHED"}


classes = (
    FROG_OT_evolve_start,
    FROG_OT_evolve_cancel,
)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    sessions.register()


def unregister():
    sessions.unregister()
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
