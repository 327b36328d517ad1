"""The settings of a run: what it evolves and how (RunSettings), and how
this session carries it out (SessionSettings), each user-facing one declared
once on its field (model/schema.py), from which validation, the Blender
properties and the command line take their defaults, ranges and help."""

from __future__ import annotations

from dataclasses import dataclass

from ..model.json_records import dataclass_from_json
from ..model.schema import first_problem, same_setting, setting
from ..model.spec import FrogSpec
from ..optimize.algorithms import ALGORITHMS, make_optimizer
from ..optimize.esp_settings import MIN_SUBPOP_SIZE, EspSettings

ALGORITHM_CHOICES = (
    ("esp", "ESP", "Enforced SubPopulations, the paper's method"),
    ("cosyne", "CoSyNE", "Cooperative Synapse NeuroEvolution (Gomez et al. 2008), with its"
     " published settings"),
    ("cmaes", "CMA-ES", "CMA-ES from pycma (bundled with the extension), with its default"
     " settings: the black-box baseline"),
)
assert tuple(item[0] for item in ALGORITHM_CHOICES) == ALGORITHMS


@dataclass(frozen=True)
class RunSettings:
    """What a run evolves and how; defaults are the paper's (Tables 1 and 2),
    ESP's taken from EspSettings. A setting its record or ESP would refuse is
    refused here, before any run folder is made."""

    mode: str = same_setting(FrogSpec, "control_mode")
    """"muscle" (outputs are muscle activations) or "skeleton" (joint servo targets)."""
    algorithm: str = setting(
        "esp", "Algorithm", "Evolution algorithm (ESP's options apply to ESP only)",
        choices=ALGORITHM_CHOICES, option="--algorithm")
    symmetric: bool = same_setting(FrogSpec, "symmetric")
    """One output drives an actuator and its mirror partner; one side's joints are inputs."""
    n_hidden: int = setting(20, "Hidden Units", "Hidden (recurrent) units of the network",
                            low=1, option="--hidden")
    generations: int = setting(100, "Generations", "Generations to evolve", low=1,
                               option="--generations")
    seed: int = setting(1, "Seed", "Random seed: the same seed gives the same run", low=0,
                        option="--seed")
    subpop_size: int = setting(
        EspSettings.subpop_size, "Neurons per Subpopulation",
        "ESP: neurons in each hidden unit's subpopulation", low=MIN_SUBPOP_SIZE,
        option="--subpop-size", algorithm="esp")
    trials_per_neuron: int = setting(
        EspSettings.trials_per_neuron, "Trials per Neuron",
        "ESP: networks each neuron takes part in on average per generation", low=1,
        option="--trials", algorithm="esp")
    stagnation_generations: int = setting(
        EspSettings.stagnation_generations, "Burst After",
        "ESP: generations without improvement before a burst mutation", low=1,
        option="--stagnation", algorithm="esp")
    lesion_test: bool = setting(
        EspSettings.lesion_test, "Lesion Test", "ESP 3.0's adding and removing of hidden units"
        " (off in the paper's settings): the hidden units are then the first network's",
        option="--lesion-test", algorithm="esp")

    def __post_init__(self):
        problem = first_problem(self)
        if problem is not None:
            raise ValueError(problem)
        if self.algorithm == "esp":  # ESP's own checks; the genome length is the model's
            EspSettings(self.n_hidden, 1, **self._esp_options())
        elif self.lesion_test:
            raise ValueError(
                f"RunSettings.lesion_test is an ESP option; the algorithm is {self.algorithm!r}"
            )

    def _esp_options(self) -> dict:
        return {
            "subpop_size": self.subpop_size,
            "trials_per_neuron": self.trials_per_neuron,
            "stagnation_generations": self.stagnation_generations,
        }

    def make_optimizer(self, genome_length: int, network_inputs: int = 0):
        """This run's algorithm at generation 0 (algorithms.make_optimizer);
        network_inputs (NetworkShape.n_inputs) is needed for lesion_test."""
        options = self._esp_options()
        if self.lesion_test:
            options.update(lesion_test=True, network_inputs=network_inputs)
        return make_optimizer(self.algorithm, self.n_hidden, genome_length, self.seed, **options)

    @classmethod
    def from_json(cls, data: dict) -> RunSettings:
        return dataclass_from_json(cls, data, "run settings")


BACKEND_CHOICES = (
    ("local", "CPU", "This computer's cores (MuJoCo): the same seed gives the same bits"),
    ("ray", "Ray Cluster", "The cores of a Ray cluster (docs/ray.md): the same bits as local"),
    ("warp", "GPU (MuJoCo Warp)", "An NVIDIA GPU through MuJoCo Warp, float32: close to the"
     " CPU's fitnesses, not equal. Needs warp-lang and mujoco-warp, an optional install that"
     " the extension does not bundle (make setup-gpu; docs/engine.md)"),
)


@dataclass(frozen=True)
class SessionSettings:
    """How this session carries a run out: not saved with the run, and never
    changing what it evolves (but the GPU's float32 fitnesses). The Blender
    panel's previews and bake, the command line's threads and backend."""

    threads: int = setting(0, "Threads", "Simulation threads; 0: all cores (never changes"
                           " results)", low=0, option="--threads")
    backend: str = setting("local", "Simulate On", "Where the networks are simulated",
                           choices=BACKEND_CHOICES, option="--backend")
    preview_every: int = setting(
        10, "Preview Every", "Replay and bake the best frog so far every this many generations"
        " (0: only at the end)", low=0)
    fps_mode: str = setting(
        "SET_60", "Frame Rate", "How baked frames map to the scene's frames", choices=(
            ("SET_60", "Set Scene to 60 fps", "One key per control step (1/60 s)"),
            ("RESAMPLE", "Keep Scene's fps", "Resample the motion to the scene's frame rate"),
        ))

    def __post_init__(self):
        problem = first_problem(self)
        if problem is not None:
            raise ValueError(problem)
