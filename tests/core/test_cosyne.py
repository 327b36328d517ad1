"""CoSyNE: CoSyNE 1.1's defaults, permutation, breeding, mutation, burst."""

import numpy as np

from frog_addon.optimize.cosyne import Cosyne, CosyneSettings


def costs_of(generation):
    return ((generation.genomes - 1.0) ** 2).sum(axis=(1, 2))


def test_defaults_are_cosyne_1_1s():
    s = CosyneSettings(5, 10)
    assert (s.population_size, s.mutation_probability, s.mutation_scale) == (40, 0.8, 0.3)
    assert (s.init_weight_range, s.stagnation_generations, s.burst_scale) == (10.0, 20, 0.05)
    assert s.crossover == "none" and s.n_elite == 10 and s.networks_per_generation == 60


def test_the_first_generation_is_the_initial_population_unpermuted():
    cosyne = Cosyne(CosyneSettings(3, 4), seed=1)
    population = cosyne.population.copy()
    assert np.abs(population).max() <= 10 and np.abs(population).max() > 9
    np.testing.assert_array_equal(cosyne.ask().genomes, population)


def first_generation_told(settings, seed):
    """A Cosyne that has been told its first generation's costs, that
    generation and its costs."""
    cosyne = Cosyne(settings, seed=seed)
    generation = cosyne.ask()
    costs = costs_of(generation)
    cosyne.tell(costs)
    return cosyne, generation, costs


def test_survivors_are_the_best_rows_children_copy_elite_neurons_and_the_elite_is_unmutated():
    cosyne, generation, costs = first_generation_told(
        CosyneSettings(3, 4, mutation_probability=0.0), seed=2
    )
    order = np.argsort(costs, kind="stable")
    assert cosyne.population.shape == (60, 3, 4)
    np.testing.assert_array_equal(cosyne.population[:40], generation.genomes[order[:40]])
    elite = generation.genomes[order[:10]]
    for child in cosyne.population[40:]:
        for neuron in range(3):
            assert any(np.array_equal(child[neuron], parent[neuron]) for parent in elite)
    np.testing.assert_array_equal(cosyne.fresh, np.arange(60) >= 40)


def test_mutation_touches_weights_below_the_elite_with_its_probability():
    cosyne, generation, costs = first_generation_told(
        CosyneSettings(4, 6, mutation_probability=0.5), seed=3
    )
    survivors = generation.genomes[np.argsort(costs, kind="stable")[:40]]
    changed = cosyne.population[:40] != survivors
    assert not changed[:10].any()
    assert 0.4 < changed[10:].mean() < 0.6


def test_ask_permutes_each_weight_column_of_the_evaluated_rows_only():
    cosyne = Cosyne(CosyneSettings(3, 4), seed=4)
    cosyne.tell(costs_of(cosyne.ask()))
    before = cosyne.population.copy()
    after = cosyne.ask().genomes
    np.testing.assert_array_equal(after[40:], before[40:])  # the children keep their networks
    old_before, old_after = before[:40].reshape(40, -1), after[:40].reshape(40, -1)
    for column in range(12):
        np.testing.assert_array_equal(np.sort(old_after[:, column]), np.sort(old_before[:, column]))
    moved = (old_after != old_before).mean(axis=0)
    assert moved.min() > 0.8  # every column shuffled (a fixed point now and then)
    assert len({tuple(np.argsort(old_after[:, c])) for c in range(12)}) == 12  # independently


def test_stagnation_bursts_around_the_best_network_and_nothing_is_permuted_after():
    cosyne = Cosyne(CosyneSettings(3, 4, stagnation_generations=3), seed=5)
    reports = []
    for _ in range(3):
        generation = cosyne.ask()
        reports.append(cosyne.tell(np.full(generation.genomes.shape[0], 7.0)))
    assert [r.burst_mutation for r in reports] == [False, False, True]
    noise = cosyne.population - cosyne.best_genome[None]
    assert np.all(noise != 0) and np.abs(noise).max() <= 10
    assert 0.03 < np.median(np.abs(noise)) < 0.07  # Cauchy(0.05)
    population = cosyne.population.copy()
    np.testing.assert_array_equal(cosyne.ask().genomes, population)


def test_one_point_crossover_children_hold_their_parents_weights():
    s = CosyneSettings(3, 5, mutation_probability=0.0, crossover="one-point")
    cosyne = Cosyne(s, seed=6)
    generation = cosyne.ask()
    costs = costs_of(generation)
    cosyne.tell(costs)
    elite = generation.genomes[np.argsort(costs, kind="stable")[:10]]
    for child in cosyne.population[40:]:
        for neuron in range(3):
            for weight in range(5):
                assert child[neuron, weight] in elite[:, neuron, weight]
