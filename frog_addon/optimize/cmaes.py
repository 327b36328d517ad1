"""CMA-ES (pycma) behind ESP's ask/tell interface: the black-box baseline.

The search is pycma's CMAEvolutionStrategy (Hansen), not written here; this
module only hands its samples out as neuron genomes (N, H, L) in ESP's layout
and keeps a state that can be saved without pickle. Fitness is a cost:
**lower is better**, as in esp.py.

  cmaes = Cmaes(CmaesSettings(n_subpopulations=20, genome_length=38), seed=1)
  generation = cmaes.ask()              # .genomes (N, H, L)
  report = cmaes.tell(costs)            # base.GenerationReport

Settings: the mean starts at 0 (all weights), step size initial_sigma, and
pycma's default population 4 + floor(3 ln n) for n weights unless
population_size is given. pycma's termination criteria are not applied: a run
lasts as many generations as its caller asks for.

Sharp edges:

- pycma's state is a web of Python objects that only pickle could save. The
  state here is instead the seed and every generation's costs (JSON + .npz);
  from_state_dict() rebuilds the strategy by replaying those generations
  through pycma, which is deterministic: its normal draws come from our own
  numpy Generator (pycma's ``randn`` option; numpy's global random state is
  never touched), so the replay asks for the same samples and ends in the same
  state, bit for bit. The saved mean is compared after the replay, so a pycma
  or numpy version that replays differently is refused rather than resumed
  into another run. The replay costs one pycma iteration per saved generation
  (seconds for the frog's thousands of weights).
- A non-finite cost (a diverged simulation) is given to pycma as the
  generation's worst finite cost plus 1, which keeps the ranking pycma uses.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import cma
import numpy as np

from . import state
from .base import (
    Generation,
    GenerationReport,
    OptimizerSettings,
    Tally,
    check_settings,
    checked_costs,
)

STATE_FORMAT = "frog_addon.cmaes"  # algorithms.CMAES_STATE_FORMAT
STATE_VERSION = 1


@dataclass(frozen=True)
class CmaesSettings(OptimizerSettings):
    """CMA-ES's parameters after the network's shape (pycma's defaults but
    for the start)."""

    initial_sigma: float = 1.0
    """pycma's initial step size; the mean starts at 0."""
    population_size: int = 0
    """Networks per generation; 0 for pycma's default 4 + floor(3 ln n)."""

    json_name = "CMA-ES settings"

    def __post_init__(self):
        super().__post_init__()
        if int(self.population_size) != self.population_size or self.population_size < 0:
            raise ValueError(
                "CmaesSettings.population_size must be 0 (pycma's default) or a positive "
                f"integer, got {self.population_size!r}"
            )
        check_settings(self, positive=("initial_sigma",))

    @property
    def dimension(self) -> int:
        return self.n_subpopulations * self.genome_length

    @property
    def networks_per_generation(self) -> int:
        return self.population_size or 4 + int(3 * math.log(self.dimension))


