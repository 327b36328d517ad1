"""Folders written by commit d344828 (tests/fixtures/run_format_v1: run.json and
checkpoint.json of format version 1, trajectories of version 2, compare.json
of version 1, none with a checksum) keep working: they resume, replay, report
and load as examples, and the next write gives them their checksums.

The bit-for-bit comparisons with d344828's own numbers hold on the numerics
that made the fixture (docs/engine.md, "What remains machine-dependent"), as
docs/results.md's check and the shipped example runs do."""

import hashlib
import json
import os
import shutil
from pathlib import Path

import pytest

from frog_addon.cli.main import main
from frog_addon.evolve.example_runs import ExampleError, load_example
from frog_addon.evolve.run import EvolutionRun, best_trajectory
from frog_addon.evolve.run_folder import read_run_folder, trajectory_is_current
from frog_addon.experiment.compare import Comparison
from frog_addon.experiment.settings import CompareSettings
from frog_addon.sim.mjcf import build_model, mjcf_differences
from frog_addon.sim.physics_options import DEFAULT_JOINT_LIMITS, MUJOCO_JOINT_LIMITS
from frog_addon.sim.trajectory import load_trajectory, read_trajectory_meta, replay

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures" / "run_format_v1"


def copied(name: str, tmp_path: Path) -> Path:
    return Path(shutil.copytree(FIXTURES / name, tmp_path / name))


def versions(folder: Path) -> dict[str, int]:
    return {
        name: json.loads((folder / name).read_text())["version"]
        for name in ("run.json", "checkpoint.json", "trajectory.json")
    }


def replayed_after_the_checkpoint(folder: Path, after: bool) -> None:
    """Set the file times d344828's rule reads (the trajectory saved after the
    last checkpoint, or before it); a checkout or copy keeps no order."""
    checkpoint = (folder / "checkpoint.json").stat().st_mtime
    os.utime(folder / "trajectory.json", (checkpoint, checkpoint + (10 if after else -10)))


def test_a_d344828_run_resumes_as_d344828_continued_it_and_gets_checksums(tmp_path):
    folder = copied("run", tmp_path)
    assert versions(folder) == {"run.json": 1, "checkpoint.json": 1, "trajectory.json": 2}
    expected = json.loads((FIXTURES / "continued.json").read_text())
    run = EvolutionRun.resume(folder, generations=3, nthread=1)
    assert run.run().state == "finished"
    assert [{k: v for k, v in entry.items() if k != "seconds"} for entry in run.history] == (
        expected["history"]
    )
    genome = run.best_genome.astype("float64")
    assert list(genome.shape) == expected["best_genome_shape"]
    assert hashlib.sha256(genome.tobytes()).hexdigest() == expected["best_genome_float64_sha256"]
    # the writes of the resume gave run.json and checkpoint.json their checksums
    for name in ("run.json", "checkpoint.json"):
        document = json.loads((folder / name).read_text())
        assert document["version"] == 2 and len(document["sha256"]) == 64, name
    assert read_run_folder(folder)[0].generations == 3
    # the old trajectory shows generation 2's best, older than the checkpoint now:
    # replaying writes one of version 3, tied to the new best network
    assert not trajectory_is_current(folder)
    trajectory, _ = best_trajectory(folder)
    assert trajectory.fitness == run.best_fitness
    assert read_trajectory_meta(folder)["version"] == 3 and trajectory_is_current(folder)


def test_a_d344828_trajectory_is_current_by_d344828s_rule(tmp_path):
    folder = copied("run", tmp_path)
    before = {p.name: p.read_bytes() for p in folder.iterdir()}
    replayed_after_the_checkpoint(folder, after=True)
    assert trajectory_is_current(folder)
    trajectory, _ = best_trajectory(folder)  # read as it is: nothing written
    assert trajectory.genome_sha256 is None and trajectory.fitness == load_trajectory(
        FIXTURES / "run"
    ).fitness
    assert {p.name: p.read_bytes() for p in folder.iterdir()} == before
    replayed_after_the_checkpoint(folder, after=False)  # as --resume --no-replay left it
    assert not trajectory_is_current(folder)
    replayed, _ = best_trajectory(folder)
    assert replayed.fitness == trajectory.fitness and replayed.genome_sha256 is not None


def test_the_cli_replays_and_resumes_a_d344828_run(tmp_path, capsys):
    folder = copied("run", tmp_path)
    assert main(["replay", str(folder)]) == 0
    assert "replayed the best network" in capsys.readouterr().out
    assert main(["evolve", "--resume", str(folder), "--generations", "3", "--threads", "1"]) == 0
    assert versions(folder) == {"run.json": 2, "checkpoint.json": 2, "trajectory.json": 3}


