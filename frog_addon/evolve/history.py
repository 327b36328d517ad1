"""A run's per-generation history: one JSON-ready dict per generation,
kept in its checkpoint (run_folder.py), and what is read from it.

  entry = history_entry(report, result, seconds)   # after each generation
  history_fitness(history, "best_fitness_so_far")  # a column as floats
  unstable_model_message(history)                  # None, or why nothing was learned
"""

from __future__ import annotations

import math

import numpy as np

# A run in which at least this share of all simulations diverged has learned
# nothing: the model is unstable (see unstable_model_message).
UNSTABLE_DIVERGED_SHARE = 0.9


def _finite_or_none(value: float):
    return float(value) if math.isfinite(value) else None


def _float_or_inf(value) -> float:
    return math.inf if value is None else float(value)


def history_entry(report, result, seconds: float) -> dict:
    """One generation's entry: the optimizer's GenerationReport, the
    evaluation's EvaluationResult and the generation's wall time."""
    return {
        "generation": report.number,
        "evaluations": report.evaluations,
        "best_fitness": _finite_or_none(report.best_fitness),
        "mean_fitness": _finite_or_none(report.mean_fitness),
        "best_fitness_so_far": _finite_or_none(report.best_fitness_so_far),
        "n_diverged": result.n_diverged,
        "burst_mutation": report.burst_mutation,
        "seconds": seconds,
    }


def unstable_model_message(history: list[dict]) -> str | None:
    """What to tell the user when (nearly) every simulation of a run diverged, else None."""
    if not history:
        return None
    diverged = sum(entry["n_diverged"] for entry in history)
    total = history[-1]["evaluations"]
    best = history[-1]["best_fitness_so_far"]
    if best is not None and diverged < UNSTABLE_DIVERGED_SHARE * total:
        return None
    return (
        f"the model is unstable: {diverged} of {total} simulations diverged"
        + ("" if best is not None else " (all of them)")
        + "; check its masses and semi-axes (very light or thin bodies), muscle forces U, "
        "joint stiffness and damping, and the physics step (environment substeps), then "
        "start a new run (`python -m frog_addon validate` and docs/model.md help)"
    )


def history_fitness(history: list[dict], key: str) -> np.ndarray:
    """A history column as floats (None -> inf), for plots and summaries."""
    return np.array([_float_or_inf(entry[key]) for entry in history])
