"""Enforced SubPopulations (ESP) neuroevolution with an ask/tell interface.

ESP (Gomez & Miikkulainen) evolves *neurons*, not networks: hidden unit i of
the network comes from subpopulation i, a network is one neuron drawn from each
subpopulation, and a neuron's fitness is the mean fitness of the networks it
took part in. Fitness is a cost: **lower is better**, everywhere in this
module.

  esp = Esp(EspSettings(n_subpopulations=20, genome_length=shape.genome_length), seed=1)
  for _ in range(100):
      generation = esp.ask()                  # .neuron_indices (N, H), .genomes (N, H, L)
      report = esp.tell(evaluate(generation.genomes))   # costs (N,)
  esp.best_genome, esp.best_fitness           # best network seen, (H, L) and its cost

One generation, as in ESP 3.0 and the paper's Table 2 (every choice is argued
in docs/esp.md; the settings are esp_settings.EspSettings):

1. ask(): N = trials_per_neuron * subpop_size networks, each drawing one neuron
   per subpopulation uniformly with replacement, so each neuron takes part in
   trials_per_neuron networks on average.
2. tell(costs): a neuron's fitness is the mean cost of its networks; a neuron
   never drawn gets the worst value (+inf); NaN costs count as +inf.
3. If the best cost seen has not improved for ``stagnation_generations``
   generations in a row, *burst mutation*: subpopulation i is rebuilt from the
   best network's neuron i (kept as it is in slot 0) and subpop_size - 1 copies
   of it with Cauchy noise on every weight. Otherwise *recombination* in every
   subpopulation: sort by fitness; the top quarter (elite) is kept unchanged;
   each elite neuron mates with a better-ranked elite neuron (the best one with
   any elite neuron) by uniform crossover, and the two children replace the two
   worst neurons; then every neuron below the elite (the lower 75 %) gets, with
   probability mutation_probability, Cauchy noise on one randomly chosen
   weight.

With ``lesion_test`` (ESP 3.0's adding and removing of subpopulations, off in
the paper's settings): when stagnation ends a phase (the generations since the
last burst mutation) whose best network is no better than the phase before's,
the next ask() hands out that network's *lesion test*, H networks each with
one hidden unit silenced, and their tell() removes the unit whose loss costs
least (if the network keeps 80 % of its fitness) or adds a subpopulation, then
burst-mutates. H and the genome length L change with it; ask() always hands
out genomes of the current (H, L), best_genome keeps the size it was
evaluated with.

Sharp edges:

- tell() must follow ask(), once; ask() twice without tell() raises.
- The state (state_dict / from_state_dict) is JSON-able metadata plus numpy
  arrays, including the random generator's bit_generator.state, so a run saved
  and restored continues bit-identically, also between ask() and tell().
  Nothing is pickled.
- Cauchy noise is alpha * tan(pi * (u - 0.5)), drawn again where |delta| > 10,
  as in ESP 3.0.
"""

from __future__ import annotations

import math

import numpy as np

from . import state
from .base import Generation, GenerationReport, PhaseStagnation, Tally, checked_costs
from .esp_settings import EspSettings
from .variation import bounded_cauchy, one_point_crossover, uniform_crossover

STATE_FORMAT = "frog_addon.esp"
STATE_VERSION = 3
# Version 1 (before the ESP 3.0 options) and 2 (before the lesion test) read
# as version 3 with the options they lack at their defaults.
READABLE_VERSIONS = (1, 2, 3)

# ESP 3.0's LESION_THRESHOLD: a hidden unit may go if the network without it
# keeps this share of the fitness (see EspSettings.lesion_test).
LESION_THRESHOLD = 0.8
# ESP 3.0's Neuron::addConnection: the weight a neuron gets from a new unit.
NEW_CONNECTION_WEIGHT = 1.0


