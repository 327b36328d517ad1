"""The evolution algorithms a run can use, behind one ask/tell interface.

Every algorithm here hands out networks as neuron genomes (N, H, L) in ESP's
layout (controller.py), takes their costs (lower is better), and saves its
state as JSON metadata plus numpy arrays that restore it bit-identically, so
the evaluator, run folders, checkpoints, the Ray backend and Blender treat
them alike:

  optimizer = make_optimizer("cosyne", n_hidden=20, genome_length=38, seed=1)
  generation = optimizer.ask(); optimizer.tell(costs)
  meta, arrays = optimizer.state_dict(); optimizer_from_state_dict(meta, arrays)

- "esp": Enforced SubPopulations, the paper's method (esp.py, docs/esp.md);
- "cosyne": Cooperative Synapse NeuroEvolution, Gomez et al. 2008 (cosyne.py);
- "cmaes": CMA-ES from pycma, the black-box baseline (cmaes.py).
"""

from __future__ import annotations

from . import cosyne, esp
from .cosyne import Cosyne, CosyneSettings
from .esp import Esp, EspSettings

ALGORITHMS = ("esp", "cosyne", "cmaes")
ALGORITHM_NAMES = {"esp": "ESP", "cosyne": "CoSyNE", "cmaes": "CMA-ES"}
CMAES_STATE_FORMAT = "frog_addon.cmaes"  # cmaes.STATE_FORMAT, known before pycma is imported


def _cmaes():
    """The cmaes module; pycma is imported only for a CMA-ES run (the Blender
    extension bundles it; the core's other users may lack it)."""
    try:
        from . import cmaes
    except ImportError as error:
        raise ValueError(
            f"CMA-ES needs the pycma package (`cma`), which is missing here ({error})"
        ) from None
    return cmaes


def algorithm_of(optimizer) -> str:
    """The ALGORITHMS name of an optimizer that make_optimizer or
    optimizer_from_state_dict made."""
    if isinstance(optimizer, Esp):
        return "esp"
    if isinstance(optimizer, Cosyne):
        return "cosyne"
    return "cmaes"  # cmaes.Cmaes, the only other (its module is imported only for it)


def make_optimizer(algorithm: str, n_hidden: int, genome_length: int, seed: int, **esp_options):
    """A new optimizer; esp_options (subpop_size, ...) are EspSettings fields
    and apply to ESP only, the others use their published defaults."""
    if algorithm == "esp":
        return Esp(EspSettings(n_hidden, genome_length, **esp_options), seed=seed)
    if algorithm == "cosyne":
        return Cosyne(CosyneSettings(n_hidden, genome_length), seed=seed)
    if algorithm == "cmaes":
        cmaes = _cmaes()
        return cmaes.Cmaes(cmaes.CmaesSettings(n_hidden, genome_length), seed=seed)
    raise ValueError(f"unknown algorithm {algorithm!r}; choose one of {ALGORITHMS}")


def optimizer_from_state_dict(meta: dict, arrays: dict):
    """The optimizer (Esp, Cosyne or cmaes.Cmaes) a state_dict() came from;
    ValueError names what is wrong."""
    state_format = meta.get("format")
    if state_format == esp.STATE_FORMAT:
        return Esp.from_state_dict(meta, arrays)
    if state_format == cosyne.STATE_FORMAT:
        return Cosyne.from_state_dict(meta, arrays)
    if state_format == CMAES_STATE_FORMAT:
        return _cmaes().Cmaes.from_state_dict(meta, arrays)
    raise ValueError(f"not the state of a known algorithm (format {state_format!r})")
