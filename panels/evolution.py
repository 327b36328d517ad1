"""The Frog tab's evolution panel: settings, progress, cancel, bake, render."""

import functools
import importlib.util

import bpy

from ..properties.evolution import used_by
from .authoring import FrogPanel, wrapped_label

# The evolution settings the panel lists, in order.
LISTED_SETTINGS = ("generations", "subpop_size", "trials_per_neuron", "hidden_units", "stagnation",
                   "seed", "threads", "preview_every")


def shown_settings(evolution) -> tuple[str, ...]:
    """The settings listed for the chosen algorithm: not another algorithm's
    (CoSyNE and CMA-ES use none of ESP's subpopulations, trials and burst)."""
    return tuple(name for name in LISTED_SETTINGS if used_by(evolution, name))


def hidden_note(evolution) -> str | None:
    """The line that says why some settings are not listed, or None."""
    if len(shown_settings(evolution)) == len(LISTED_SETTINGS):
        return None
    label = evolution.bl_rna.properties["algorithm"].enum_items[evolution.algorithm].name
    return f"{label} uses its own settings; ESP's do not apply"


@functools.cache
def warp_installed() -> bool:
    """Whether the GPU backend's packages are importable (looked up once: the
    panel redraws often, and installing them needs a restart of Blender)."""
    return all(importlib.util.find_spec(name) is not None for name in ("warp", "mujoco_warp"))


def progress_line(progress):
    """The panel's first line: the state and the best, or why there is no best."""
    if progress.has_best:
        return (f"{progress.state}: best {progress.best_fitness:.2f} m,"
                f" mean {progress.mean_fitness:.2f} m (lower is better)")
    if progress.generation == 0:
        return f"{progress.state}: no generation evaluated yet"
    return f"{progress.state}: no best, every simulation diverged (the model is unstable)"


class FROG_PT_evolution(FrogPanel, bpy.types.Panel):
    bl_label = "Evolution"

    def draw(self, context):
        layout = self.layout
        settings = context.scene.frog_jump
        evolution = settings.evolution
        progress = context.window_manager.frog_progress
        layout.prop(settings, "control_mode")
        layout.prop(evolution, "algorithm")
        # shorter labels than the properties' names, which the default sidebar width cuts
        layout.prop(evolution, "backend", text="Device")
        if evolution.backend == "warp" and not warp_installed():
            layout.label(text="MuJoCo Warp is not installed in Blender's Python", icon="ERROR")
        column = layout.column(align=True)
        for name in shown_settings(evolution):
            column.prop(evolution, name)
        note = hidden_note(evolution)
        if note is not None:
            wrapped_label(layout, context, note)
        column.prop(evolution, "fps_mode", text="FPS")
        running = progress.state == "running"
        if running:
            layout.progress(
                factor=progress.generation / max(1, progress.generations),
                text=f"Generation {progress.generation} of {progress.generations}",
            )
            layout.operator("frog.evolve_cancel", icon="CANCEL")
        else:
            row = layout.row(align=True)
            row.operator("frog.evolve_start", icon="PLAY").resume = False
            if progress.resumable or evolution.run_folder:
                row.operator("frog.evolve_start", text="Resume", icon="FORWARD").resume = True
        if progress.state:
            box = layout.box()
            wrapped_label(box, context, progress_line(progress))
            box.label(text=f"{progress.evaluations} evaluations, "
                      f"{progress.evaluations_per_s:.1f}/s, ETA {progress.eta_s:.0f} s")
            box.label(text=f"longest UI stall {progress.longest_stall_ms:.0f} ms,"
                      f" {progress.diverged} diverged")
            if progress.message:
                wrapped_label(box, context, progress.message)
        layout.prop(evolution, "run_folder", text="Folder")
        row = layout.row(align=True)
        row.operator("frog.bake", icon="KEYFRAME_HLT")
        row.operator("frog.clear_bake", icon="X")
        layout.operator("frog.render_animation", icon="RENDER_ANIMATION")
        layout.operator("frog.bake_comparison", icon="SEQ_SPLITVIEW")
        layout.operator_menu_enum("frog.load_example_run", "example", icon="FILE_FOLDER")


classes = (FROG_PT_evolution,)

register, unregister = bpy.utils.register_classes_factory(classes)
