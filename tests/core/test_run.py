"""Evolution runs: determinism, cancel + resume, checkpoints, events, progress."""

import hashlib
import json
import math
import threading
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np
import pytest
from frogs import assert_same_run, short_frog, small_run

from frog_addon.evolve.history import history_fitness
from frog_addon.evolve.run import EvolutionRun, best_trajectory
from frog_addon.evolve.run_folder import CHECKPOINT_FILE, RUN_FILE, SPEC_FILE, RunFolderError
from frog_addon.evolve.run_settings import RunSettings
from frog_addon.experiment.settings import CompareSettings
from frog_addon.model import presets
from frog_addon.optimize.cmaes import CmaesSettings
from frog_addon.optimize.cosyne import CosyneSettings
from frog_addon.optimize.esp import EspSettings
from frog_addon.sim.trajectory import TRAJECTORY_JSON, replay

SMALL = small_run(generations=6, seed=3, trials_per_neuron=2)


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    run = EvolutionRun.create(tmp_path_factory.mktemp("run") / "a", short_frog(), SMALL, nthread=2)
    status = run.run()
    assert status.state == "finished" and status.generation == 6
    return run


def test_same_seed_same_run(tmp_path, uninterrupted):
    again = EvolutionRun.create(tmp_path / "b", short_frog(), SMALL, nthread=1)
    again.run()
    assert_same_run(again, uninterrupted)
    other = EvolutionRun.create(
        tmp_path / "c", short_frog(), RunSettings(**{**SMALL.__dict__, "seed": 4})
    )
    other.run(max_generations=1)
    assert other.history[0]["best_fitness"] != uninterrupted.history[0]["best_fitness"]


def test_cancel_after_a_generation_and_resume_equals_uninterrupted(tmp_path, uninterrupted):
    folder = tmp_path / "run"
    seen = []

    def cancel_after_two(event):
        seen.append(event)
        if event.kind == "generation" and event.generation == 2:
            run.cancel()

    run = EvolutionRun.create(folder, short_frog(), SMALL, callback=cancel_after_two)
    run.start()
    status = run.join()
    assert status.state == "cancelled" and status.generation == 2
    assert seen[-1].kind == "cancelled"
    resumed = EvolutionRun.resume(folder)
    assert resumed.poll().generation == 2
    assert resumed.run().state == "finished"
    assert_same_run(resumed, uninterrupted)


def test_cancel_in_the_middle_of_a_generation_and_resume_equals_uninterrupted(
    tmp_path, uninterrupted
):
    folder = tmp_path / "run"
    run = EvolutionRun.create(folder, short_frog(), SMALL)
    started = threading.Event()

    def cancel_in_generation_three(event):
        if event.kind == "generation" and event.generation == 2:
            started.set()

    run.callback = cancel_in_generation_three
    run.start()
    started.wait()
    run.cancel()  # lands somewhere in generation 3 (or right after 2)
    status = run.join()
    assert status.state == "cancelled"
    before = json.loads((folder / CHECKPOINT_FILE).read_text())
    assert before["optimizer"]["generation"] == status.generation
    # a cancelled run object can also go on by itself
    run.callback = None
    assert run.run().state == "finished"
    assert_same_run(run, uninterrupted)
    assert_same_run(EvolutionRun.resume(folder), uninterrupted)


def test_progress_events(tmp_path):
    run = EvolutionRun.create(tmp_path / "run", short_frog(), SMALL)
    run.run(max_generations=2)
    events = [run.events.get_nowait() for _ in range(run.events.qsize())]
    kinds = [event.kind for event in events]
    assert kinds == ["generation", "generation", "ready"]
    first, second = events[:2]
    assert (first.generation, second.generation, second.generations) == (1, 2, 6)
    assert second.evaluations == 16
    assert second.best_fitness <= first.best_fitness
    assert second.evaluations_per_s > 0 and math.isfinite(second.eta_s) and second.eta_s > 0
    assert math.isfinite(second.mean_fitness)
    assert run.poll().state == "ready"


def test_run_folder_holds_spec_settings_and_a_checkpoint_per_generation(tmp_path, uninterrupted):
    folder = uninterrupted.folder
    names = sorted(p.name for p in folder.iterdir())
    assert names == [
        "checkpoint-000006.npz",
        "checkpoint.json",
        "model.xml",
        "run.json",
        "spec.json",
    ]
    settings = json.loads((folder / RUN_FILE).read_text())["settings"]
    assert RunSettings(**settings) == SMALL
    best = history_fitness(uninterrupted.history, "best_fitness_so_far")
    assert np.all(np.diff(best) <= 0)  # lower is better and never gets worse
    assert best[-1] == uninterrupted.best_fitness