class Cmaes(Tally):
    """pycma's CMA-ES with the ask/tell interface of esp.Esp (see module docstring)."""

    def __init__(self, settings: CmaesSettings, seed: int = 0):
        if not isinstance(seed, int | np.integer):
            raise TypeError(f"Cmaes needs an integer seed (it is saved), got {seed!r}")
        self.settings = settings
        self.seed = int(seed)
        self._rng = np.random.default_rng(self.seed)
        options = {
            "popsize": settings.networks_per_generation,
            "randn": self._randn,
            "seed": np.nan,  # pycma leaves numpy's global random state alone
            "verbose": -9,
            "verb_log": 0,
            "verb_disp": 0,
        }
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # pycma's notes about unused options
            self._strategy = cma.CMAEvolutionStrategy(
                np.zeros(settings.dimension), settings.initial_sigma, options
            )
        self.generation = 0
        self.evaluations = 0
        self.best_fitness = math.inf
        self.best_genome = np.zeros((settings.n_subpopulations, settings.genome_length))
        self.costs: list[np.ndarray] = []  # every generation's costs, for the replay
        self._pending: np.ndarray | None = None

    def _randn(self, *shape) -> np.ndarray:
        return self._rng.standard_normal(shape)

    def ask(self) -> Generation:
        """pycma's samples for this generation, as neuron genomes."""
        if self._pending is not None:
            raise RuntimeError("Cmaes.ask() called twice: tell() the costs of the last ask() first")
        self._pending = np.array(self._strategy.ask())
        return self.pending

    @property
    def pending(self) -> Generation | None:
        """The generation asked for and not yet told, or None."""
        if self._pending is None:
            return None
        s = self.settings
        genomes = self._pending.reshape(-1, s.n_subpopulations, s.genome_length)
        return Generation(self.generation, None, genomes.copy())

    def tell(self, costs) -> GenerationReport:
        """Record the costs (N,) of the last ask()'s networks; pycma updates."""
        if self._pending is None:
            raise RuntimeError("Cmaes.tell() without a pending ask()")
        n = self._pending.shape[0]
        costs = checked_costs(costs, n)
        finite = costs[np.isfinite(costs)]
        worst = float(finite.max()) + 1.0 if finite.size else 1.0
        self._strategy.tell(
            list(self._pending), np.where(np.isfinite(costs), costs, worst).tolist()
        )
        best = int(np.argmin(costs))
        improved = bool(costs[best] < self.best_fitness)
        if improved:
            self.best_fitness = float(costs[best])
            self.best_genome = self.pending.genomes[best].copy()
        self.costs.append(costs.copy())
        self._pending = None
        return self._count_told(costs, improved, False)

    # -- state --------------------------------------------------------------

    def state_dict(self) -> tuple[dict, dict[str, np.ndarray]]:
        """(JSON-able metadata, arrays): the seed and every generation's costs."""
        s = self.settings
        meta = state.header(STATE_FORMAT, STATE_VERSION, s) | {
            "seed": self.seed,
            "generation": self.generation,
            "best_fitness": state.finite_or_none(self.best_fitness),
            "pending": self._pending is not None,
            "pycma_version": cma.__version__,
        }
        costs = np.array(self.costs).reshape(self.generation, s.networks_per_generation)
        arrays = {
            "costs": costs,
            "best_genome": self.best_genome.copy(),
            "mean": np.array(self._strategy.mean, dtype=np.float64),
        }
        return meta, arrays

    @classmethod
    def from_state_dict(cls, meta: dict, arrays: dict) -> Cmaes:
        """Replay a saved run through pycma; ValueError names what is wrong."""
        state.check_header(meta, "CMA-ES", STATE_FORMAT, (STATE_VERSION,))
        settings = CmaesSettings.from_json(meta["settings"])
        expected = {
            "costs": [(int(meta["generation"]), settings.networks_per_generation)],
            "best_genome": [(settings.n_subpopulations, settings.genome_length)],
            "mean": [(settings.dimension,)],
        }
        state.check_arrays("CMA-ES", arrays, expected)
        cmaes = cls(settings, seed=int(meta["seed"]))
        for costs in np.asarray(arrays["costs"], dtype=np.float64):
            cmaes.ask()
            cmaes.tell(costs)
        if not np.array_equal(cmaes._strategy.mean, arrays["mean"]):
            raise ValueError(
                f"the CMA-ES state (saved with pycma {meta.get('pycma_version')}) does not "
                f"replay to the same search state with pycma {cma.__version__}; resume it "
                "with the pycma version it was saved with"
            )
        cmaes.best_fitness = state.float_or_inf(meta["best_fitness"])
        cmaes.best_genome = np.array(arrays["best_genome"], dtype=np.float64)
        if meta["pending"]:
            cmaes.ask()
        return cmaes
