"""Example runs: a finished run's best network saved as JSON + npz, replayed
without evolving to the recorded fitness bit for bit; bad ones refused."""

import json

import numpy as np
import pytest
from frogs import short_frog

from frog_addon.cli import main as cli
from frog_addon.evolve.example_runs import (
    EXAMPLE_FILE,
    NETWORK_FILE,
    ExampleError,
    load_example,
    save_example,
)
from frog_addon.evolve.run import EvolutionRun
from frog_addon.evolve.run_settings import RunSettings
from frog_addon.sim.trajectory import load_trajectory, replay


@pytest.fixture(scope="module", params=["muscle", "skeleton"])
def finished_run(request, tmp_path_factory):
    folder = tmp_path_factory.mktemp(f"run-{request.param}")
    settings = RunSettings(mode=request.param, generations=2, n_hidden=3, subpop_size=4,
                           trials_per_neuron=2, seed=3)
    run = EvolutionRun.create(folder, short_frog(steps=20), settings, nthread=1)
    run.run()
    return run


def test_an_example_replays_to_the_recorded_fitness_bit_for_bit(finished_run, tmp_path):
    folder = save_example(finished_run.folder, tmp_path / "tiny", "a tiny run",
                          {"commit": "abc1234", "command": "evolve ..."})
    example = load_example(folder)
    assert example.fitness == finished_run.best_fitness
    assert example.settings == finished_run.settings
    assert example.source["generation"] == 2 and example.source["commit"] == "abc1234"
    trajectory = example.replay()
    assert trajectory.fitness == finished_run.best_fitness
    expected = replay(finished_run.compiled, finished_run.best_genome, True)
    np.testing.assert_array_equal(trajectory.body_position_m, expected.body_position_m)
    assert sum(p.stat().st_size for p in folder.iterdir()) < 60_000  # JSON + npz, small


def test_the_cli_saves_and_replays_an_example(finished_run, tmp_path, capsys):
    example, out = tmp_path / "example", tmp_path / "replayed"
    assert cli.main(["example", str(finished_run.folder), "--out", str(example),
                     "--description", "tiny", "--commit", "abc1234"]) == 0
    assert cli.main(["replay", str(example), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "the recorded one bit for bit" in printed
    assert load_trajectory(out).fitness == finished_run.best_fitness
    # an example needs --out; a run folder's replay goes into the run folder
    assert cli.main(["replay", str(example)]) == cli.EXIT_USER_ERROR
    assert "give --out FOLDER" in capsys.readouterr().err
    assert cli.main(["replay", str(finished_run.folder), "--out", str(out)]) == cli.EXIT_USER_ERROR
    assert "leave out --out" in capsys.readouterr().err


def test_an_example_that_does_not_replay_as_recorded_is_refused(finished_run, tmp_path, capsys):
    folder = save_example(finished_run.folder, tmp_path / "tiny", "tiny", {})
    document = json.loads((folder / EXAMPLE_FILE).read_text())
    document["fitness"] = float(np.nextafter(document["fitness"], np.inf))  # one ulp off
    (folder / EXAMPLE_FILE).write_text(json.dumps(document))
    with pytest.raises(ExampleError, match="is not the recorded"):
        load_example(folder).replay()
    out = tmp_path / "out"
    assert cli.main(["replay", str(folder), "--out", str(out)]) == cli.EXIT_USER_ERROR
    assert "is not the recorded" in capsys.readouterr().err
    assert not out.exists()


def test_a_broken_example_names_its_file(finished_run, tmp_path):
    folder = save_example(finished_run.folder, tmp_path / "tiny", "tiny", {})
    (folder / NETWORK_FILE).unlink()
    with pytest.raises(ExampleError, match=f"{NETWORK_FILE}: missing"):
        load_example(folder)
    (folder / EXAMPLE_FILE).write_text('{"format": "something.else", "version": 1}')
    with pytest.raises(ExampleError, match="not a frog_addon example run"):
        load_example(folder)