def test_a_new_run_refuses_a_folder_that_holds_one(tmp_path):
    EvolutionRun.create(tmp_path / "run", short_frog(), SMALL)
    with pytest.raises(RunFolderError, match="already holds a run"):
        EvolutionRun.create(tmp_path / "run", short_frog(), SMALL)


@pytest.mark.parametrize(
    "damage, message",
    [
        (lambda f: (f / CHECKPOINT_FILE).write_text("{ not json"), "not valid JSON"),
        (
            lambda f: (f / CHECKPOINT_FILE).write_text('{"format": "other"}'),
            "not a frog_addon checkpoint",
        ),
        (lambda f: (f / "checkpoint-000001.npz").write_bytes(b"PK\x03\x04 broken"), "SHA-256"),
        (lambda f: (f / "checkpoint-000001.npz").unlink(), "missing"),
        (
            lambda f: (f / RUN_FILE).write_text('{"format": "frog_addon.run", "version": 99}'),
            "version",
        ),
        (lambda f: (f / SPEC_FILE).write_text((f / SPEC_FILE).read_text() + " "), "model changed"),
    ],
)
def test_a_corrupt_or_foreign_checkpoint_is_refused_and_left_untouched(tmp_path, damage, message):
    folder = tmp_path / "run"
    EvolutionRun.create(folder, short_frog(), SMALL).run(max_generations=1)
    damage(folder)
    before = {p.name: p.read_bytes() for p in folder.iterdir()}
    with pytest.raises(RunFolderError, match=message) as error:
        EvolutionRun.resume(folder)
    assert str(folder) in str(error.value)
    assert {p.name: p.read_bytes() for p in folder.iterdir()} == before


def test_replay_best_saves_the_best_network_and_best_trajectory_replays_a_run_once(tmp_path):
    folder = tmp_path / "run"
    run = EvolutionRun.create(folder, short_frog(), SMALL, nthread=1)
    with pytest.raises(ValueError, match="no generation evaluated yet"):
        best_trajectory(folder)
    run.run(max_generations=2)
    assert not (folder / TRAJECTORY_JSON).exists()
    trajectory, spec = best_trajectory(folder)  # replays into the folder first
    assert spec == run.spec
    expected = replay(run.compiled, run.best_genome, SMALL.symmetric)
    assert trajectory.fitness == expected.fitness == run.best_fitness
    np.testing.assert_array_equal(trajectory.body_position_m, expected.body_position_m)
    replayed, json_path = run.replay_best()
    assert json_path == folder / TRAJECTORY_JSON
    assert replayed.fitness == run.best_fitness
    # a preview's genome, copied earlier, is replayed instead of the best
    genome = np.zeros_like(run.best_genome)
    replayed, _ = run.replay_best(genome)
    assert replayed.fitness == replay(run.compiled, genome, SMALL.symmetric).fitness
    assert replayed.fitness != run.best_fitness
    # a trajectory of another network than the checkpoint's best (the preview's)
    # is stale: best_trajectory replays the best again
    assert best_trajectory(folder)[0].fitness == run.best_fitness
    # a current one is only loaded, not written again (an atomic write makes a new inode)
    inode = (folder / TRAJECTORY_JSON).stat().st_ino
    assert best_trajectory(folder)[0].fitness == run.best_fitness
    assert (folder / TRAJECTORY_JSON).stat().st_ino == inode


@pytest.mark.parametrize(
    ("settings", "what"),
    [
        (SMALL, "run settings"),
        (EspSettings(n_subpopulations=3, genome_length=7), "ESP settings"),
        (CosyneSettings(n_subpopulations=3, genome_length=7), "CoSyNE settings"),
        (CmaesSettings(n_subpopulations=3, genome_length=7), "CMA-ES settings"),
        (CompareSettings(seeds=(2, 5), modes=("muscle",), episode_steps=30), "comparison settings"),
    ],
)
def test_saved_settings_are_read_back_strictly(settings, what):
    document = json.loads(json.dumps(asdict(settings)))  # as a run folder holds them
    assert type(settings).from_json(document) == settings
    with pytest.raises(ValueError, match=rf"^{what}\.colour: unknown field"):
        type(settings).from_json({**document, "colour": "green"})
    name = next(iter(document))
    with pytest.raises(ValueError, match=rf"^{what}\.{name}: expected"):
        type(settings).from_json({**document, name: {"a": 1}})


