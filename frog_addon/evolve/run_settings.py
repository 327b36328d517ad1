"""The settings of a run: what it evolves and how (RunSettings), each
user-facing one declared once on its field (model/schema.py), from which the
Blender properties and the command line take their defaults and help."""

from __future__ import annotations

from dataclasses import dataclass

from ..model.json_records import dataclass_from_json
from ..model.schema import setting
from ..model.spec import CONTROL_MODES
from ..optimize.algorithms import ALGORITHMS, make_optimizer
from ..optimize.esp_settings import MIN_SUBPOP_SIZE, EspSettings


@dataclass(frozen=True)
class RunSettings:
    """What a run evolves and how; defaults are the paper's (Tables 1 and 2),
    ESP's taken from EspSettings. A setting ESP would refuse is refused here,
    before any run folder is made."""

    mode: str = "muscle"
    """"muscle" (outputs are muscle activations) or "skeleton" (joint servo targets)."""
    algorithm: str = "esp"
    """"esp" (the paper's), "cosyne" or "cmaes" (algorithms.py); the ESP settings
    below apply to ESP only."""
    symmetric: bool = True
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
        option="--subpop-size")
    trials_per_neuron: int = setting(
        EspSettings.trials_per_neuron, "Trials per Neuron",
        "ESP: networks each neuron takes part in on average per generation", low=1,
        option="--trials")
    stagnation_generations: int = setting(
        EspSettings.stagnation_generations, "Burst After",
        "ESP: generations without improvement before a burst mutation", low=1,
        option="--stagnation")
    lesion_test: bool = EspSettings.lesion_test
    """ESP 3.0's adding and removing of hidden units (EspSettings.lesion_test; off
    in the paper's settings): n_hidden is then the first network's size."""

    def __post_init__(self):
        if self.mode not in CONTROL_MODES:
            raise ValueError(
                f"RunSettings.mode must be {' or '.join(map(repr, CONTROL_MODES))}, "
                f"got {self.mode!r}"
            )
        if self.algorithm not in ALGORITHMS:
            raise ValueError(
                f"RunSettings.algorithm must be one of {ALGORITHMS}, got {self.algorithm!r}"
            )
        for name in ("n_hidden", "generations", "subpop_size", "trials_per_neuron"):
            value = getattr(self, name)
            if isinstance(value, bool) or int(value) != value or value < 1:
                raise ValueError(f"RunSettings.{name} must be a positive integer, got {value!r}")
        if isinstance(self.seed, bool) or int(self.seed) != self.seed or self.seed < 0:
            raise ValueError(f"RunSettings.seed must be an integer >= 0, got {self.seed!r}")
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
