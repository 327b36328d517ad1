"""ESP: sampling, neuron fitness, selection, crossover, mutation, burst, state."""

import math

import numpy as np
import pytest
from saved_states import roundtrip

from frog_addon.optimize.esp import Esp, EspSettings
from frog_addon.optimize.variation import bounded_cauchy, uniform_crossover


def settings(**overrides):
    values = dict(n_subpopulations=4, genome_length=6, subpop_size=10, trials_per_neuron=10)
    values.update(overrides)
    return EspSettings(**values)


def sphere_costs(generation):
    return ((generation.genomes - 1.0) ** 2).sum(axis=(1, 2))


def test_table2_defaults():
    s = EspSettings(n_subpopulations=20, genome_length=38)
    assert (s.subpop_size, s.trials_per_neuron, s.stagnation_generations) == (10, 10, 5)
    assert s.networks_per_generation == 100
    assert s.init_weight_range == 6.0 and s.burst_scale == 0.3


def test_initial_weights_uniform_in_range():
    esp = Esp(settings(n_subpopulations=20, genome_length=50), seed=0)
    assert esp.subpopulations.min() >= -6 and esp.subpopulations.max() <= 6
    assert esp.subpopulations.min() < -5.9 and esp.subpopulations.max() > 5.9


def test_networks_draw_one_neuron_per_subpopulation_and_trials_average_the_setting():
    s = settings(trials_per_neuron=7)
    esp = Esp(s, seed=1)
    generation = esp.ask()
    assert generation.neuron_indices.shape == (70, 4)
    assert generation.genomes.shape == (70, 4, 6)
    for n in range(70):
        for i in range(4):
            np.testing.assert_array_equal(
                generation.genomes[n, i], esp.subpopulations[i, generation.neuron_indices[n, i]]
            )
    for i in range(4):
        counts = np.bincount(generation.neuron_indices[:, i], minlength=10)
        assert counts.mean() == 7  # trials per neuron, on average
        assert counts.min() != counts.max()  # drawn with replacement, not a permutation


def test_neuron_fitness_is_the_mean_of_its_networks_and_unpicked_neurons_are_worst():
    esp = Esp(settings(), seed=2)
    generation = esp.ask()
    costs = np.random.default_rng(0).uniform(0, 100, 100)
    # make sure one neuron of subpopulation 0 is never drawn
    generation.neuron_indices[:, 0][generation.neuron_indices[:, 0] == 3] = 4
    esp._pending = generation.neuron_indices
    esp.tell(costs)
    for i in range(4):
        for j in range(10):
            mask = generation.neuron_indices[:, i] == j
            if mask.any():
                assert esp.neuron_fitness[i, j] == pytest.approx(costs[mask].mean(), rel=1e-12)
            else:
                assert esp.neuron_fitness[i, j] == math.inf
    assert esp.neuron_fitness[0, 3] == math.inf


def test_nan_costs_count_as_worst_and_are_reported():
    esp = Esp(settings(), seed=3)
    esp.ask()
    costs = np.arange(100.0)
    costs[[5, 9]] = np.nan
    costs[7] = np.inf
    report = esp.tell(costs)
    assert report.n_worst == 3
    assert report.best_fitness == 0.0
    finite = np.delete(costs, [5, 7, 9])
    assert report.mean_fitness == pytest.approx(finite.mean())


def test_elitism_keeps_the_top_quarter_unchanged_and_crossover_only_replaces_the_worst():
    s = settings(mutation_probability=0.0)
    esp = Esp(s, seed=4)
    generation = esp.ask()
    before = esp.subpopulations.copy()
    esp.tell(sphere_costs(generation))
    n_elite = s.n_elite
    assert n_elite == 2
    for i in range(4):
        order = np.argsort(esp.neuron_fitness[i], kind="stable")
        ranked = before[i][order]
        after = esp.subpopulations[i]
        # the elite (and, without mutation, every rank above the children) survive
        np.testing.assert_array_equal(after[: 10 - 2 * n_elite], ranked[: 10 - 2 * n_elite])
        # each child weight comes from an elite parent
        elite = ranked[:n_elite]
        for child in after[10 - 2 * n_elite :]:
            assert np.all(np.any(child[None, :] == elite, axis=0))


