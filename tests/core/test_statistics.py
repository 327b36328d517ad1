"""The exact Mann-Whitney U test against published tables and an
independent count of the U distribution."""

import itertools
import math
from functools import cache

import numpy as np
import pytest

from frog_addon.experiment.statistics import mann_whitney_exact, midranks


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