def test_resume_can_extend_a_finished_run(tmp_path, uninterrupted):
    folder = tmp_path / "run"
    short = RunSettings(**{**SMALL.__dict__, "generations": 4})
    EvolutionRun.create(folder, short_frog(), short).run()
    longer = EvolutionRun.resume(folder, generations=6)
    assert longer.run().state == "finished"
    assert_same_run(longer, uninterrupted)


def test_a_short_evolution_on_the_paper_frog_beats_its_random_initial_population(tmp_path):
    settings = RunSettings(
        mode="muscle", n_hidden=20, generations=8, seed=1, subpop_size=5, trials_per_neuron=2
    )
    run = EvolutionRun.create(tmp_path / "run", presets.paper_frog(), settings)
    assert run.compiled.layout.episode_steps == 200
    run.run()
    history = run.history
    initial_best, initial_mean = history[0]["best_fitness"], history[0]["mean_fitness"]
    final_mean = np.mean([entry["mean_fitness"] for entry in history[-2:]])
    assert run.best_fitness < initial_best
    assert final_mean < initial_mean


def test_a_thread_beside_a_running_evolution_stays_responsive(tmp_path):
    # The main thread runs while the worker is inside a Batch call (MuJoCo
    # releases the GIL), seen without a clock: on one thread the batch steps
    # its simulations one after another, so a main thread that runs during a
    # step finds some simulations' time ahead of the others'; between calls
    # all share one time (they start together and none diverges). Were the
    # GIL held through the calls, no poll could ever see that.
    spec = short_frog(steps=4)
    spec.environment.substeps = 100
    settings = RunSettings(mode="skeleton", n_hidden=4, generations=1, subpop_size=10)
    run = EvolutionRun.create(tmp_path / "run", spec, settings, nthread=1)
    networks = settings.subpop_size * settings.trials_per_neuron
    batch = run.evaluator.batch_for(networks)  # made now, so that it is bound here
    times = batch.bind("time")
    run.start()
    polls = polls_inside_a_call = 0
    while run.poll().state == "running":
        polls += 1
        snapshot = times.copy()
        polls_inside_a_call += bool(snapshot.min() != snapshot.max())
    assert run.join().state == "finished"
    assert run.evaluator._batch is batch and run.history[0]["n_diverged"] == 0
    assert polls_inside_a_call > 0, f"none of {polls} polls saw a batch call under way"


@pytest.mark.parametrize("algorithm", ["cosyne", "cmaes"])
def test_other_algorithms_resume_bit_identically(tmp_path, algorithm):
    settings = RunSettings(mode="skeleton", algorithm=algorithm, n_hidden=3, generations=4, seed=5)
    uninterrupted = EvolutionRun.create(tmp_path / "a", short_frog(10), settings, nthread=2)
    uninterrupted.run()
    assert json.loads((tmp_path / "a" / CHECKPOINT_FILE).read_text())["optimizer"]["format"] == (
        f"frog_addon.{algorithm}"
    )
    interrupted = EvolutionRun.create(tmp_path / "b", short_frog(10), settings, nthread=1)
    assert interrupted.run(max_generations=2).generation == 2
    resumed = EvolutionRun.resume(tmp_path / "b")
    assert type(resumed.optimizer) is type(uninterrupted.optimizer)
    assert resumed.run().state == "finished"
    assert_same_run(resumed, uninterrupted)


def test_a_checkpoint_from_before_the_other_algorithms_still_resumes(tmp_path, uninterrupted):
    folder = tmp_path / "old"
    run = EvolutionRun.create(folder, short_frog(), SMALL)
    run.run(max_generations=3)
    # Rewrite the checkpoint as the ESP-only engine wrote it: "esp" and "esp/".
    document = json.loads((folder / CHECKPOINT_FILE).read_text())
    arrays_path = folder / document["arrays"]
    with np.load(arrays_path) as arrays:
        old = {name.replace("optimizer/", "esp/"): arrays[name] for name in arrays.files}
    np.savez(arrays_path, **old)
    document["esp"] = document.pop("optimizer")
    document["version"] = 1  # that engine wrote no checksums either
    document.pop("sha256")
    document["arrays_sha256"] = hashlib.sha256(arrays_path.read_bytes()).hexdigest()
    (folder / CHECKPOINT_FILE).write_text(json.dumps(document))
    # and its run.json: of version 1 too, without checksums
    settings = json.loads((folder / "run.json").read_text())
    for name in ("sha256", "model_sha256"):
        settings.pop(name, None)
    (folder / "run.json").write_text(json.dumps({**settings, "version": 1}))
    resumed = EvolutionRun.resume(folder)
    assert resumed.run().state == "finished"
    assert_same_run(resumed, uninterrupted)


