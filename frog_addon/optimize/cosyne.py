"""CoSyNE (Cooperative Synapse NeuroEvolution) with ESP's ask/tell interface.

Gomez, Schmidhuber & Miikkulainen (2008, JMLR 9): a population of m whole
networks, stored as an m x n matrix (n = the network's weights); each column is
a *weight subpopulation*. Every generation the networks (rows) are evaluated,
the top quarter breeds children that join the population, and then each
column is permuted on its own, so that a weight is tried in many networks
while the offspring of the best keep theirs intact. Fitness is a cost:
**lower is better**, as in esp.py.

  cosyne = Cosyne(CosyneSettings(n_subpopulations=20, genome_length=38), seed=1)
  generation = cosyne.ask()             # .genomes (N, H, L), ESP's neuron layout
  report = cosyne.tell(costs)           # base.GenerationReport
  cosyne.best_genome, cosyne.best_fitness

One generation, as CoSyNE 1.1's C++ code (Gomez 2007) does it by default:

1. ask(): the rows evaluated before (all but the newest children) are permuted
   column by column; row k of the population is network k. The first
   generation has population_size rows, later ones population_size + 2 *
   n_elite (the children).
2. tell(costs): rows sorted by cost (stable); all but the best
   population_size are removed; for each hidden neuron, elite row r (of the
   top quarter) mates with a better-ranked elite row (the best with any) and
   the two children's neurons are copies of the parents' (crossover "none",
   CoSyNE 1.1's default) or their one-point crossover; the children are
   appended as new rows; then every weight of the rows below the elite, the
   children included, gets Cauchy noise (alpha 0.3, |delta| <= 10) with
   probability mutation_probability.
3. Stagnation as ESP 3.0 (base.PhaseStagnation, 20 generations): burst
   mutation instead of breeding, every weight of every row is the best
   network's plus Cauchy noise of scale 0.05, and no row is permuted before
   its first evaluation.

Sharp edges:

- The state (state_dict / from_state_dict) is JSON metadata plus numpy arrays,
  the random generator included; a restored run continues bit-identically,
  also between ask() and tell(). Nothing is pickled.
- The genome of hidden neuron i is row i of a network's (H, L) genome, as for
  ESP, so the evaluator, run folders and the Ray backend treat CoSyNE's
  networks as they treat ESP's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import state
from .base import (
    Generation,
    GenerationReport,
    OptimizerSettings,
    PhaseStagnation,
    Tally,
    check_settings,
    checked_costs,
)
from .variation import bounded_cauchy, one_point_crossover

STATE_FORMAT = "frog_addon.cosyne"
STATE_VERSION = 1
CROSSOVERS = ("none", "one-point")


@dataclass(frozen=True)
class CosyneSettings(OptimizerSettings):
    """CoSyNE's parameters after the network's shape; defaults are CoSyNE
    1.1's (its main.cpp)."""

    population_size: int = 40
    """Networks kept after each selection, m (CoSyNE 1.1: 40)."""
    mutation_probability: float = 0.8
    """Chance that a weight below the elite gets Cauchy noise (CoSyNE 1.1: 0.8)."""
    mutation_scale: float = 0.3
    """Cauchy scale of that mutation (CoSyNE 1.1: 0.3)."""
    init_weight_range: float = 10.0
    """Initial weights uniform in [-range, range] (CoSyNE 1.1: 10)."""
    stagnation_generations: int = 20
    """Burst mutation when the phase best has stagnated this long (CoSyNE 1.1: 20)."""
    burst_scale: float = 0.05
    """Cauchy scale of burst mutation (CoSyNE 1.1: 0.05)."""
    cauchy_limit: float = 10.0
    """A Cauchy draw with |delta| above this is drawn again (CoSyNE 1.1: 10)."""
    crossover: str = "none"
    """"none": children copy their parents' neurons (CoSyNE 1.1's default), or "one-point"."""

    json_name = "CoSyNE settings"

    def __post_init__(self):
        super().__post_init__()
        check_settings(
            self,
            positive_integers=("population_size", "stagnation_generations"),
            at_least={"population_size": 4},
            probabilities=("mutation_probability",),
            positive=("mutation_scale", "init_weight_range", "burst_scale", "cauchy_limit"),
            choices={"crossover": CROSSOVERS},
        )
        if self.crossover == "one-point" and self.genome_length < 2:
            raise ValueError(
                "CosyneSettings: one-point crossover needs genomes of 2 weights or more"
            )

    @property
    def n_elite(self) -> int:
        """The top quarter: the parents, and spared by mutation."""
        return self.population_size // 4

    @property
    def networks_per_generation(self) -> int:
        """Networks per generation after the first (which has population_size)."""
        return self.population_size + 2 * self.n_elite


