"""Exact two-sample tests for the comparison of two control modes over seeds.

    test = mann_whitney_exact(skeleton_fitness, muscle_fitness)
    test.u, test.p_two_sided         # U of the first sample, exact two-sided p

The Mann-Whitney U test compares two independent samples by their ranks
(ties get mid-ranks). Its p-value here is exact: it counts, of all C(n + m, n)
ways to split the pooled ranks into samples of the sizes given (184,756 for
10 and 10, about 1.4e11 for 20 and 20), those whose U is at least as far from
its mean n m / 2 as the observed one (two-sided), so it holds for small
samples and with ties, where the normal approximation does not. The splits
are counted by their rank sums, not listed: twice a mid-rank is an integer,
and the number of n-subsets with each sum of doubled ranks is built one
pooled value at a time (a subset-sum count).

Sharp edge: the counts are exact integers (64-bit up to 2**62 splits,
Python's beyond, slower); samples of more than `MAX_VALUES` values together
are refused rather than approximated.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

MAX_VALUES = 200
# U's are multiples of 1/2; this absorbs the rounding of mid-rank sums
TOLERANCE = 1e-9


@dataclass(frozen=True)
class MannWhitney:
    u: float
    """U of the first sample: pairs (a, b) with a > b, ties counting 1/2."""
    n_first: int
    n_second: int
    p_two_sided: float
    splits: int
    """How many splits of the pooled ranks the exact distribution counts."""


def midranks(values) -> np.ndarray:
    """Ranks 1..N of `values`, tied values sharing the mean of their ranks."""
    values = np.asarray(values, dtype=float)
    order = np.argsort(values, kind="stable")
    ranks = np.empty(len(values))
    sorted_values = values[order]
    start = 0
    while start < len(values):
        stop = start
        while stop + 1 < len(values) and sorted_values[stop + 1] == sorted_values[start]:
            stop += 1
        ranks[order[start : stop + 1]] = 0.5 * (start + stop) + 1.0
        start = stop + 1
    return ranks


def mann_whitney_exact(first, second) -> MannWhitney:
    """The exact two-sided Mann-Whitney U test of `first` against `second`."""
    first, second = np.asarray(first, dtype=float), np.asarray(second, dtype=float)
    n, m = len(first), len(second)
    if n == 0 or m == 0:
        raise ValueError("both samples need at least one value")
    if not (np.isfinite(first).all() and np.isfinite(second).all()):
        raise ValueError("the samples must be finite numbers")
    splits = math.comb(n + m, n)
    if n + m > MAX_VALUES:
        raise ValueError(f"{n + m} values are too many to count their splits exactly")
    ranks = midranks(np.concatenate([first, second]))
    offset = n * (n + 1) / 2
    observed = ranks[:n].sum() - offset
    doubled = np.rint(2 * ranks).astype(np.int64)
    counts = _subset_sum_counts(doubled, n, splits)  # [s]: n-subsets of doubled rank sum s
    u_all = np.arange(counts.size) / 2 - offset
    centre = n * m / 2
    extreme = np.abs(u_all - centre) >= abs(observed - centre) - TOLERANCE
    return MannWhitney(
        u=float(observed),
        n_first=n,
        n_second=m,
        p_two_sided=float(int(counts[extreme].sum()) / splits),
        splits=splits,
    )


def _subset_sum_counts(values: np.ndarray, size: int, subsets: int) -> np.ndarray:
    """counts[s]: how many subsets of `size` of the non-negative integers
    `values` (positions distinct) sum to s, for s = 0 .. values.sum();
    `subsets`, C(len(values), size), bounds every count."""
    total = int(values.sum())
    dtype = np.int64 if subsets <= 2**62 else object  # object: Python's exact ints
    counts = np.zeros((size + 1, total + 1), dtype=dtype)
    counts[0, 0] = 1
    for taken, value in enumerate(values.tolist(), 1):
        # from the largest subset down, so each value joins a subset once
        for k in range(min(taken, size), 0, -1):
            counts[k, value:] += counts[k - 1, : total + 1 - value]
    return counts[size]