def test_a_run_whose_network_changes_size_resumes_and_replays(tmp_path):
    # ESP's lesion test adds and removes hidden units: the evaluator, the
    # checkpoints and the replay take each network's size from its genomes.
    settings = RunSettings(
        mode="skeleton", n_hidden=3, generations=18, seed=10, subpop_size=4,
        trials_per_neuron=2, stagnation_generations=2, lesion_test=True,
    )
    uninterrupted = EvolutionRun.create(tmp_path / "a", short_frog(), settings, nthread=2)
    sizes = []
    while uninterrupted.run(max_generations=1).state != "finished":
        sizes.append(uninterrupted.optimizer.n_hidden)
    esp = uninterrupted.optimizer
    assert esp.subpopulations_removed >= 2 and esp.subpopulations_added >= 1
    assert len(set(sizes)) == 3
    # the network sizes show in the evaluations: a lesion test evaluates H networks
    per_generation = np.diff([0] + [entry["evaluations"] for entry in uninterrupted.history])
    assert set(per_generation) > {8}
    interrupted = EvolutionRun.create(tmp_path / "b", short_frog(), settings, nthread=1)
    interrupted.run(max_generations=9)
    resumed = EvolutionRun.resume(tmp_path / "b")
    assert resumed.optimizer.n_hidden != settings.n_hidden
    assert resumed.run().state == "finished"
    assert_same_run(resumed, uninterrupted)
    trajectory, _ = best_trajectory(tmp_path / "b")
    assert trajectory.fitness == resumed.best_fitness


def test_run_settings_from_before_the_lesion_test_still_read():
    document = json.loads(json.dumps(asdict(SMALL)))
    del document["lesion_test"]
    assert RunSettings.from_json(document) == SMALL
    with pytest.raises(ValueError, match="lesion_test is an ESP option"):
        RunSettings(algorithm="cosyne", lesion_test=True)


def test_a_new_run_refuses_a_foreign_folder_naming_what_is_there_and_changes_nothing(tmp_path):
    folder = tmp_path / "w"
    folder.mkdir()
    (folder / "model.xml").write_text("<mujoco/>\n")
    (folder / "checkpoint-mine.npz").write_text("x\n")
    with pytest.raises(RunFolderError, match="not empty.*checkpoint-mine.npz, model.xml"):
        EvolutionRun.create(folder, short_frog(), SMALL)
    assert (folder / "model.xml").read_text() == "<mujoco/>\n"
    assert (folder / "checkpoint-mine.npz").read_text() == "x\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["w"]  # no half-built run beside it
    (tmp_path / "file").write_text("mine")
    with pytest.raises(RunFolderError, match="a file, not a folder"):
        EvolutionRun.create(tmp_path / "file", short_frog(), SMALL)


def test_a_new_run_may_go_into_an_empty_folder(tmp_path):
    (tmp_path / "empty").mkdir()
    run = EvolutionRun.create(tmp_path / "empty", short_frog(), SMALL)
    assert run.folder == tmp_path / "empty" and (run.folder / CHECKPOINT_FILE).exists()
    assert EvolutionRun.resume(run.folder).optimizer.generation == 0


def test_a_creation_that_fails_leaves_no_run_and_nothing_beside_it(tmp_path, monkeypatch):
    from frog_addon.model import files

    real_write_json = files.write_json

    def fail_at_run_json(path, document):
        if Path(path).name == RUN_FILE:
            raise OSError(28, "No space left on device", str(path))
        return real_write_json(path, document)

    monkeypatch.setattr(files, "write_json", fail_at_run_json)
    with pytest.raises(OSError):
        EvolutionRun.create(tmp_path / "run", short_frog(), SMALL)
    assert list(tmp_path.iterdir()) == []


