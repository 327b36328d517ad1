"""The variation operators ESP and CoSyNE share, as ESP 3.0 defines them:
bounded Cauchy noise and the one-point and uniform crossovers of two genomes.

    delta = bounded_cauchy(rng, scale=0.3, limit=10.0, size=genome.shape)
    child_a, child_b = uniform_crossover(parent_a, parent_b, rng)
"""

from __future__ import annotations

import numpy as np

from ..model import portable_math


def bounded_cauchy(rng: np.random.Generator, scale: float, limit: float, size) -> np.ndarray:
    """Cauchy noise scale * tan(pi * (u - 0.5)), each |value| <= limit (ESP 3.0)."""
    delta = scale * portable_math.tan(np.pi * (rng.random(size) - 0.5))
    while True:
        redraw = np.abs(delta) > limit
        count = int(redraw.sum())
        if count == 0:
            return delta
        delta[redraw] = scale * portable_math.tan(np.pi * (rng.random(count) - 0.5))


def one_point_crossover(
    parent_a: np.ndarray, parent_b: np.ndarray, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Two children swapping the parents' tails after a random cut in 1..L-1 (ESP 3.0)."""
    cut = int(rng.integers(1, parent_a.shape[-1]))
    child_a = np.concatenate([parent_a[:cut], parent_b[cut:]])
    child_b = np.concatenate([parent_b[:cut], parent_a[cut:]])
    return child_a, child_b


def uniform_crossover(
    parent_a: np.ndarray, parent_b: np.ndarray, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Two children taking each weight from one parent or the other, with p = 1/2;
    the second child takes the weight the first did not."""
    from_a = rng.random(parent_a.shape) < 0.5
    return np.where(from_a, parent_a, parent_b), np.where(from_a, parent_b, parent_a)