def test_elitism_keeps_the_best_neuron_of_each_subpopulation():
    esp = Esp(settings(), seed=5)
    for _ in range(3):
        generation = esp.ask()
        before = esp.subpopulations.copy()
        report = esp.tell(sphere_costs(generation))
        assert not report.burst_mutation
        for i in range(4):
            best = int(np.argmin(esp.neuron_fitness[i]))
            np.testing.assert_array_equal(esp.subpopulations[i, 0], before[i, best])


def test_uniform_crossover_children_are_complementary():
    rng = np.random.default_rng(0)
    a, b = rng.normal(size=1000), rng.normal(size=1000)
    child_a, child_b = uniform_crossover(a, b, rng)
    from_a = child_a == a
    np.testing.assert_array_equal(child_a, np.where(from_a, a, b))
    np.testing.assert_array_equal(child_b, np.where(from_a, b, a))
    assert 400 < from_a.sum() < 600


def test_mutation_changes_one_weight_of_each_neuron_below_the_elite_only():
    # One subpopulation: the crossover draws come before the mutation draws, so
    # the runs with and without mutation differ by mutation alone.
    plain = Esp(settings(n_subpopulations=1, mutation_probability=0.0), seed=6)
    mutated = Esp(settings(n_subpopulations=1, mutation_probability=1.0), seed=6)
    for esp in (plain, mutated):
        esp.tell(sphere_costs(esp.ask()))
    difference = mutated.subpopulations[0] - plain.subpopulations[0]
    n_elite = plain.settings.n_elite
    assert not difference[:n_elite].any()
    changed = np.count_nonzero(difference, axis=1)
    np.testing.assert_array_equal(changed[n_elite:], 1)
    assert np.all(np.abs(difference) <= 10.0)


def test_mutation_probability_is_honoured():
    changed = []
    for seed in range(60):
        plain = Esp(settings(n_subpopulations=1, mutation_probability=0.0), seed=seed)
        mutated = Esp(settings(n_subpopulations=1, mutation_probability=0.4), seed=seed)
        for esp in (plain, mutated):
            esp.tell(sphere_costs(esp.ask()))
        below_elite = slice(plain.settings.n_elite, None)
        difference = mutated.subpopulations[0, below_elite] != plain.subpopulations[0, below_elite]
        changed.extend(np.any(difference, axis=1))
    assert 0.3 < np.mean(changed) < 0.5  # 480 neurons, p = 0.4


def test_burst_mutation_fires_after_exactly_b_stagnant_generations():
    b = 3
    esp = Esp(settings(stagnation_generations=b), seed=8)
    bursts = []
    for number in range(2 * (b + 1) + 1):
        esp.ask()
        report = esp.tell(np.full(100, 5.0))  # never improves after generation 0
        assert report.number == number
        bursts.append(report.burst_mutation)
    # generation 0 improves (from nothing); 1..b stagnate, the burst follows
    # generation b; it resets the count, so b+1..2b stagnate and the next follows 2b
    assert [n for n, burst in enumerate(bursts) if burst] == [b, 2 * b]


def test_an_improvement_resets_the_stagnation_count():
    b = 3
    esp = Esp(settings(stagnation_generations=b), seed=9)
    costs_by_generation = [5.0, 5.0, 4.0, 4.0, 4.0, 4.0, 4.0]
    bursts = []
    for cost in costs_by_generation:
        esp.ask()
        bursts.append(esp.tell(np.full(100, cost)).burst_mutation)
    assert bursts == [False, False, False, False, False, True, False]