def test_half_built_runs_of_killed_creators_are_removed(tmp_path):
    abandoned = tmp_path / ".run.0badc0de.tmp"
    abandoned.mkdir()
    (abandoned / "spec.json").write_text("{}")
    (abandoned / ".lock").write_text("pid 1 on elsewhere\n")  # its holder is gone: not locked
    EvolutionRun.create(tmp_path / "run", short_frog(), SMALL)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def flip_bit(path, bit):
    data = bytearray(path.read_bytes())
    data[bit // 8] ^= 1 << (bit % 8)
    path.write_bytes(bytes(data))


def test_every_bit_flip_in_checkpoint_json_is_refused(tmp_path):
    folder = tmp_path / "run"
    EvolutionRun.create(folder, short_frog(), SMALL).run(max_generations=1)
    path = folder / CHECKPOINT_FILE
    original = path.read_bytes()
    rng = np.random.default_rng(0)
    for bit in rng.choice(len(original) * 8, size=50, replace=False):
        flip_bit(path, int(bit))
        with pytest.raises(RunFolderError, match=str(path).replace("\\", "\\\\")):
            EvolutionRun.resume(folder)
        path.write_bytes(original)
    assert EvolutionRun.resume(folder).optimizer.generation == 1


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda d: d["optimizer"].update(best_fitness=1.0), "does not match its SHA-256"),
        (lambda d: d.pop("arrays_sha256"), "does not match its SHA-256"),
        (lambda d: d.pop("sha256"), "does not match its SHA-256"),
    ],
)
def test_a_hand_edited_checkpoint_is_refused(tmp_path, edit, message):
    folder = tmp_path / "run"
    EvolutionRun.create(folder, short_frog(), SMALL).run(max_generations=1)
    path = folder / CHECKPOINT_FILE
    document = json.loads(path.read_text())
    edit(document)
    path.write_text(json.dumps(document))
    with pytest.raises(RunFolderError, match=message):
        EvolutionRun.resume(folder)


def test_a_hand_edited_run_json_is_refused(tmp_path):
    folder = tmp_path / "run"
    EvolutionRun.create(folder, short_frog(), SMALL)
    document = json.loads((folder / RUN_FILE).read_text())
    document["settings"]["seed"] = 4
    (folder / RUN_FILE).write_text(json.dumps(document))
    with pytest.raises(RunFolderError, match="does not match its SHA-256"):
        EvolutionRun.resume(folder)


def test_two_processes_cannot_work_on_one_run(tmp_path):
    from frog_addon.model import files

    folder = tmp_path / "run"
    EvolutionRun.create(folder, short_frog(), SMALL)
    first, second = EvolutionRun.resume(folder), EvolutionRun.resume(folder)
    with files.FolderLock(folder, "run"):  # as another process would hold it
        with pytest.raises(files.FolderBusyError, match="another process"):
            second.run(max_generations=1)
    first.run(max_generations=1)
    # the second went on from generation 0, which the first has moved past
    with pytest.raises(RunFolderError, match="changed since this run was opened"):
        second.run(max_generations=1)
    assert EvolutionRun.resume(folder).optimizer.generation == 1


def test_resuming_removes_the_temporaries_a_killed_run_left(tmp_path):
    folder = tmp_path / "run"
    EvolutionRun.create(folder, short_frog(), SMALL)
    stray = folder / ".checkpoint.json.0badc0de.tmp"
    stray.write_text("half a checkpoint")
    EvolutionRun.resume(folder).run(max_generations=1)
    assert not stray.exists()


def test_a_trajectory_is_current_only_for_its_checkpoints_best_network(tmp_path):
    from frog_addon.evolve.run_folder import trajectory_is_current
    from frog_addon.sim.trajectory import replay, save_trajectory

    folder = tmp_path / "run"
    run = EvolutionRun.create(folder, short_frog(), SMALL)
    run.run(max_generations=1)
    assert not trajectory_is_current(folder)  # none yet
    save_trajectory(replay(run.compiled, run.best_genome, SMALL.symmetric), folder)
    assert trajectory_is_current(folder)
    before = run.best_genome.copy()
    run.run()  # as evolve --resume --no-replay would
    assert not np.array_equal(before, run.best_genome)
    assert not trajectory_is_current(folder)


