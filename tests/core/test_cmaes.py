"""CMA-ES through pycma: samples, the global random state, the replayed state."""

import numpy as np
import pytest

from frog_addon.optimize.cmaes import Cmaes, CmaesSettings


def test_population_is_pycmas_default_and_the_start_its_mean_zero():
    s = CmaesSettings(5, 10)
    assert s.networks_per_generation == 4 + int(3 * np.log(50)) == 15
    assert CmaesSettings(5, 10, population_size=30).networks_per_generation == 30
    genomes = Cmaes(s, seed=1).ask().genomes
    assert genomes.shape == (15, 5, 10)
    assert abs(genomes.mean()) < 0.2 and 0.8 < genomes.std() < 1.2  # N(0, sigma=1)


def test_numpys_global_random_state_is_left_alone():
    np.random.seed(123)
    expected = np.random.random(3)
    np.random.seed(123)
    cmaes = Cmaes(CmaesSettings(2, 3), seed=1)
    for _ in range(5):
        generation = cmaes.ask()
        cmaes.tell((generation.genomes**2).sum(axis=(1, 2)))
    np.testing.assert_array_equal(np.random.random(3), expected)


def test_a_state_that_replays_differently_is_refused():
    cmaes = Cmaes(CmaesSettings(2, 3), seed=1)
    for _ in range(3):
        generation = cmaes.ask()
        cmaes.tell((generation.genomes**2).sum(axis=(1, 2)))
    meta, arrays = cmaes.state_dict()
    with pytest.raises(ValueError, match="does not replay"):
        Cmaes.from_state_dict(meta, {**arrays, "mean": arrays["mean"] + 1e-12})
    with pytest.raises(ValueError, match="costs"):
        Cmaes.from_state_dict(meta, {**arrays, "costs": arrays["costs"][:2]})