def test_burst_mutation_rebuilds_every_subpopulation_around_the_best_network():
    b = 2
    esp = Esp(settings(stagnation_generations=b), seed=10)
    best_costs = []
    for _ in range(b + 1):
        generation = esp.ask()
        costs = sphere_costs(generation) + 1000.0 * esp.generation  # later is worse
        best_costs.append((costs.min(), generation.genomes[np.argmin(costs)].copy()))
        report = esp.tell(costs)
    assert report.burst_mutation
    best_cost, best_network = min(best_costs, key=lambda item: item[0])
    assert esp.best_fitness == best_cost
    np.testing.assert_array_equal(esp.best_genome, best_network)
    # slot 0 is the best network's neuron, the others are it plus Cauchy noise
    np.testing.assert_array_equal(esp.subpopulations[:, 0], best_network)
    noise = esp.subpopulations[:, 1:] - best_network[:, None, :]
    assert np.all(noise != 0) and np.all(np.abs(noise) <= 10.0)
    # Cauchy(0.3): median |delta| = 0.3
    assert 0.2 < np.median(np.abs(noise)) < 0.4


def test_bounded_cauchy_respects_limit_and_scale():
    rng = np.random.default_rng(0)
    delta = bounded_cauchy(rng, 0.3, 10.0, 200_000)
    assert np.abs(delta).max() <= 10.0
    # the median of |Cauchy(0.3)| cut at 10: P(|X| < m) = P(|X| <= 10) / 2
    kept = 2 / math.pi * math.atan(10.0 / 0.3)
    expected_median = 0.3 * math.tan(math.pi / 2 * kept / 2)
    assert np.median(np.abs(delta)) == pytest.approx(expected_median, rel=0.01)


def test_esp_minimises():
    esp = Esp(settings(), seed=11)
    first = None
    for _ in range(40):
        report = esp.tell(sphere_costs(esp.ask()))
        first = report.best_fitness if first is None else first
    assert esp.best_fitness < 0.3 * first
    assert esp.best_fitness == report.best_fitness_so_far


def run(esp, generations):
    reports = []
    for _ in range(generations):
        reports.append(esp.tell(sphere_costs(esp.ask())))
    return reports


def test_foreign_state_is_refused_clearly():
    meta, arrays = Esp(settings(), seed=0).state_dict()
    with pytest.raises(ValueError, match="not an ESP state"):
        Esp.from_state_dict({**meta, "format": "something.else"}, arrays)
    with pytest.raises(ValueError, match="subpopulations"):
        Esp.from_state_dict(meta, {**arrays, "subpopulations": np.zeros((1, 2, 3))})
    with pytest.raises(ValueError, match="bit generator"):
        Esp.from_state_dict({**meta, "rng_state": {"bit_generator": "os.system"}}, arrays)


def test_esp3_settings_are_esp_3s_cart_pole_defaults():
    s = EspSettings.esp3(5, 10, 4)
    assert (s.subpop_size, s.stagnation_generations, s.trials_per_neuron) == (40, 20, 10)
    assert (s.crossover, s.children_join, s.burst_keeps_best, s.stagnation_in_phase) == (
        "one-point",
        True,
        False,
        True,
    )
    assert s.neurons_evaluated == 60 and s.networks_per_generation == 600
    paper = EspSettings(5, 10)
    assert (paper.crossover, paper.children_join, paper.burst_keeps_best) == (
        "uniform",
        False,
        True,
    )


def test_children_join_the_subpopulation_and_the_worst_go_after_evaluation():
    s = settings(children_join=True, subpop_size=8, mutation_probability=0.0)
    esp = Esp(s, seed=20)
    first = esp.ask()
    assert first.genomes.shape[0] == 80  # 10 trials x 8 neurons in the first generation
    costs = sphere_costs(first)
    esp.tell(costs)
    before = Esp(s, seed=20).subpopulations
    assert esp.subpopulations.shape == (4, 12, 6)  # 8 survivors + 2 x 2 children
    for i in range(4):
        order = np.argsort(esp.neuron_fitness[i], kind="stable")
        np.testing.assert_array_equal(esp.subpopulations[i, :8], before[i][order[:8]])
        # each child pair is a crossover of two elite neurons: together they hold their weights
        for pair in range(2):
            children = esp.subpopulations[i, 8 + 2 * pair : 10 + 2 * pair]
            parents = before[i][order[:2]]
            for weight in range(6):
                assert set(children[:, weight]) <= set(parents[:, weight])
    second = esp.ask()
    assert second.genomes.shape[0] == 120  # 10 trials x 12 neurons
    esp.tell(sphere_costs(second))
    assert esp.subpopulations.shape == (4, 12, 6)