def test_a_run_whose_simulations_all_diverged_says_its_model_is_unstable():
    from frog_addon.evolve.history import unstable_model_message

    def history(diverged, best):
        pairs = zip(diverged, best, strict=True)
        return [{"n_diverged": d, "best_fitness_so_far": b, "evaluations": 10 * (i + 1)}
                for i, (d, b) in enumerate(pairs)]

    assert unstable_model_message([]) is None
    assert unstable_model_message(history([3, 2], [900.0, 850.0])) is None
    all_diverged = unstable_model_message(history([10, 10], [None, None]))
    assert "unstable: 20 of 20 simulations diverged (all of them)" in all_diverged
    assert "substeps" in all_diverged
    assert "unstable: 19 of 20" in unstable_model_message(history([10, 9], [None, 980.0]))


def test_two_new_runs_into_one_folder_at_once_leave_one_whole_run(tmp_path, monkeypatch):
    from frog_addon.model import files

    folder = tmp_path / "run"
    real_write = files.write_checked_json
    other = RunSettings(**{**SMALL.__dict__, "seed": 9})

    def meanwhile_another_process_creates_it(path, document):
        monkeypatch.setattr(files, "write_checked_json", real_write)
        EvolutionRun.create(folder, short_frog(), other)  # finishes first
        return real_write(path, document)

    monkeypatch.setattr(files, "write_checked_json", meanwhile_another_process_creates_it)
    with pytest.raises(RunFolderError, match="already holds a run"):
        EvolutionRun.create(folder, short_frog(), SMALL)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]
    resumed = EvolutionRun.resume(folder)
    assert resumed.settings == other
    assert resumed.run(max_generations=1).generation == 1


def test_a_run_does_not_go_on_with_other_physics_than_it_was_evolved_on(
    tmp_path, monkeypatch, capsys
):
    """A muscle run started before the per-mode physics (implicitfast, 10
    substeps) resumed after it would have gone on silently under Euler: the
    run's model.xml is compared with what this code builds."""
    from frog_addon.sim import mjcf, physics_options

    muscle_run = replace(SMALL, mode="muscle", generations=1)
    before = {"muscle": physics_options.PhysicsSettings(integrator="implicitfast"),
              "skeleton": physics_options.PHYSICS["skeleton"]}
    with monkeypatch.context() as old_code:
        old_code.setattr(mjcf, "PHYSICS", before)
        old_code.setitem(physics_options.DEFAULT_SUBSTEPS, "muscle", 10)
        EvolutionRun.create(tmp_path / "run", short_frog(), muscle_run, nthread=1).run()
    assert short_frog().environment.substeps is None  # the mode's default
    files_before = {p.name: p.read_bytes() for p in (tmp_path / "run").iterdir()}
    with pytest.raises(RunFolderError) as refused:
        EvolutionRun.resume(tmp_path / "run", generations=2)
    message = str(refused.value)
    assert "<option> integrator: 'implicitfast' in the run, 'Euler' now" in message
    assert "timestep" not in message  # both step at 1/600 s
    assert "--mode muscle --out NEW_FOLDER" in message
    with pytest.raises(ValueError, match="another model"):  # the bake refuses too
        best_trajectory(tmp_path / "run")
    from frog_addon.cli.main import EXIT_USER_ERROR, main

    assert main(["evolve", "--resume", str(tmp_path / "run")]) == EXIT_USER_ERROR
    assert "integrator: 'implicitfast' in the run" in capsys.readouterr().err
    assert {p.name: p.read_bytes() for p in (tmp_path / "run").iterdir()} == files_before
    # the same code goes on as before
    with monkeypatch.context() as old_code:
        old_code.setattr(mjcf, "PHYSICS", before)
        old_code.setitem(physics_options.DEFAULT_SUBSTEPS, "muscle", 10)
        EvolutionRun.resume(tmp_path / "run")


def test_mjcf_differences_names_attributes_and_ignores_the_last_digits_of_a_measured_value():
    from frog_addon.sim.mjcf import build_model, mjcf_differences

    xml = build_model(short_frog(), "muscle").xml
    assert mjcf_differences(xml, xml) == []
    assert mjcf_differences(xml.replace('pos="5.075 0 ', 'pos="5.07500000000001 0 '), xml) == []
    moved = mjcf_differences(xml.replace('pos="5.075 0 ', 'pos="5.08 0 '), xml)
    assert len(moved) == 1 and moved[0].startswith("<site name='light'> pos: '5.08 0 ")
    assert mjcf_differences("<mujoco", xml)[0].startswith("the recorded MJCF is not readable")