class Esp(Tally):
    """ESP's whole state and the ask/tell loop (see module docstring)."""

    def __init__(self, settings: EspSettings, seed: int | np.random.Generator | None = None):
        self.settings = settings
        self.rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        shape = (settings.n_subpopulations, settings.subpop_size, settings.genome_length)
        limit = settings.init_weight_range
        # (H, S, L); with children_join S grows to subpop_size + 2 * n_elite
        # after the first breeding; with lesion_test H (and L = the inputs + H
        # + the outputs) change when a subpopulation is added or removed.
        self.subpopulations = self.rng.uniform(-limit, limit, shape)
        self.generation = 0
        self.evaluations = 0
        self.stagnant_generations = 0
        self.burst_mutations = 0
        self.best_fitness = math.inf
        # The best network ever evaluated; with lesion_test it may have another
        # number of hidden units than the subpopulations now.
        self.best_genome = np.zeros((settings.n_subpopulations, settings.genome_length))
        self.best_neuron_indices = np.full(settings.n_subpopulations, -1, dtype=np.int64)
        self.phase = PhaseStagnation(settings.stagnation_generations)  # stagnation_in_phase
        # Fitness of every neuron in the last generation told, (H, S), indexed
        # as that generation's neuron_indices (before breeding reordered them).
        self.neuron_fitness = np.full(shape[:2], math.inf)
        self._pending: np.ndarray | None = None
        # lesion_test only (esp.py's module docstring, EspSettings.lesion_test):
        self.phase_best_fitness = math.inf  # the best network of this phase
        self.phase_best_genome = np.zeros(shape[::2])
        self.previous_phase_best = math.inf  # ESP 3.0's prevBest
        self.lesion_network: np.ndarray | None = None  # under the lesion test (next ask)
        self._pending_lesion = False
        # The network burst mutation centres on: best_genome, or (None) once a
        # subpopulation was added or removed, best_genome resized alike.
        self._centre: np.ndarray | None = None
        self.subpopulations_added = 0
        self.subpopulations_removed = 0

    @property
    def n_hidden(self) -> int:
        """Hidden units (subpopulations) now; n_subpopulations unless lesion_test changed it."""
        return self.subpopulations.shape[0]

    @property
    def genome_length(self) -> int:
        """Weights per neuron now (genome_length unless lesion_test changed the units)."""
        return self.subpopulations.shape[2]

    @property
    def burst_centre(self) -> np.ndarray:
        """The network (H, L) burst mutation rebuilds the subpopulations around."""
        return self.best_genome if self._centre is None else self._centre

    # -- the loop -----------------------------------------------------------

    def ask(self) -> Generation:
        """Draw this generation's networks (one neuron per subpopulation each),
        or hand out the lesion test's networks when one is due."""
        if self._pending is not None or self._pending_lesion:
            raise RuntimeError("Esp.ask() called twice: tell() the costs of the last ask() first")
        if self.lesion_network is not None:
            self._pending_lesion = True
            return self.pending
        s = self.settings
        size = self.subpopulations.shape[1]
        indices = self.rng.integers(0, size, size=(s.trials_per_neuron * size, self.n_hidden))
        self._pending = indices
        return self._generation(indices)

    def _generation(self, indices: np.ndarray) -> Generation:
        rows = np.arange(self.n_hidden)[None, :]
        return Generation(self.generation, indices.copy(), self.subpopulations[rows, indices])

    def lesioned_networks(self, genome: np.ndarray) -> np.ndarray:
        """(H, H, L): network i is `genome` with hidden unit i silenced, its
        weights and every weight from it zero. The outputs are then those of
        the network without unit i, to the bit (a zero weight adds 0.0), as
        ESP 3.0's lesioned unit, whose activation is 0."""
        n_in, n_hidden = self.settings.network_inputs, genome.shape[0]
        networks = np.repeat(genome[None], n_hidden, axis=0)
        units = np.arange(n_hidden)
        networks[units, units, :] = 0.0
        networks[units, :, n_in + units] = 0.0
        return networks

    @property
    def pending(self) -> Generation | None:
        """The generation asked for and not yet told, or None."""
        if self._pending_lesion:
            return Generation(self.generation, None, self.lesioned_networks(self.lesion_network))
        return None if self._pending is None else self._generation(self._pending)

    def tell(self, costs) -> GenerationReport:
        """Record the costs (N,) of the last ask()'s networks and breed the next generation."""
        if self._pending_lesion:
            return self._tell_lesion_test(costs)
        if self._pending is None:
            raise RuntimeError("Esp.tell() without a pending ask()")
        s = self.settings
        indices = self._pending
        costs = checked_costs(costs, indices.shape[0])

        self.neuron_fitness = self._neuron_fitness(indices, costs)
        best = int(np.argmin(costs))
        improved = bool(costs[best] < self.best_fitness)
        rows = np.arange(self.n_hidden)
        if improved:
            self.best_fitness = float(costs[best])
            self.best_genome = self.subpopulations[rows, indices[best]].copy()
            self.best_neuron_indices = indices[best].copy()
            self._centre = None
        if s.lesion_test and costs[best] < self.phase_best_fitness:
            self.phase_best_fitness = float(costs[best])
            self.phase_best_genome = self.subpopulations[rows, indices[best]].copy()

        burst = self._stagnated(float(costs[best]), improved)
        if burst and s.lesion_test and self.phase_best_fitness >= self.previous_phase_best:
            # ESP 3.0's handleStagnation: a phase no better than the one before
            # is followed by the lesion test, then a unit is added or removed and
            # burst mutation follows (in the lesion test's tell).
            self.lesion_network = self.phase_best_genome.copy()
            burst = False
        elif burst:
            if s.lesion_test:
                self.previous_phase_best = self.phase_best_fitness
                self._new_phase()
            self._burst_mutation()
            self.burst_mutations += 1
        else:
            self.subpopulations = np.stack([self._recombine(i) for i in range(self.n_hidden)])

        self._pending = None
        return self._count_told(costs, improved, burst)

    def _tell_lesion_test(self, costs) -> GenerationReport:
        """The lesion test's costs: remove the unit whose loss costs least, or
        add one; then burst mutation (EspSettings.lesion_test)."""
        networks = self.lesioned_networks(self.lesion_network)
        costs = checked_costs(costs, networks.shape[0])
        best = int(np.argmin(costs))
        improved = bool(costs[best] < self.best_fitness)
        if improved:  # a network evaluated like any other: it may be the best yet
            self.best_fitness = float(costs[best])
            self.best_genome = networks[best].copy()
            self.best_neuron_indices = np.full(self.n_hidden, -1, dtype=np.int64)
            self._centre = None
        unlesioned = self.phase_best_fitness
        allowed = unlesioned + (1.0 - LESION_THRESHOLD) * abs(unlesioned)
        if self.n_hidden > 1 and math.isfinite(unlesioned) and costs[best] <= allowed:
            self._remove_subpopulation(best)
        else:
            self._add_subpopulation()
        self._new_phase()
        self._burst_mutation()
        self.burst_mutations += 1
        self.lesion_network = None
        self._pending_lesion = False
        return self._count_told(costs, improved, True)

    def _new_phase(self) -> None:
        self.phase_best_fitness = math.inf
        self.phase_best_genome = np.zeros((self.n_hidden, self.genome_length))

    def _remove_subpopulation(self, unit: int) -> None:
        """ESP 3.0's removeSubPop: unit's subpopulation goes, and so does the
        weight from it in every neuron (and in the burst centre)."""
        column = self.settings.network_inputs + unit
        centre = self.burst_centre
        if unit < centre.shape[0]:  # a unit added since the centre was best has no row
            centre = np.delete(centre, unit, axis=0)
        self.subpopulations = np.delete(np.delete(self.subpopulations, unit, axis=0), column, 2)
        self._centre = np.delete(centre, column, axis=1)
        self.neuron_fitness = np.full(self.subpopulations.shape[:2], math.inf)
        self.subpopulations_removed += 1

    def _add_subpopulation(self) -> None:
        """ESP 3.0's addSubPop: every neuron (and the burst centre) gets a
        weight of 1.0 from the new unit; the new subpopulation is random, as
        many neurons as the others hold now (ESP 3.0 gives it subpop_size; an
        array keeps them equal), and burst mutation leaves it random."""
        column = self.settings.network_inputs + self.n_hidden
        limit = self.settings.init_weight_range
        grown = np.insert(self.subpopulations, column, NEW_CONNECTION_WEIGHT, axis=2)
        size, length = grown.shape[1], grown.shape[2]
        new = self.rng.uniform(-limit, limit, (1, size, length))
        self._centre = np.insert(self.burst_centre, column, NEW_CONNECTION_WEIGHT, axis=1)
        self.subpopulations = np.concatenate([grown, new])
        self.neuron_fitness = np.full(self.subpopulations.shape[:2], math.inf)
        self.subpopulations_added += 1

    def _stagnated(self, generation_best: float, improved: bool) -> bool:
        """Update the stagnation record; True when burst mutation is due (and reset it)."""
        s = self.settings
        if not s.stagnation_in_phase:
            self.stagnant_generations = 0 if improved else self.stagnant_generations + 1
            if self.stagnant_generations >= s.stagnation_generations:
                self.stagnant_generations = 0
                return True
            return False
        return self.phase.stagnated(generation_best)

    def _neuron_fitness(self, indices: np.ndarray, costs: np.ndarray) -> np.ndarray:
        shape = self.subpopulations.shape[:2]
        sums, counts = np.zeros(shape), np.zeros(shape)
        subpop = np.broadcast_to(np.arange(shape[0]), indices.shape)
        np.add.at(sums, (subpop, indices), costs[:, None])
        np.add.at(counts, (subpop, indices), 1.0)
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(counts > 0, sums / np.maximum(counts, 1.0), math.inf)

    def _recombine(self, i: int) -> np.ndarray:
        """Subpopulation i bred: elitist selection, crossover of the elite, Cauchy
        mutation of the rest."""
        s = self.settings
        length = self.genome_length
        order = np.argsort(self.neuron_fitness[i], kind="stable")
        n_elite = s.n_elite
        crossover = one_point_crossover if s.crossover == "one-point" else uniform_crossover
        if s.children_join:
            # ESP 3.0: the worst beyond subpop_size are removed, the children are appended.
            survivors = self.subpopulations[i][order[: s.subpop_size]]
            pop = np.concatenate([survivors, np.empty((2 * n_elite, length))])
            slots = [(s.subpop_size + 2 * r, s.subpop_size + 2 * r + 1) for r in range(n_elite)]
            first_mutated = 2 * n_elite
        else:
            pop = self.subpopulations[i][order]
            slots = [(s.subpop_size - 1 - 2 * r, s.subpop_size - 2 - 2 * r) for r in range(n_elite)]
            first_mutated = n_elite
        for rank in range(n_elite):
            # ESP 3.0's findMate: a better-ranked breeder; the best mates with any.
            mate = int(self.rng.integers(n_elite if rank == 0 else rank))
            child_a, child_b = crossover(pop[rank], pop[mate], self.rng)
            pop[slots[rank][0]] = child_a
            pop[slots[rank][1]] = child_b
        for rank in range(first_mutated, pop.shape[0]):
            if self.rng.random() < s.mutation_probability:
                weight = int(self.rng.integers(length))
                noise = bounded_cauchy(self.rng, s.mutation_scale, s.cauchy_limit, 1)
                pop[rank, weight] += noise[0]
        return pop

    def _burst_mutation(self) -> None:
        """Rebuild every subpopulation around the burst centre's neuron (a
        subpopulation just added, which the centre lacks, stays random)."""
        s = self.settings
        size = self.subpopulations.shape[1]
        centre = self.burst_centre
        rows = centre.shape[0]
        kept = 1 if s.burst_keeps_best else 0
        noise = bounded_cauchy(
            self.rng, s.burst_scale, s.cauchy_limit, (rows, size - kept, self.genome_length)
        )
        self.subpopulations[:rows, :kept] = centre[:, None, :]
        self.subpopulations[:rows, kept:] = centre[:, None, :] + noise

    # -- state --------------------------------------------------------------

    def state_dict(self) -> tuple[dict, dict[str, np.ndarray]]:
        """The complete state, (JSON-able metadata, arrays for np.savez): the
        subpopulations and the neurons' fitness, the best network, the pending
        generation, the lesion test's record."""
        meta = state.header(STATE_FORMAT, STATE_VERSION, self.settings) | {
            "generation": self.generation,
            "evaluations": self.evaluations,
            "stagnant_generations": self.stagnant_generations,
            "burst_mutations": self.burst_mutations,
            "best_fitness": state.finite_or_none(self.best_fitness),
            "phase": self.phase.to_json(),
            "rng_state": state.rng_to_json(self.rng),
            "pending": self._pending is not None,
        }
        arrays = {
            "subpopulations": self.subpopulations.copy(),
            "best_genome": self.best_genome.copy(),
            "best_neuron_indices": self.best_neuron_indices.copy(),
            "neuron_fitness": self.neuron_fitness.copy(),
        }
        if self._pending is not None:
            arrays["pending_neuron_indices"] = self._pending.copy()
        if self.settings.lesion_test:
            meta["lesion"] = {
                "phase_best_fitness": state.finite_or_none(self.phase_best_fitness),
                "previous_phase_best": state.finite_or_none(self.previous_phase_best),
                "pending": self._pending_lesion,
                "added": self.subpopulations_added,
                "removed": self.subpopulations_removed,
            }
            arrays["phase_best_genome"] = self.phase_best_genome.copy()
            if self.lesion_network is not None:
                arrays["lesion_network"] = self.lesion_network.copy()
            if self._centre is not None:
                arrays["burst_centre"] = self._centre.copy()
        return meta, arrays

    @classmethod
    def from_state_dict(cls, meta: dict, arrays: dict) -> Esp:
        """Rebuild an Esp saved with state_dict(); raises ValueError naming what is wrong."""
        state.check_header(meta, "ESP", STATE_FORMAT, READABLE_VERSIONS, article="an")
        settings = EspSettings.from_json(meta["settings"])
        esp = cls(settings, seed=0)
        s = settings
        h, length = s.n_subpopulations, s.genome_length
        if s.lesion_test:
            # Units added or removed: each changes H and L alike.
            subpopulations = arrays.get("subpopulations")
            h = int(np.shape(subpopulations)[0]) if np.ndim(subpopulations) == 3 else 0
            length = s.genome_length + h - s.n_subpopulations
            if h < 1:
                raise ValueError("ESP state array 'subpopulations' must be (H, S, L), H >= 1")
        # With children_join a subpopulation holds subpop_size neurons before
        # the first breeding and subpop_size + 2 * n_elite after it.
        sizes = sorted({s.subpop_size, s.neurons_evaluated})
        best_shapes = [(h, length)]
        if s.lesion_test:  # the best network may have another size than the subpopulations
            best = np.shape(arrays.get("best_genome"))
            if len(best) == 2 and best[0] >= 1:
                best_shapes = [(best[0], s.genome_length + best[0] - s.n_subpopulations)]
        expected = {
            "subpopulations": [(h, n, length) for n in sizes],
            "best_genome": best_shapes,
            "best_neuron_indices": [(best_shapes[0][0],)],
            "neuron_fitness": [(h, n) for n in sizes],
        }
        if meta["pending"]:
            expected["pending_neuron_indices"] = [(s.trials_per_neuron * n, h) for n in sizes]
        lesion = meta.get("lesion") if s.lesion_test else None
        if s.lesion_test:
            if not isinstance(lesion, dict):
                raise ValueError("ESP state with lesion_test lacks its 'lesion' record")
            expected["phase_best_genome"] = [(h, length)]
            if lesion["pending"] or "lesion_network" in arrays:
                expected["lesion_network"] = [(h, length)]
            if "burst_centre" in arrays:  # rows for the units it had (not those added since)
                expected["burst_centre"] = [(rows, length) for rows in range(h + 1)]
        state.check_arrays("ESP", arrays, expected)
        esp.subpopulations = np.array(arrays["subpopulations"], dtype=np.float64)
        esp.best_genome = np.array(arrays["best_genome"], dtype=np.float64)
        esp.best_neuron_indices = np.array(arrays["best_neuron_indices"], dtype=np.int64)
        esp.neuron_fitness = np.array(arrays["neuron_fitness"], dtype=np.float64)
        if meta["pending"]:
            esp._pending = np.array(arrays["pending_neuron_indices"], dtype=np.int64)
        esp.generation = int(meta["generation"])
        esp.evaluations = int(meta["evaluations"])
        esp.stagnant_generations = int(meta["stagnant_generations"])
        esp.burst_mutations = int(meta["burst_mutations"])
        esp.best_fitness = state.float_or_inf(meta["best_fitness"])
        if "phase" in meta:  # version 2
            esp.phase.load_json(meta["phase"])
        if lesion is not None:
            esp.phase_best_fitness = state.float_or_inf(lesion["phase_best_fitness"])
            esp.previous_phase_best = state.float_or_inf(lesion["previous_phase_best"])
            esp._pending_lesion = bool(lesion["pending"])
            esp.subpopulations_added = int(lesion["added"])
            esp.subpopulations_removed = int(lesion["removed"])
            esp.phase_best_genome = np.array(arrays["phase_best_genome"], dtype=np.float64)
            if "lesion_network" in arrays:
                esp.lesion_network = np.array(arrays["lesion_network"], dtype=np.float64)
            if "burst_centre" in arrays:
                esp._centre = np.array(arrays["burst_centre"], dtype=np.float64)
        esp.rng = state.rng_from_json(meta["rng_state"])
        return esp