def test_with_children_join_mutation_spares_the_top_half_of_the_survivors():
    s = settings(children_join=True, subpop_size=8, mutation_probability=1.0)
    esp = Esp(s, seed=21)
    esp.tell(sphere_costs(esp.ask()))
    before = Esp(s, seed=21).subpopulations
    for i in range(4):
        order = np.argsort(esp.neuron_fitness[i], kind="stable")
        survivors = before[i][order[:8]]
        changed = (esp.subpopulations[i, :8] != survivors).sum(axis=1)
        np.testing.assert_array_equal(changed[:4], 0)  # ranks < 2 * n_elite
        np.testing.assert_array_equal(changed[4:], 1)  # one weight each


def test_one_point_crossover_swaps_the_tails_after_one_cut():
    from frog_addon.optimize.variation import one_point_crossover

    rng = np.random.default_rng(0)
    a, b = np.arange(6.0), -np.arange(1.0, 7.0)
    for _ in range(20):
        child_a, child_b = one_point_crossover(a, b, rng)
        cut = int(np.argmax(child_a != a)) if (child_a != a).any() else 6
        assert 1 <= cut <= 5
        np.testing.assert_array_equal(child_a, np.r_[a[:cut], b[cut:]])
        np.testing.assert_array_equal(child_b, np.r_[b[:cut], a[cut:]])


def test_burst_mutation_can_perturb_every_slot_as_esp_3_does():
    esp = Esp(settings(stagnation_generations=1, burst_keeps_best=False), seed=22)
    esp.tell(sphere_costs(esp.ask()))  # improves
    report = esp.tell(sphere_costs(esp.ask()) + 1e9)  # does not: burst
    assert report.burst_mutation
    assert np.all(esp.subpopulations != esp.best_genome[:, None, :])


def tell_constant(esp, cost):
    """One generation whose networks all cost `cost`; True if it burst."""
    esp.ask()
    return esp.tell(np.full(100, cost)).burst_mutation


def test_phase_stagnation_bursts_after_a_phase_of_b_generations_without_progress():
    esp = Esp(settings(stagnation_generations=3, stagnation_in_phase=True), seed=23)
    bursts = [tell_constant(esp, 5.0) for _ in range(9)]
    # the phase best stays at 5 from the first generation: a burst closes
    # every phase of 3 generations
    assert bursts == [False, False, True] * 3
    # a phase that keeps improving never bursts
    esp = Esp(settings(stagnation_generations=3, stagnation_in_phase=True), seed=23)
    assert not any(tell_constant(esp, 10.0 - g) for g in range(8))


def test_a_version_1_state_still_loads():
    esp = Esp(settings(), seed=24)
    run(esp, 3)
    meta, arrays = esp.state_dict()
    old = {key: value for key, value in meta.items() if key != "phase"}
    old["version"] = 1
    restored = Esp.from_state_dict(old, arrays)
    np.testing.assert_array_equal(restored.ask().genomes, esp.ask().genomes)


# -- the lesion test: ESP 3.0's adding and removing of subpopulations -------

N_IN, N_OUT = 2, 1


def lesion_settings(**overrides):
    values = dict(
        n_subpopulations=3,
        genome_length=N_IN + 3 + N_OUT,
        subpop_size=4,
        trials_per_neuron=2,
        stagnation_generations=2,
        lesion_test=True,
        network_inputs=N_IN,
    )
    values.update(overrides)
    return EspSettings(**values)


