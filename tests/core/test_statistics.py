"""The exact Mann-Whitney U test against published tables and an
independent count of the U distribution."""

import itertools
import math
from functools import cache

import numpy as np
import pytest

from frog_addon.experiment.statistics import (
    bootstrap_interval,
    cliffs_delta_batch,
    fisher_exact,
    mann_whitney_exact,
    median_difference_batch,
    midranks,
)


@cache
def u_count(u: int, n: int, m: int) -> int:
    """Splits of 1..n+m (no ties) whose first sample has U = u: the classic
    recurrence, on the largest value going to either sample."""
    if u < 0:
        return 0
    if n == 0 or m == 0:
        return int(u == 0)
    return u_count(u - m, n - 1, m) + u_count(u, n, m - 1)


def reference_p(u: float, n: int, m: int) -> float:
    centre = n * m / 2
    extreme = sum(u_count(k, n, m) for k in range(n * m + 1) if abs(k - centre) >= abs(u - centre))
    return extreme / math.comb(n + m, n)


def test_complete_separation_of_ten_and_ten():
    test = mann_whitney_exact(np.arange(10.0), np.arange(10.0) + 100)
    assert test.u == 0.0 and test.splits == 184_756
    assert test.p_two_sided == 2 / 184_756


def test_the_published_value_for_five_and_five():
    # tables: n1 = n2 = 5, U = 2 gives P(U <= 2) = 0.0159, two-sided 0.0317
    test = mann_whitney_exact([1, 2, 3, 4, 7], [5, 6, 8, 9, 10])
    assert test.u == 2.0  # 7 > 5 and 7 > 6
    assert test.p_two_sided == pytest.approx(0.0317, abs=1e-4)


def test_random_samples_match_the_independent_count():
    rng = np.random.default_rng(11)
    for n, m in ((3, 4), (6, 6), (10, 10), (7, 9), (20, 20), (20, 13), (40, 40)):
        first, second = rng.normal(size=n), rng.normal(0.5, size=m)
        test = mann_whitney_exact(first, second)
        assert test.p_two_sided == pytest.approx(reference_p(test.u, n, m), rel=1e-12)
        swapped = mann_whitney_exact(second, first)
        assert swapped.u == n * m - test.u
        assert swapped.p_two_sided == pytest.approx(test.p_two_sided, rel=1e-12)


def test_ties_share_their_mid_rank():
    np.testing.assert_array_equal(midranks([5, 1, 5, 3, 5]), [4, 1, 4, 2, 4])
    test = mann_whitney_exact([1, 1, 2], [1, 2, 2])
    # pairs first > second: 2 > 1 twice; ties count 1/2: 1 = 1 twice, 2 = 2 twice
    assert test.u == 3.0
    assert test.p_two_sided == 1.0  # U at its mean: nothing is less extreme


def test_bad_samples_are_refused():
    with pytest.raises(ValueError, match="at least one"):
        mann_whitney_exact([], [1.0])
    with pytest.raises(ValueError, match="finite"):
        mann_whitney_exact([np.inf], [1.0])
    with pytest.raises(ValueError, match="too many"):
        mann_whitney_exact(np.arange(101.0), np.arange(100.0))


def test_tied_samples_match_every_split_listed():
    # ties (integer step counts repeat): the counted distribution against
    # the splits listed one by one
    rng = np.random.default_rng(3)
    for n, m in ((4, 5), (6, 6), (5, 8)):
        first, second = rng.integers(0, 4, n), rng.integers(1, 5, m)
        test = mann_whitney_exact(first, second)
        pooled = np.concatenate([first, second]).astype(float)
        ranks = midranks(pooled)
        centre, offset = n * m / 2, n * (n + 1) / 2
        observed = ranks[:n].sum() - offset
        extreme = sum(
            abs(ranks[list(chosen)].sum() - offset - centre) >= abs(observed - centre) - 1e-9
            for chosen in itertools.combinations(range(n + m), n)
        )
        assert test.u == observed
        assert test.p_two_sided == extreme / math.comb(n + m, n)


