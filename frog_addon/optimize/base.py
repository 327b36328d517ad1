"""What every optimizer shares, none of it about the frog: the ask/tell/state
interface (`Optimizer`), the generation ask() hands out (`Generation`) and the
report tell() returns (`GenerationReport`), ESP 3.0's and CoSyNE's stagnation
test (`PhaseStagnation`), and the exact JSON state helpers (the random
generator's state, infinities as null, the arrays' shapes checked).

    optimizer = Esp(settings, seed=1)           # or Cosyne, Cmaes: an Optimizer
    generation = optimizer.ask()                # Generation: .genomes (N, H, L)
    report = optimizer.tell(costs)              # GenerationReport; lower is better
    meta, arrays = optimizer.state_dict()       # JSON-able dict and numpy arrays
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

# Bit generators a saved state may name; anything else is refused rather than
# looked up by name in numpy.
_BIT_GENERATORS = {
    name: getattr(np.random, name) for name in ("PCG64", "PCG64DXSM", "MT19937", "Philox", "SFC64")
}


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


def generation_report(
    number: int,
    evaluations: int,
    costs: np.ndarray,
    best_so_far: float,
    improved: bool,
    burst_mutation: bool,
) -> GenerationReport:
    """The report of a told generation whose costs (NaN already +inf) are given."""
    finite = costs[np.isfinite(costs)]
    return GenerationReport(
        number=number,
        evaluations=evaluations,
        best_fitness=float(costs.min()),
        mean_fitness=float(finite.mean()) if finite.size else math.nan,
        n_worst=int(costs.size - finite.size),
        best_fitness_so_far=best_so_far,
        improved=improved,
        burst_mutation=burst_mutation,
    )


def check_state_arrays(what: str, arrays: dict, expected: dict[str, list[tuple]]) -> None:
    """ValueError unless each named array is there with one of its allowed shapes."""
    for name, shapes in expected.items():
        if name not in arrays:
            raise ValueError(f"{what} state lacks the array {name!r}")
        if tuple(np.shape(arrays[name])) not in shapes:
            raise ValueError(
                f"{what} state array {name!r} has shape {np.shape(arrays[name])}, "
                f"want {' or '.join(map(str, shapes))}"
            )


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


def finite_or_none(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def float_or_inf(value) -> float:
    return math.inf if value is None else float(value)


def json_rng_state(state: dict) -> dict:
    """bit_generator.state with numpy scalars and arrays made JSON-able."""

    def plain(value):
        if isinstance(value, dict):
            return {key: plain(item) for key, item in value.items()}
        if isinstance(value, np.ndarray):
            return {"__ndarray__": value.tolist(), "dtype": str(value.dtype)}
        if isinstance(value, np.integer):
            return int(value)
        return value

    return plain(state)


def rng_from_state(state: dict) -> np.random.Generator:
    def restore(value):
        if isinstance(value, dict):
            if "__ndarray__" in value:
                return np.array(value["__ndarray__"], dtype=value["dtype"])
            return {key: restore(item) for key, item in value.items()}
        return value

    name = state.get("bit_generator")
    if name not in _BIT_GENERATORS:
        raise ValueError(f"the state names an unknown bit generator {name!r}")
    bit_generator = _BIT_GENERATORS[name]()
    bit_generator.state = restore(state)
    return np.random.Generator(bit_generator)