def without_unit(genome, unit):
    """The network of neuron genomes (H, L) without hidden unit `unit`."""
    return np.delete(np.delete(genome, unit, axis=0), N_IN + unit, axis=1)


def test_a_lesioned_unit_leaves_exactly_the_network_of_the_other_units():
    from frog_addon.sim.controller import ElmanNetworks, NetworkShape

    esp = Esp(lesion_settings(), seed=30)
    rng = np.random.default_rng(0)
    genome = rng.uniform(-6, 6, (3, N_IN + 3 + N_OUT))
    lesioned = esp.lesioned_networks(genome)
    assert lesioned.shape == (3, 3, 6)
    inputs = rng.uniform(-1, 1, (40, 1, N_IN))
    for unit in range(3):
        full = ElmanNetworks.from_neuron_genomes(NetworkShape(N_IN, 3, N_OUT), lesioned[unit][None])
        small = ElmanNetworks.from_neuron_genomes(
            NetworkShape(N_IN, 2, N_OUT), without_unit(genome, unit)[None]
        )
        outputs = [(full.step(x), small.step(x)) for x in inputs]
        for a, b in outputs:
            np.testing.assert_array_equal(a, b)
        assert len({float(a[0, 0]) for a, _ in outputs}) > 1  # the network does something


def test_lesion_settings_need_the_network_inputs():
    with pytest.raises(ValueError, match="lesion_test needs network_inputs"):
        lesion_settings(network_inputs=0)
    with pytest.raises(ValueError, match="lesion_test needs network_inputs"):
        lesion_settings(network_inputs=4)  # 4 + 3 recurrent weights do not fit in 6
    lesion_settings(network_inputs=3)  # a network without output weights (fully recurrent)
    assert EspSettings.esp3(5, 10, 4).lesion_test and not EspSettings(5, 10).lesion_test


def tell_all(esp, cost):
    generation = esp.ask()
    return generation, esp.tell(np.full(generation.genomes.shape[0], cost))


def test_a_phase_no_better_than_the_last_brings_the_lesion_test_then_a_removal_or_an_addition():
    esp = Esp(lesion_settings(), seed=31)
    # Phase 1: generation 0 improves, 1 and 2 do not: burst (the first phase
    # beats the nothing before it), no lesion test.
    reports = [tell_all(esp, 5.0)[1] for _ in range(3)]
    assert [r.burst_mutation for r in reports] == [False, False, True]
    assert esp.lesion_network is None
    # Phase 2 is no better (5.0 again): its stagnation brings the lesion test.
    assert [tell_all(esp, 5.0)[1].burst_mutation for _ in range(2)] == [False, False]
    phase_best = esp.phase_best_genome.copy()
    np.testing.assert_array_equal(esp.lesion_network, phase_best)
    best = esp.best_genome.copy()
    lesion = esp.ask()
    assert lesion.neuron_indices is None and lesion.number == 5
    np.testing.assert_array_equal(lesion.genomes, esp.lesioned_networks(phase_best))
    # Without unit 1 the network keeps 80 % (cost 5.9 <= 5 + 0.2 * 5): it goes.
    report = esp.tell([7.0, 5.9, 8.0])
    assert report.burst_mutation and report.evaluations == esp.evaluations
    assert (esp.n_hidden, esp.genome_length) == (2, N_IN + 2 + N_OUT)
    assert esp.subpopulations.shape == (2, 4, 5) and esp.subpopulations_removed == 1
    np.testing.assert_array_equal(esp.burst_centre, without_unit(best, 1))
    np.testing.assert_array_equal(esp.subpopulations[:, 0], esp.burst_centre)  # slot 0 kept
    np.testing.assert_array_equal(esp.best_genome, best)  # the best network keeps its size
    generation = esp.ask()
    assert generation.genomes.shape == (8, 2, 5)
    esp.tell(np.full(8, 5.0))
    # The next phase is no better again; now every lesioned network is too
    # costly (6.1 > 6), so a subpopulation is added.
    tell_all(esp, 5.0)
    assert esp.lesion_network is not None
    centre = esp.burst_centre.copy()
    lesion = esp.ask()
    assert lesion.genomes.shape == (2, 2, 5)
    esp.tell([6.1, 9.0])
    assert (esp.n_hidden, esp.genome_length) == (3, 6) and esp.subpopulations_added == 1
    grown = np.insert(centre, N_IN + 2, 1.0, axis=1)  # a weight of 1.0 from the new unit
    np.testing.assert_array_equal(esp.burst_centre, grown)
    np.testing.assert_array_equal(esp.subpopulations[:2, 0], grown)
    new = esp.subpopulations[2]
    assert np.abs(new).max() <= 6.0 and not np.isin(new, grown).any()  # random, not burst
    assert esp.ask().genomes.shape == (8, 3, 6)


