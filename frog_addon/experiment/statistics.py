"""Exact two-sample tests and effect sizes for the comparison of two control
modes (or two algorithms) over seeds.

    test = mann_whitney_exact(skeleton_fitness, muscle_fitness)
    test.u, test.p_two_sided         # U of the first sample, exact two-sided p
    fisher_exact(5, 15, 12, 8)       # two-sided p of a 2x2 table of counts
    bootstrap_interval(muscle, skeleton, cliffs_delta_batch)   # estimate, 95 % CI

The Mann-Whitney U test compares two independent samples by their ranks
(ties get mid-ranks). Its p-value here is exact: it counts, of all C(n + m, n)
ways to split the pooled ranks into samples of the sizes given (184,756 for
10 and 10, about 1.4e11 for 20 and 20), those whose U is at least as far from
its mean n m / 2 as the observed one (two-sided), so it holds for small
samples and with ties, where the normal approximation does not. The splits
are counted by their rank sums, not listed: twice a mid-rank is an integer,
and the number of n-subsets with each sum of doubled ranks is built one
pooled value at a time (a subset-sum count).

Fisher's exact test is exact the same way: the hypergeometric probabilities
of every table with the observed margins are integers over one common
denominator, and the two-sided p sums those no more probable than the
observed table, compared as integers (no tolerance needed).

Effect sizes: the difference in medians and Cliff's delta (P(a > b) -
P(a < b) over all pairs; -1..1), each with a percentile bootstrap interval:
each sample is resampled with replacement on its own, from a seeded
generator, so an interval regenerates to the last digit.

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


def fisher_exact(successes_first: int, failures_first: int, successes_second: int,
                 failures_second: int) -> float:
    """Fisher's exact two-sided p of the 2x2 table [[a, b], [c, d]]: rows the
    two samples, columns successes and failures."""
    table = (successes_first, failures_first, successes_second, failures_second)
    if any(int(count) != count or count < 0 for count in table):
        raise ValueError(f"a 2x2 table needs counts >= 0, got {table}")
    a, b, c, d = (int(count) for count in table)
    first, second, successes = a + b, c + d, a + c
    if first == 0 or second == 0:
        raise ValueError("both samples need at least one value")
    # C(first, x) C(second, successes - x): the numerators over C(n, successes)
    weights = {
        x: math.comb(first, x) * math.comb(second, successes - x)
        for x in range(max(0, successes - second), min(first, successes) + 1)
    }
    observed = weights[a]
    extreme = sum(weight for weight in weights.values() if weight <= observed)
    return extreme / math.comb(first + second, successes)


def median_difference_batch(first: np.ndarray, second: np.ndarray) -> np.ndarray:
    """Row-wise median(first) - median(second) of (R, n) and (R, m) samples."""
    return np.median(first, axis=1) - np.median(second, axis=1)


def cliffs_delta_batch(first: np.ndarray, second: np.ndarray) -> np.ndarray:
    """Row-wise Cliff's delta of (R, n) and (R, m) samples: the share of pairs
    with a > b minus the share with a < b."""
    return np.sign(first[:, :, None] - second[:, None, :]).mean(axis=(1, 2))


@dataclass(frozen=True)
class Interval:
    estimate: float
    """The statistic of the samples themselves."""
    low: float
    high: float
    level: float
    resamples: int


def bootstrap_interval(first, second, statistic, level: float = 0.95,
                       resamples: int = 10_000, seed: int = 0) -> Interval:
    """The statistic of `first` against `second` and its percentile bootstrap
    interval; `statistic(A, B)` maps (R, n) and (R, m) samples to (R,)."""
    first, second = np.asarray(first, dtype=float), np.asarray(second, dtype=float)
    if len(first) == 0 or len(second) == 0:
        raise ValueError("both samples need at least one value")
    if not 0 < level < 1:
        raise ValueError(f"the level must be between 0 and 1, got {level}")
    generator = np.random.default_rng(seed)
    picks_first = generator.integers(0, len(first), size=(resamples, len(first)))
    picks_second = generator.integers(0, len(second), size=(resamples, len(second)))
    values = statistic(first[picks_first], second[picks_second])
    tail = (1 - level) / 2
    low, high = np.quantile(values, [tail, 1 - tail])
    return Interval(
        estimate=float(statistic(first[None, :], second[None, :])[0]),
        low=float(low),
        high=float(high),
        level=level,
        resamples=resamples,
    )