def test_a_d344828_example_replays_to_its_recorded_fitness_on_its_physics_step(tmp_path):
    """d344828's muscle frog stepped 7 times per control step, today's 10; its
    example does not record it (today's do), so the replay finds it: at 10 the
    fitness is not the recorded one, at 7 it is, bit for bit, and the
    example's spec then says 7. Its files are not changed."""
    folder = copied("example", tmp_path)
    before = {p.name: p.read_bytes() for p in folder.iterdir()}
    example = load_example(folder)
    assert example.spec.environment.substeps is None
    # nor its joint limits: MuJoCo's own, as every model had then
    assert example.spec.environment.joint_limits == MUJOCO_JOINT_LIMITS
    model = build_model(example.spec, "muscle")
    at_today = replay(model, example.genome, example.settings.symmetric)
    assert at_today.fitness != example.fitness  # the physics step matters here
    assert example.replay().fitness == example.fitness
    assert example.spec.environment.substeps == 7
    assert example.fitness == EvolutionRun.resume(copied("run", tmp_path), nthread=1).best_fitness
    assert {p.name: p.read_bytes() for p in folder.iterdir()} == before


def test_an_example_that_replays_at_neither_step_names_both(tmp_path):
    folder = copied("example", tmp_path)
    document = json.loads((folder / "example.json").read_text())
    document["fitness"] += 1e-9
    (folder / "example.json").write_text(json.dumps(document))
    with pytest.raises(ExampleError) as refused:
        load_example(folder).replay()
    assert "and at the 7 earlier substeps" in str(refused.value)
    assert "today's default is 10" in str(refused.value)


def test_a_d344828_comparison_reports_and_gets_its_checksum(tmp_path, capsys):
    folder = copied("compare", tmp_path)
    for run in (folder / "runs").iterdir():
        replayed_after_the_checkpoint(run, after=True)
    document = json.loads((folder / "compare.json").read_text())
    assert document["version"] == 1 and "sha256" not in document
    arguments = ["compare", "--seeds", "1", "--generations", "1", "--subpop-size", "4",
                 "--trials", "2", "--hidden", "3", "--episode-steps", "10", "--threads", "1",
                 "--out", str(folder), "--report-only"]  # fmt: skip
    assert main(arguments) == 0
    assert "(2 runs)" in capsys.readouterr().out
    document = json.loads((folder / "compare.json").read_text())
    assert document["version"] == 2 and len(document["invocations"]) == 2
    # read back with its checksum, by the next invocation
    settings = CompareSettings.from_json(document["settings"])
    report = Comparison(folder, settings, nthread=1, log=lambda _: None).run(report_only=True)
    assert len(report.rows) == 2 and report.missing == []
    for run in (folder / "runs").iterdir():  # current by d344828's rule: not replayed again
        assert json.loads((run / "trajectory.json").read_text())["version"] == 2


def test_a_d344828_run_is_not_continued_beside_new_runs_of_todays_physics(tmp_path, capsys):
    """d344828's runs had MuJoCo's own joint limits, its muscle run 7 physics
    substeps per control step; a comparison that would go on beside them
    (their other runs, or new ones) is refused with what differs and what to
    do, and nothing in the folder changes."""
    arguments = ["compare", "--seeds", "1", "--generations", "1", "--subpop-size", "4",
                 "--trials", "2", "--hidden", "3", "--episode-steps", "10", "--threads", "1"]
    for name in ("compare", "muscle-only"):
        folder = copied("compare", tmp_path / name)
        if name == "muscle-only":  # the muscle run is checked first then
            shutil.rmtree(folder / "runs" / "skeleton-seed1")
        before = {p: p.read_bytes() for p in folder.rglob("*") if p.is_file()}
        assert main([*arguments, "--out", str(folder)]) != 0
        error = capsys.readouterr().err
        assert "error:" in error and "--report-only" in error
        assert "with the joint limits solref 0.02 1, solimp 0.9 0.95 0.001 0.5 2, margin 0 deg" in (
            error)
        if name == "muscle-only":
            assert "evolved at 7 physics substeps per control step" in error
        assert {p: p.read_bytes() for p in folder.rglob("*") if p.is_file()} == before


def test_a_d344828_run_keeps_mujocos_joint_limits_which_its_model_xml_records(tmp_path):
    """d344828's model.xml has no limit attributes (MuJoCo's own limits); its
    spec.json leaves them to the default, which is other limits now: the run
    is read with MuJoCo's, so its model is still the one it was evolved on,
    and it goes on bit for bit (test above)."""
    folder = copied("run", tmp_path)
    settings, spec = read_run_folder(folder)
    assert json.loads((folder / "spec.json").read_text())["spec"]["environment"].get(
        "joint_limits") is None
    assert DEFAULT_JOINT_LIMITS[settings.mode] != MUJOCO_JOINT_LIMITS
    assert spec.environment.joint_limits == MUJOCO_JOINT_LIMITS
    built = build_model(spec, settings.mode).xml
    assert mjcf_differences((folder / "model.xml").read_text(encoding="utf-8"), built) == []


def test_a_run_json_naming_another_algorithm_than_its_checkpoint_is_refused(tmp_path, capsys):
    folder = copied("run", tmp_path)
    run = json.loads((folder / "run.json").read_text())
    run["settings"]["algorithm"] = "cosyne"  # version 1: no checksum tells the edit
    (folder / "run.json").write_text(json.dumps(run, indent=2))
    before = {p.name: p.read_bytes() for p in folder.iterdir()}
    assert main(["evolve", "--resume", str(folder), "--generations", "3"]) == 2
    err = capsys.readouterr().err
    assert "holds ESP's state, but" in err and "says the run is CoSyNE's" in err, err
    assert {p.name: p.read_bytes() for p in folder.iterdir()} == before