class Cosyne(Tally):
    """CoSyNE's whole state and the ask/tell loop (see module docstring)."""

    def __init__(self, settings: CosyneSettings, seed: int | np.random.Generator | None = None):
        self.settings = settings
        self.rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        limit = settings.init_weight_range
        shape = (settings.population_size, settings.n_subpopulations, settings.genome_length)
        self.population = self.rng.uniform(-limit, limit, shape)  # (rows, H, L)
        # Rows not evaluated yet (children, or all after a burst) are not permuted.
        self.fresh = np.ones(settings.population_size, dtype=bool)
        self.generation = 0
        self.evaluations = 0
        self.burst_mutations = 0
        self.best_fitness = math.inf
        self.best_genome = np.zeros((settings.n_subpopulations, settings.genome_length))
        self.phase = PhaseStagnation(settings.stagnation_generations)
        self._pending = False

    def ask(self) -> Generation:
        """Permute the weight subpopulations; this generation's networks are the rows."""
        if self._pending:
            raise RuntimeError(
                "Cosyne.ask() called twice: tell() the costs of the last ask() first"
            )
        old = np.flatnonzero(~self.fresh)
        if old.size > 1:
            columns = self.population.reshape(self.population.shape[0], -1)
            for column in range(columns.shape[1]):
                columns[old, column] = columns[self.rng.permutation(old), column]
        self._pending = True
        return self.pending

    @property
    def pending(self) -> Generation | None:
        """The generation asked for and not yet told, or None."""
        if not self._pending:
            return None
        return Generation(self.generation, None, self.population.copy())

    def tell(self, costs) -> GenerationReport:
        """Record the costs (N,) of the last ask()'s networks and breed the next generation."""
        if not self._pending:
            raise RuntimeError("Cosyne.tell() without a pending ask()")
        s = self.settings
        n = self.population.shape[0]
        costs = checked_costs(costs, n)
        best = int(np.argmin(costs))
        improved = bool(costs[best] < self.best_fitness)
        if improved:
            self.best_fitness = float(costs[best])
            self.best_genome = self.population[best].copy()
        burst = self.phase.stagnated(float(costs[best]))
        if burst:
            noise = bounded_cauchy(self.rng, s.burst_scale, s.cauchy_limit, self.population.shape)
            self.population = self.best_genome[None] + noise
            self.fresh = np.ones(n, dtype=bool)
            self.burst_mutations += 1
        else:
            self._breed(np.argsort(costs, kind="stable"))
        self._pending = False
        return self._count_told(costs, improved, burst)

    def _breed(self, order: np.ndarray) -> None:
        """Keep the best population_size rows, append the elite's children, mutate."""
        s = self.settings
        survivors = self.population[order[: s.population_size]]
        children = np.empty((2 * s.n_elite, s.n_subpopulations, s.genome_length))
        for neuron in range(s.n_subpopulations):
            for rank in range(s.n_elite):
                mate = int(self.rng.integers(s.n_elite if rank == 0 else rank))
                parent_a, parent_b = survivors[rank, neuron], survivors[mate, neuron]
                if s.crossover == "one-point":
                    parent_a, parent_b = one_point_crossover(parent_a, parent_b, self.rng)
                children[2 * rank, neuron] = parent_a
                children[2 * rank + 1, neuron] = parent_b
        population = np.concatenate([survivors, children])
        below_elite = population[s.n_elite :]
        mutate = self.rng.random(below_elite.shape) < s.mutation_probability
        noise = bounded_cauchy(self.rng, s.mutation_scale, s.cauchy_limit, int(mutate.sum()))
        below_elite[mutate] += noise
        self.population = population
        self.fresh = np.arange(population.shape[0]) >= s.population_size

    # -- state --------------------------------------------------------------

    def state_dict(self) -> tuple[dict, dict[str, np.ndarray]]:
        """The complete state, (JSON-able metadata, arrays for np.savez): the
        population, which rows are fresh, the best network."""
        meta = state.header(STATE_FORMAT, STATE_VERSION, self.settings) | {
            "generation": self.generation,
            "evaluations": self.evaluations,
            "burst_mutations": self.burst_mutations,
            "best_fitness": state.finite_or_none(self.best_fitness),
            "phase": self.phase.to_json(),
            "rng_state": state.rng_to_json(self.rng),
            "pending": self._pending,
        }
        arrays = {
            "population": self.population.copy(),
            "fresh": self.fresh.copy(),
            "best_genome": self.best_genome.copy(),
        }
        return meta, arrays

    @classmethod
    def from_state_dict(cls, meta: dict, arrays: dict) -> Cosyne:
        """Rebuild a Cosyne saved with state_dict(); raises ValueError naming what is wrong."""
        state.check_header(meta, "CoSyNE", STATE_FORMAT, (STATE_VERSION,))
        s = CosyneSettings.from_json(meta["settings"])
        cosyne = cls(s, seed=0)
        rows = sorted({s.population_size, s.networks_per_generation})
        expected = {
            "population": [(n, s.n_subpopulations, s.genome_length) for n in rows],
            "fresh": [(n,) for n in rows],
            "best_genome": [(s.n_subpopulations, s.genome_length)],
        }
        state.check_arrays("CoSyNE", arrays, expected)
        if len(arrays["fresh"]) != len(arrays["population"]):
            raise ValueError("CoSyNE state: 'fresh' and 'population' differ in rows")
        cosyne.population = np.array(arrays["population"], dtype=np.float64)
        cosyne.fresh = np.array(arrays["fresh"], dtype=bool)
        cosyne.best_genome = np.array(arrays["best_genome"], dtype=np.float64)
        cosyne.generation = int(meta["generation"])
        cosyne.evaluations = int(meta["evaluations"])
        cosyne.burst_mutations = int(meta["burst_mutations"])
        cosyne.best_fitness = state.float_or_inf(meta["best_fitness"])
        cosyne.phase.load_json(meta["phase"])
        cosyne.rng = state.rng_from_json(meta["rng_state"])
        cosyne._pending = bool(meta["pending"])
        return cosyne
