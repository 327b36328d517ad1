"""Quick Check: a run's best network on an edited model (evolve/quick_check.py)."""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
import pytest
from frogs import short_frog

from frog_addon.evolve.quick_check import QuickCheckError, quick_check
from frog_addon.evolve.run import EvolutionRun
from frog_addon.evolve.run_settings import RunSettings

TINY = RunSettings(generations=1, subpop_size=4, trials_per_neuron=1, n_hidden=4)


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("run")
    run = EvolutionRun.create(folder, short_frog(), TINY, nthread=1)
    run.run()
    return folder, run.best_fitness


def test_the_unedited_model_replays_the_runs_best_fitness(run_folder):
    folder, best = run_folder
    # the scene's episode length does not matter: the run's is used
    check = quick_check(folder, short_frog(steps=200))
    assert check.generation == 1
    assert check.old.fitness == check.new.fitness == best
    np.testing.assert_array_equal(check.old.head_position_m, check.new.head_position_m)
    assert len(check.new.head_position_m) == 31


def test_a_moved_insertion_changes_the_jump(run_folder):
    folder, best = run_folder
    edited = short_frog()
    for side in ("L", "R"):
        muscle = edited.muscle(f"knee_extensor.{side}")
        x, y, z = muscle.path[2].position_m
        muscle.path[2] = dataclasses.replace(muscle.path[2], position_m=(x - 0.005, y, z))
    check = quick_check(folder, edited)
    assert check.old.fitness == best
    assert check.new.fitness != best
    assert not np.array_equal(check.old.head_position_m, check.new.head_position_m)


def test_a_model_the_network_cannot_drive_is_refused(run_folder, tmp_path):
    folder, _ = run_folder
    edited = short_frog()
    extra = copy.deepcopy(edited.muscle("hip_flexor.L"))
    extra.name, extra.side = "extra_flexor", "centre"
    edited.muscles.append(extra)
    with pytest.raises(QuickCheckError, match="cannot drive it"):
        quick_check(folder, edited)
    empty = tmp_path / "fresh"
    EvolutionRun.create(empty, short_frog(), TINY, nthread=1)
    with pytest.raises(QuickCheckError, match="no generation evaluated yet"):
        quick_check(empty, short_frog())
