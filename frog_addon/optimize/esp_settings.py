"""ESP's settings (`EspSettings`): the paper's Table 2 as defaults, ESP 3.0's
further options, and the checks that refuse what ESP cannot run.

    EspSettings(n_subpopulations=20, genome_length=38)            # the paper's
    EspSettings.esp3(n_subpopulations=5, genome_length=14, network_inputs=7)
"""

from __future__ import annotations

from dataclasses import dataclass

from .base import OptimizerSettings, check_settings

CROSSOVERS = ("uniform", "one-point")

# The smallest subpopulation ESP can breed: its top quarter must hold at least
# one neuron, and that neuron's two children must land below it.
MIN_SUBPOP_SIZE = 4


@dataclass(frozen=True)
class EspSettings(OptimizerSettings):
    """ESP's parameters after the network's shape (OptimizerSettings: one
    subpopulation per hidden neuron); defaults are the paper's Table 2 and
    ESP 3.0. The defaults and bounds of every other settings class and of
    every user interface (RunSettings, CompareSettings, the CLI, the Blender
    properties) come from here."""

    subpop_size: int = 10
    """Neurons per subpopulation (Table 2: 10)."""
    trials_per_neuron: int = 10
    """Networks per neuron on average (Table 2: 10)."""
    stagnation_generations: int = 5
    """Burst mutation after this many generations without improvement (Table 2: 5)."""
    init_weight_range: float = 6.0
    """Initial weights uniform in [-init_weight_range, init_weight_range] (ESP 3.0: 6)."""
    mutation_probability: float = 0.4
    """Chance that a neuron below the elite gets one weight mutated (ESP 3.0: 0.4)."""
    mutation_scale: float = 0.3
    """Cauchy scale alpha of that mutation (ESP 3.0: 0.3)."""
    burst_scale: float = 0.3
    """Cauchy scale alpha of burst mutation (ESP 3.0: 0.3)."""
    cauchy_limit: float = 10.0
    """A Cauchy draw with |delta| above this is drawn again (ESP 3.0: 10)."""
    crossover: str = "uniform"
    """"uniform" (each weight from either parent) or "one-point" (ESP 3.0)."""
    children_join: bool = False
    """False: the two children of each elite neuron replace the two worst neurons
    at once (the paper's reading). True, as ESP 3.0: they join the subpopulation,
    all subpop_size + 2 * n_elite neurons are evaluated, and the worst 2 * n_elite
    are removed before the next breeding; mutation then spares the top half of
    the survivors (ranks below 2 * n_elite) instead of the elite only."""
    burst_keeps_best: bool = True
    """Burst mutation keeps one exact copy of the best network's neuron (paper)
    or perturbs every slot (ESP 3.0)."""
    stagnation_in_phase: bool = False
    """False: stagnation counts generations since the best network so far last
    improved. True, as ESP 3.0: it looks at the best network of the current
    phase (since the last burst mutation), burst mutation when that has not
    improved for stagnation_generations - 1 generations and the phase is at
    least stagnation_generations long."""
    lesion_test: bool = False
    """ESP 3.0's adding and removing of subpopulations (on in ESP 3.0 unless
    --dar; off in the paper's settings). When stagnation ends a phase whose
    best network is no better than the best of the phase before, the next
    generation is that network's lesion test: H networks, each the phase best
    with one hidden unit silenced. The unit whose loss costs least is removed
    (its subpopulation, and every neuron's weight from it) if that network's
    cost is at most cost + (1 - 0.8) * |cost| of the unlesioned one (ESP 3.0,
    maximising: at least 80 % of the fitness); otherwise a subpopulation of
    random neurons is added, every other neuron getting a weight of 1.0 from
    the new unit. Burst mutation follows either way. The network then has
    another number of hidden units than n_subpopulations (which is the first
    one); needs network_inputs."""
    network_inputs: int = 0
    """With lesion_test: the input weights (bias included) at the start of a
    neuron genome, NetworkShape.n_inputs, so that the weights from hidden unit
    j are at network_inputs + j (controller.py's layout)."""

    json_name = "ESP settings"

    def __post_init__(self):
        super().__post_init__()
        check_settings(
            self,
            positive_integers=("trials_per_neuron", "subpop_size", "stagnation_generations"),
            at_least={"subpop_size": MIN_SUBPOP_SIZE},
            probabilities=("mutation_probability",),
            positive=("init_weight_range", "mutation_scale", "burst_scale", "cauchy_limit"),
            choices={"crossover": CROSSOVERS},
        )
        if self.genome_length < 2 and self.crossover == "one-point":
            raise ValueError("EspSettings: one-point crossover needs genomes of 2 weights or more")
        if int(self.network_inputs) != self.network_inputs or self.network_inputs < 0:
            raise ValueError(
                f"EspSettings.network_inputs must be an integer >= 0, got {self.network_inputs!r}"
            )
        if self.lesion_test and not (
            1 <= self.network_inputs <= self.genome_length - self.n_subpopulations
        ):
            raise ValueError(
                "EspSettings.lesion_test needs network_inputs (the inputs of the network, "
                f"NetworkShape.n_inputs) in 1..{self.genome_length - self.n_subpopulations} "
                f"for genomes of {self.genome_length} weights and {self.n_subpopulations} "
                f"hidden units, got {self.network_inputs}"
            )

    @property
    def neurons_evaluated(self) -> int:
        """Neurons per subpopulation in an evaluated generation (after the first)."""
        return self.subpop_size + (2 * self.n_elite if self.children_join else 0)

    @property
    def networks_per_generation(self) -> int:
        """Networks per generation (after the first: with children_join, the
        first generation has only subpop_size neurons per subpopulation)."""
        return self.trials_per_neuron * self.neurons_evaluated

    @classmethod
    def esp3(
        cls, n_subpopulations: int, genome_length: int, network_inputs: int, **overrides
    ) -> EspSettings:
        """ESP 3.0's choices (its cart-pole defaults: 40 neurons, stagnation 20,
        the lesion test on: network_inputs is NetworkShape.n_inputs)."""
        values = dict(
            subpop_size=40,
            stagnation_generations=20,
            crossover="one-point",
            children_join=True,
            burst_keeps_best=False,
            stagnation_in_phase=True,
            lesion_test=True,
            network_inputs=network_inputs,
        )
        values.update(overrides)
        return cls(n_subpopulations=n_subpopulations, genome_length=genome_length, **values)

    @property
    def n_elite(self) -> int:
        """The top quarter of a subpopulation: kept, and the parents."""
        return max(1, self.subpop_size // 4)
