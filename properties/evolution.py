"""Evolution settings (``Scene.frog_jump.evolution``, saved in the .blend) and
the live progress of a run (``WindowManager.frog_progress``: not saved, it
belongs to this session of Blender)."""

import bpy
from bpy.props import BoolProperty, FloatProperty, IntProperty, StringProperty

from ..frog_addon.evolve.run_settings import RunSettings, SessionSettings
from ..frog_addon.model.schema import setting_of
from .from_schema import enum_property, int_property
from .registration import pointer_registration

# The settings class and field of each of the panel's properties that has one.
EVOLUTION_FIELDS = {
    "algorithm": (RunSettings, "algorithm"), "generations": (RunSettings, "generations"),
    "subpop_size": (RunSettings, "subpop_size"),
    "trials_per_neuron": (RunSettings, "trials_per_neuron"),
    "hidden_units": (RunSettings, "n_hidden"),
    "stagnation": (RunSettings, "stagnation_generations"), "seed": (RunSettings, "seed"),
    "threads": (SessionSettings, "threads"), "preview_every": (SessionSettings, "preview_every"),
}
# Those of them that are RunSettings': property -> field.
RUN_FIELDS = {name: field for name, (owner, field) in EVOLUTION_FIELDS.items()
              if owner is RunSettings}


def used_by(evolution, name: str) -> bool:
    """Whether the chosen algorithm uses the setting `name` of `evolution`
    (FrogEvolutionSettings): its record's `algorithm`, where it has one, is the
    chosen one (ESP's subpopulations, trials and burst are ESP's only)."""
    field = RUN_FIELDS.get(name)
    return field is None or setting_of(RunSettings, field).algorithm in ("", evolution.algorithm)


class FrogEvolutionSettings(bpy.types.PropertyGroup):
    """A run's settings (RunSettings: the defaults are the paper's Table 2)
    and this session's (SessionSettings), each derived from its field."""

    algorithm: enum_property(RunSettings, "algorithm")
    # the command line's Ray cluster is no choice here (docs/ray.md)
    backend: enum_property(SessionSettings, "backend", only=("local", "warp"))
    generations: int_property(RunSettings, "generations")
    subpop_size: int_property(RunSettings, "subpop_size")
    trials_per_neuron: int_property(RunSettings, "trials_per_neuron")
    hidden_units: int_property(RunSettings, "n_hidden")
    stagnation: int_property(RunSettings, "stagnation_generations")
    seed: int_property(RunSettings, "seed")
    threads: int_property(SessionSettings, "threads")
    preview_every: int_property(SessionSettings, "preview_every")
    run_folder: StringProperty(
        name="Run Folder", subtype="DIR_PATH", default="",
        description="Folder of the last run (next to the .blend, or in the extension's user"
        " folder for an unsaved file)",
    )
    fps_mode: enum_property(SessionSettings, "fps_mode")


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

register, unregister = pointer_registration(
    classes, "WindowManager", "frog_progress", lambda: bpy.props.PointerProperty(type=FrogProgress))
