"""What every optimizer shares, none of it about the frog: the ask/tell/state
interface (`Optimizer`), the generation ask() hands out (`Generation`) and the
report tell() returns (`GenerationReport`), the settings' common start and
checks (`OptimizerSettings`, `check_settings`), the told costs checked and
counted (`checked_costs`, `Tally`) and ESP 3.0's and CoSyNE's stagnation test
(`PhaseStagnation`); the exact JSON form of a state is `state`'s.

    optimizer = Esp(settings, seed=1)           # or Cosyne, Cmaes: an Optimizer
    generation = optimizer.ask()                # Generation: .genomes (N, H, L)
    report = optimizer.tell(costs)              # GenerationReport; lower is better
    meta, arrays = optimizer.state_dict()       # JSON-able dict and numpy arrays
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import ClassVar, Protocol, Self

import numpy as np

from ..model.json_records import dataclass_from_json
from .state import finite_or_none, float_or_inf


@dataclass(frozen=True)
class Generation:
    """The networks ask() hands out, (N, H, L) neuron genomes; for ESP neuron i
    of network n is subpopulations[i, neuron_indices[n, i]]."""

    number: int
    neuron_indices: np.ndarray | None  # (N, H) int64; None for the other algorithms
    genomes: np.ndarray  # (N, H, L) float64


@dataclass(frozen=True)
class GenerationReport:
    """What tell() learned from a generation (costs: lower is better)."""

    number: int
    evaluations: int
    """Networks evaluated so far, this generation included."""
    best_fitness: float
    """Lowest cost of this generation."""
    mean_fitness: float
    """Mean of this generation's finite costs (nan if none is finite)."""
    n_worst: int
    """Networks with a non-finite cost (diverged simulations, for instance)."""
    best_fitness_so_far: float
    improved: bool
    burst_mutation: bool
    """Burst mutation rebuilt the subpopulations after this generation."""


@dataclass(frozen=True)
class OptimizerSettings:
    """What every optimizer's settings start with: the shape of the networks
    it hands out as neuron genomes (H, L), and their exact JSON form."""

    n_subpopulations: int
    """Hidden neurons, the rows H of a network's genome (for ESP, one
    subpopulation each)."""
    genome_length: int
    """Weights per hidden neuron, L (controller.NetworkShape.genome_length)."""

    json_name: ClassVar[str] = "optimizer settings"
    """What a JSON problem calls these settings ("ESP settings.subpop_size: ...")."""

    def __post_init__(self):
        check_settings(self, positive_integers=("n_subpopulations", "genome_length"))

    def to_json(self) -> dict:
        return asdict(self)

    @classmethod
    def from_json(cls, data: dict) -> Self:
        return dataclass_from_json(cls, data, cls.json_name)


def check_settings(
    settings,
    positive_integers=(),
    at_least: dict[str, int] | None = None,
    probabilities=(),
    positive=(),
    choices: dict[str, tuple] | None = None,
) -> None:
    """ValueError naming the first field of `settings` out of its range, in
    this order: the positive integers, the integers `at_least` their minimum,
    the probabilities in [0, 1], the numbers > 0, the `choices`."""
    what = type(settings).__name__
    for name in positive_integers:
        value = getattr(settings, name)
        if int(value) != value or value < 1:
            raise ValueError(f"{what}.{name} must be a positive integer, got {value!r}")
    for name, least in (at_least or {}).items():
        value = getattr(settings, name)
        if value < least:
            raise ValueError(f"{what}.{name} must be at least {least}, got {value}")
    for name in probabilities:
        value = getattr(settings, name)
        if not 0.0 <= value <= 1.0:
            raise ValueError(f"{what}.{name} must be in [0, 1], got {value}")
    for name in positive:
        value = getattr(settings, name)
        if not value > 0:
            raise ValueError(f"{what}.{name} must be > 0, got {value}")
    for name, options in (choices or {}).items():
        value = getattr(settings, name)
        if value not in options:
            raise ValueError(f"{what}.{name} must be one of {options}, got {value!r}")


def checked_costs(costs, n: int) -> np.ndarray:
    """The costs told for n networks as float64 (n,), NaN made +inf (the worst);
    ValueError unless there is one per network."""
    costs = np.asarray(costs, dtype=np.float64).reshape(-1)
    if costs.shape != (n,):
        raise ValueError(f"tell() needs one cost per network, {n}, got {costs.size}")
    return np.where(np.isnan(costs), math.inf, costs)


class Tally:
    """The counts every optimizer keeps, advanced once per told generation:
    the generation's number, the networks evaluated, the best cost seen."""

    generation: int
    evaluations: int
    best_fitness: float

    def _count_told(self, costs: np.ndarray, improved: bool, burst: bool) -> GenerationReport:
        """Count a told generation's networks (costs, NaN already +inf) and go
        on to the next generation; the told one's report."""
        self.evaluations += costs.size
        finite = costs[np.isfinite(costs)]
        report = GenerationReport(
            number=self.generation,
            evaluations=self.evaluations,
            best_fitness=float(costs.min()),
            mean_fitness=float(finite.mean()) if finite.size else math.nan,
            n_worst=int(costs.size - finite.size),
            best_fitness_so_far=self.best_fitness,
            improved=improved,
            burst_mutation=burst,
        )
        self.generation += 1
        return report


class PhaseStagnation:
    """ESP 3.0's and CoSyNE's stagnation test (their perfQ): a phase starts at
    each burst mutation; after each generation the phase's best cost is
    recorded, and stagnation is when it has not improved over the last
    ``window - 1`` generations of a phase at least ``window`` long."""

    def __init__(self, window: int):
        self.window = window
        self.best = math.inf
        self.history: list[float] = []  # the phase best after each generation, newest first

    def stagnated(self, generation_best: float) -> bool:
        """Record a generation's best cost; True (and a new phase) at stagnation."""
        self.best = min(self.best, generation_best)
        self.history.insert(0, self.best)
        del self.history[self.window :]
        if len(self.history) == self.window and self.best >= self.history[-1]:
            self.best, self.history = math.inf, []
            return True
        return False

    def to_json(self) -> dict:
        return {
            "best": finite_or_none(self.best),
            "history": [finite_or_none(value) for value in self.history],
        }

    def load_json(self, data: dict) -> None:
        self.best = float_or_inf(data["best"])
        self.history = [float_or_inf(value) for value in data["history"]]


class Optimizer(Protocol):
    """The interface of ESP, CoSyNE and CMA-ES (pycma's OOOptimizer's ask and
    tell): tell() follows each ask() once, with one cost per network; the
    state restores bit-identically, also between ask() and tell()."""

    def ask(self) -> Generation: ...

    def tell(self, costs) -> GenerationReport: ...

    def state_dict(self) -> tuple[dict, dict[str, np.ndarray]]: ...
