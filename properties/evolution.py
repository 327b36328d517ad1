"""Evolution settings (``Scene.frog_jump.evolution``, saved in the .blend) and
the live progress of a run (``WindowManager.frog_progress``: not saved, it
belongs to this session of Blender)."""

import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, StringProperty

from ..frog_addon.evolve.run_settings import RunSettings
from .from_schema import int_property

# The core's defaults (the paper's Table 2) and bounds, so that the UI offers
# only what the engine accepts.
DEFAULTS = RunSettings()


class FrogEvolutionSettings(bpy.types.PropertyGroup):
    """ESP's settings; the defaults are the paper's Table 2."""

    algorithm: EnumProperty(
        name="Algorithm",
        items=(
            ("esp", "ESP", "Enforced SubPopulations, the paper's method (the settings below)"),
            ("cosyne", "CoSyNE", "Cooperative Synapse NeuroEvolution (Gomez et al. 2008),"
             " with its published settings; the ESP settings below do not apply"),
            ("cmaes", "CMA-ES", "CMA-ES from pycma (bundled with the extension), with its"
             " default settings: the black-box baseline; the ESP settings below do not apply"),
        ),
        default=DEFAULTS.algorithm,
        description="Evolution algorithm",
    )
    backend: EnumProperty(
        name="Simulate On",
        items=(
            ("local", "CPU", "This computer's cores (MuJoCo): the same seed gives the same bits"),
            ("warp", "GPU (MuJoCo Warp)", "An NVIDIA GPU through MuJoCo Warp, float32: close to"
             " the CPU's fitnesses, not equal. Needs warp-lang and mujoco-warp importable in"
             " Blender's Python, which the extension does not bundle (docs/engine.md)"),
        ),
        default="local",
        description="Where the networks are simulated",
    )
    generations: int_property(RunSettings, "generations")
    subpop_size: int_property(RunSettings, "subpop_size")
    trials_per_neuron: int_property(RunSettings, "trials_per_neuron")
    hidden_units: int_property(RunSettings, "n_hidden")
    stagnation: int_property(RunSettings, "stagnation_generations")
    seed: int_property(RunSettings, "seed")
    threads: IntProperty(name="Threads", default=0, soft_min=0,
                         description="Simulation threads; 0 = all cores (never changes results)")
    preview_every: IntProperty(
        name="Preview Every", default=10, soft_min=0,
        description="Replay and bake the best frog so far every this many generations"
        " (0: only at the end)",
    )
    run_folder: StringProperty(
        name="Run Folder", subtype="DIR_PATH", default="",
        description="Folder of the last run (next to the .blend, or in the extension's user"
        " folder for an unsaved file)",
    )
    fps_mode: EnumProperty(
        name="Frame Rate",
        items=(
            ("SET_60", "Set Scene to 60 fps", "One key per control step (1/60 s)"),
            ("RESAMPLE", "Keep Scene's fps", "Resample the motion to the scene's frame rate"),
        ),
        default="SET_60",
        description="How baked frames map to the scene's frames",
    )


class FrogProgress(bpy.types.PropertyGroup):
    """What the panel shows of the run in progress."""

    state: StringProperty(name="State", default="")
    generation: IntProperty(name="Generation", default=0)
    generations: IntProperty(name="Generations", default=0)
    evaluations: IntProperty(name="Evaluations", default=0)
    best_fitness: FloatProperty(name="Best Fitness", default=0.0,
                                description="Summed head-to-light distance (m); lower is better")
    has_best: BoolProperty(
        name="Has Best", default=False,
        description="Whether best_fitness holds a score: off before the first generation and"
        " while every simulation has diverged",
    )
    mean_fitness: FloatProperty(name="Mean Fitness", default=0.0)
    evaluations_per_s: FloatProperty(name="Evaluations/s", default=0.0)
    eta_s: FloatProperty(name="ETA", default=0.0, subtype="TIME_ABSOLUTE", unit="TIME_ABSOLUTE")
    diverged: IntProperty(name="Diverged", default=0)
    longest_stall_ms: FloatProperty(
        name="Longest UI Stall", default=0.0,
        description="The longest delay of the add-on's own timer while the run went on (ms)",
    )
    message: StringProperty(name="Message", default="")
    resumable: BoolProperty(name="Resumable", default=False)


classes = (FrogEvolutionSettings, FrogProgress)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    bpy.types.WindowManager.frog_progress = bpy.props.PointerProperty(type=FrogProgress)


def unregister():
    del bpy.types.WindowManager.frog_progress
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
