"""What every algorithm behind ESP's ask/tell interface must do: ESP (Table 2
and ESP 3.0's choices), CoSyNE and CMA-ES."""

import numpy as np
import pytest
from saved_states import roundtrip

from frog_addon.optimize.cmaes import Cmaes, CmaesSettings
from frog_addon.optimize.cosyne import Cosyne, CosyneSettings
from frog_addon.optimize.esp import Esp, EspSettings

H, L = 3, 5

FACTORIES = {
    "esp": lambda seed: Esp(EspSettings(H, L, stagnation_generations=2), seed=seed),
    "esp3": lambda seed: Esp(
        EspSettings.esp3(H, L, 1, subpop_size=8, stagnation_generations=3), seed=seed
    ),
    "cosyne": lambda seed: Cosyne(CosyneSettings(H, L, stagnation_generations=3), seed=seed),
    "cmaes": lambda seed: Cmaes(CmaesSettings(H, L), seed=seed),
}


def sphere_costs(generation):
    return ((generation.genomes - 1.0) ** 2).sum(axis=(1, 2))


def run(optimizer, generations):
    return [optimizer.tell(sphere_costs(optimizer.ask())) for _ in range(generations)]


@pytest.fixture(params=sorted(FACTORIES))
def make(request):
    return FACTORIES[request.param]


def test_genomes_are_in_the_neuron_layout_and_evaluations_count_them(make):
    optimizer = make(1)
    total = 0
    for number in range(4):
        generation = optimizer.ask()
        assert generation.number == number
        assert generation.genomes.ndim == 3 and generation.genomes.shape[1:] == (H, L)
        total += generation.genomes.shape[0]
        report = optimizer.tell(sphere_costs(generation))
        assert report.number == number and report.evaluations == total
    assert optimizer.evaluations == total and optimizer.generation == 4


def test_minimises_and_keeps_the_best_network(make):
    optimizer = make(2)
    reports = run(optimizer, 40)
    assert optimizer.best_fitness < 0.3 * reports[0].best_fitness
    assert optimizer.best_fitness == min(report.best_fitness for report in reports)
    assert ((optimizer.best_genome - 1.0) ** 2).sum() == optimizer.best_fitness


def test_same_seed_same_run_and_another_seed_another(make):
    a, b, c = make(3), make(3), make(4)
    assert run(a, 12) == run(b, 12)
    np.testing.assert_array_equal(a.ask().genomes, b.ask().genomes)
    run(c, 12)
    assert not np.array_equal(c.ask().genomes, a.pending.genomes)


def test_save_restore_mid_run_continues_bit_identically(make):
    uninterrupted = make(5)
    reports = run(uninterrupted, 16)
    interrupted = make(5)
    first = run(interrupted, 6)
    restored = roundtrip(interrupted)
    generation = restored.ask()  # and between ask and tell
    restored = roundtrip(restored)
    np.testing.assert_array_equal(restored.pending.genomes, generation.genomes)
    rest = [restored.tell(sphere_costs(restored.pending))] + run(restored, 9)
    assert first + rest == reports
    np.testing.assert_array_equal(restored.best_genome, uninterrupted.best_genome)
    np.testing.assert_array_equal(restored.ask().genomes, uninterrupted.ask().genomes)


def test_ask_tell_order_and_cost_count_are_enforced(make):
    optimizer = make(6)
    with pytest.raises(RuntimeError, match="without a pending ask"):
        optimizer.tell(np.zeros(3))
    n = optimizer.ask().genomes.shape[0]
    with pytest.raises(RuntimeError, match="twice"):
        optimizer.ask()
    with pytest.raises(ValueError, match=f"one cost per network, {n}"):
        optimizer.tell(np.zeros(n - 1))


def test_nan_costs_count_as_worst(make):
    optimizer = make(7)
    n = optimizer.ask().genomes.shape[0]
    costs = np.arange(n, dtype=float)
    costs[[0, 2]] = np.nan
    report = optimizer.tell(costs)
    assert report.n_worst == 2 and report.best_fitness == 1.0


def test_a_foreign_state_is_refused(make):
    optimizer = make(8)
    meta, arrays = optimizer.state_dict()
    with pytest.raises(ValueError, match="not an? .* state"):
        type(optimizer).from_state_dict({**meta, "format": "something.else"}, arrays)


def test_the_registry_makes_and_restores_each_algorithm():
    from frog_addon.optimize import cmaes
    from frog_addon.optimize.algorithms import (
        ALGORITHMS,
        CMAES_STATE_FORMAT,
        make_optimizer,
        optimizer_from_state_dict,
    )

    assert CMAES_STATE_FORMAT == cmaes.STATE_FORMAT
    for algorithm in ALGORITHMS:
        optimizer = make_optimizer(algorithm, H, L, seed=1, subpop_size=8)
        run(optimizer, 2)
        restored = optimizer_from_state_dict(*optimizer.state_dict())
        assert type(restored) is type(optimizer)
        np.testing.assert_array_equal(restored.ask().genomes, optimizer.ask().genomes)
    with pytest.raises(ValueError, match="unknown algorithm"):
        make_optimizer("neat", H, L, seed=1)
    with pytest.raises(ValueError, match="known algorithm"):
        optimizer_from_state_dict({"format": "frog_addon.neat"}, {})