def test_with_a_single_unit_the_lesion_test_can_only_add():
    esp = Esp(lesion_settings(n_subpopulations=1, genome_length=N_IN + 1 + N_OUT), seed=32)
    for _ in range(5):
        tell_all(esp, 5.0)
    assert esp.ask().genomes.shape == (1, 1, 4)
    esp.tell([5.0])  # silencing the only unit costs nothing here, but it stays
    assert esp.n_hidden == 2 and esp.subpopulations_removed == 0


def structured_costs(genomes):
    """A deterministic cost that makes the lesion test remove a unit of three
    and add one to two: silenced networks of two units cost 5, the rest about
    1, with a jitter of the weights so that phases sometimes improve."""
    silenced = (genomes == 0).all(axis=2).any(axis=1)
    base = np.where(silenced & (genomes.shape[1] <= 2), 5.0, 1.0)
    return base + 1e-3 * ((np.abs(genomes).sum(axis=(1, 2)) * 1000.0) % 1.0)


def test_a_run_with_the_lesion_test_resumed_anywhere_equals_an_uninterrupted_one():
    s = lesion_settings(children_join=True, stagnation_in_phase=True, crossover="one-point")
    generations = 60
    uninterrupted = Esp(s, seed=33)
    reports = [uninterrupted.tell(structured_costs(uninterrupted.ask().genomes))
               for _ in range(generations)]
    assert uninterrupted.subpopulations_added >= 2 and uninterrupted.subpopulations_removed >= 2
    sizes = set()
    esp, resumed, lesion_saves = Esp(s, seed=33), [], 0
    for _ in range(generations):
        esp = roundtrip(esp)  # before ask
        generation = esp.ask()
        lesion_saves += generation.neuron_indices is None
        esp = roundtrip(esp)  # between ask and tell
        np.testing.assert_array_equal(esp.pending.genomes, generation.genomes)
        sizes.add(generation.genomes.shape[1])
        resumed.append(esp.tell(structured_costs(esp.pending.genomes)))
    assert resumed == reports
    assert lesion_saves >= 4 and sizes == {2, 3}
    a, b = esp.state_dict(), uninterrupted.state_dict()
    assert a[0] == b[0]
    assert a[1].keys() == b[1].keys()
    for name in a[1]:
        np.testing.assert_array_equal(a[1][name], b[1][name])


def test_the_lesion_test_does_not_touch_runs_without_it():
    # the paper's ESP: the same draws as before the option existed (no lesion
    # records in its state, the genome size never changes)
    esp = Esp(settings(stagnation_generations=2), seed=34)
    bursts = [tell_constant(esp, 5.0) for _ in range(12)]
    assert sum(bursts) == 5  # every stagnation bursts at once: no lesion generation between
    meta, arrays = esp.state_dict()
    assert "lesion" not in meta and set(arrays) == {
        "subpopulations", "best_genome", "best_neuron_indices", "neuron_fitness"
    }
    assert esp.subpopulations.shape == (4, 10, 6)