# --- Fisher's exact test and the effect sizes


def reference_fisher(a: int, b: int, c: int, d: int) -> float:
    """Two-sided Fisher p by listing every table with the margins, in floats."""
    def probability(x):
        return (math.comb(a + b, x) * math.comb(c + d, a + c - x)) / math.comb(a + b + c + d, a + c)
    observed = probability(a)
    tables = range(max(0, a + c - (c + d)), min(a + b, a + c) + 1)
    return sum(p for p in map(probability, tables) if p <= observed * (1 + 1e-12))


def test_fisher_against_the_tea_tasting_and_published_values():
    assert fisher_exact(3, 1, 1, 3) == pytest.approx(34 / 70)  # Fisher's lady tasting tea
    # R: fisher.test(matrix(c(1, 11, 9, 3), 2))$p.value = 0.002759456
    assert fisher_exact(1, 9, 11, 3) == pytest.approx(0.002759456, abs=5e-10)
    assert fisher_exact(5, 5, 5, 5) == 1.0
    assert fisher_exact(10, 0, 0, 10) == 2 / math.comb(20, 10)


@pytest.mark.parametrize("table", list(itertools.product(range(5), range(4), range(5), range(3))))
def test_fisher_equals_the_listed_tables(table):
    if table[0] + table[1] == 0 or table[2] + table[3] == 0:
        with pytest.raises(ValueError):
            fisher_exact(*table)
    else:
        assert fisher_exact(*table) == pytest.approx(reference_fisher(*table), rel=1e-12)


def test_fisher_refuses_what_is_not_a_table_of_counts():
    with pytest.raises(ValueError, match="counts"):
        fisher_exact(1, -1, 2, 3)
    with pytest.raises(ValueError, match="counts"):
        fisher_exact(1.5, 1, 2, 3)


def test_cliffs_delta_counts_the_pairs():
    def delta(first, second):
        return cliffs_delta_batch(np.array([first], float), np.array([second], float))[0]
    assert delta([1, 2, 3], [1, 2, 3]) == 0.0
    assert delta([10, 11], [1, 2, 3]) == 1.0
    assert delta([1, 2, 3], [10, 11]) == -1.0
    # pairs: 4>1 4>2 4=4; 0<1 0<2 0<4 -> (2 - 3) / 6
    assert delta([4, 0], [1, 2, 4]) == pytest.approx(-1 / 6)


def test_the_bootstrap_interval_resamples_each_sample_on_its_own():
    first, second = [3.0, 1.0, 4.0, 1.0, 5.0, 9.0], [2.0, 6.0, 5.0, 3.0]
    interval = bootstrap_interval(first, second, median_difference_batch, resamples=500, seed=7)
    assert interval.estimate == np.median(first) - np.median(second)
    # the same draws, one resample at a time
    generator = np.random.default_rng(7)
    picks_first = generator.integers(0, 6, size=(500, 6))
    picks_second = generator.integers(0, 4, size=(500, 4))
    values = [np.median(np.array(first)[i]) - np.median(np.array(second)[j])
              for i, j in zip(picks_first, picks_second, strict=True)]
    assert (interval.low, interval.high) == tuple(np.quantile(values, [0.025, 0.975]))
    assert interval == bootstrap_interval(first, second, median_difference_batch,
                                          resamples=500, seed=7)


def test_separated_samples_give_an_interval_clear_of_zero():
    interval = bootstrap_interval(np.arange(10.0), np.arange(10.0) + 100, cliffs_delta_batch)
    assert interval.estimate == -1.0 and interval.high == -1.0
    overlapping = bootstrap_interval(np.arange(10.0), np.arange(10.0) + 0.5, cliffs_delta_batch)
    assert overlapping.low < 0 < overlapping.high
