"""`python -m frog_addon evolve` and `replay`."""

import errno
import os
import subprocess
import sys
from pathlib import Path

import pytest

from frog_addon.cli.evolve import EXIT_UNSTABLE
from frog_addon.cli.main import main
from frog_addon.evolve.run import best_trajectory
from frog_addon.evolve.run_folder import MUJOCO_LOG_FILE
from frog_addon.model import presets
from frog_addon.model.spec import save_spec
from frog_addon.sim.trajectory import load_trajectory

REPO_ROOT = Path(__file__).resolve().parents[2]
TINY = ["--hidden", "3", "--subpop-size", "4", "--trials", "1", "--seed", "2", "--threads", "2"]


def test_evolve_resume_and_replay(tmp_path, capsys):
    folder = tmp_path / "x"
    args = ["evolve", "--preset", "paper", "--mode", "skeleton", "--generations", "2"]
    assert main(args + TINY + ["--out", str(folder)]) == 0
    out = capsys.readouterr().out
    assert "finished: 2/2 generations" in out and "lower is better" in out
    assert "replayed the best network" in out
    first = load_trajectory(folder)

    assert main(["evolve", "--resume", str(folder), "--generations", "3"]) == 0
    assert "finished: 3/3 generations" in capsys.readouterr().out

    assert main(["replay", str(folder)]) == 0
    assert "trajectory.json" in capsys.readouterr().out
    assert load_trajectory(folder).fitness <= first.fitness


def test_user_errors_are_messages_not_tracebacks(tmp_path, capsys):
    assert main(["evolve", "--preset", "paper"]) == 2
    assert "--out" in capsys.readouterr().err
    assert main(["evolve", "--resume", str(tmp_path / "nothing")]) == 2
    err = capsys.readouterr().err
    assert "run.json" in err and "missing" in err
    assert main(["replay", str(tmp_path / "nothing")]) == 2
    # what ESP refuses is refused before the run folder is made
    folder = tmp_path / "small"
    assert main(["evolve", "--preset", "paper", "--subpop-size", "2", "--out", str(folder)]) == 2
    assert "subpop_size must be at least 4" in capsys.readouterr().err
    assert not folder.exists()


def test_module_entry_point_lists_the_engine_commands():
    result = subprocess.run(
        [sys.executable, "-m", "frog_addon", "--help"],
        cwd=REPO_ROOT,
        capture_output=True,
        text=True,
        check=True,
    )
    assert "evolve" in result.stdout and "replay" in result.stdout


def test_algorithm_is_chosen_at_the_start_and_kept_on_resume(tmp_path, capsys):
    folder = tmp_path / "c"
    args = ["evolve", "--preset", "paper", "--mode", "skeleton", "--generations", "1"]
    args.append("--no-replay")
    without_esp_options = ["--hidden", "3", "--seed", "2", "--threads", "2"]
    assert main(args + without_esp_options + ["--algorithm", "cosyne", "--out", str(folder)]) == 0
    out = capsys.readouterr().out
    assert "CoSyNE with 60 networks per generation" in out
    assert "40 evaluations" in out  # the first generation: the population, no children yet
    assert main(["evolve", "--resume", str(folder), "--algorithm", "esp"]) == 2
    assert "--algorithm esp (the run has 'cosyne')" in capsys.readouterr().err
    assert main(["evolve", "--resume", str(folder), "--generations", "2", "--no-replay"]) == 0
    assert "finished: 2/2 generations" in capsys.readouterr().out
    document = (folder / "checkpoint.json").read_text()
    assert '"format": "frog_addon.cosyne"' in document


def test_evolve_into_a_foreign_folder_is_refused_and_its_files_kept(tmp_path, capsys):
    folder = tmp_path / "w"
    folder.mkdir()
    (folder / "model.xml").write_text("<mujoco/>\n")
    (folder / "checkpoint-mine.npz").write_text("x\n")
    args = ["evolve", "--preset", "paper", "--generations", "1", *TINY, "--out", str(folder)]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "checkpoint-mine.npz, model.xml" in err
    assert (folder / "model.xml").read_text() == "<mujoco/>\n"
    assert (folder / "checkpoint-mine.npz").read_text() == "x\n"


def test_a_folder_an_older_version_left_without_a_checkpoint_is_explained(tmp_path, capsys):
    """Before run creation was atomic (issue 18), a crash between run.json and
    the first checkpoint.json left such a folder; neither --resume nor --out
    can use it, and the message says why and what to do."""
    folder = tmp_path / "stuck"
    args = ["evolve", "--preset", "paper", "--generations", "1", *TINY, "--no-replay"]
    assert main([*args, "--out", str(folder)]) == 0
    for name in ("checkpoint.json", *(p.name for p in folder.glob("checkpoint-*.npz"))):
        (folder / name).unlink()
    capsys.readouterr()
    before = {p.name: p.read_bytes() for p in folder.iterdir()}
    for attempt in (["evolve", "--resume", str(folder)], [*args, "--out", str(folder)]):
        assert main(attempt) == 2
        err = capsys.readouterr().err
        assert err.startswith("error: ") and "never saved its first checkpoint" in err, err
        assert "nothing was evolved in it" in err and "Traceback" not in err
        assert {p.name: p.read_bytes() for p in folder.iterdir()} == before


@pytest.mark.parametrize(
    "option, value",
    [("--generations", "0"), ("--generations", "-3"), ("--subpop-size", "2"),
     ("--stagnation", "0"), ("--seed", "-1"), ("--hidden", "0"), ("--threads", "-2")],
)
def test_impossible_settings_are_errors_naming_the_option(tmp_path, capsys, option, value):
    args = ["evolve", "--preset", "paper", *TINY, option, value, "--out", str(tmp_path / "x")]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {option}") and "Traceback" not in err
    assert not (tmp_path / "x").exists()


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("cli") / "run"
    args = ["evolve", "--preset", "paper", "--mode", "skeleton", "--generations", "1", *TINY]
    assert main(args + ["--out", str(folder)]) == 0
    return folder


@pytest.mark.parametrize(
    "options, named",
    [
        (["--seed", "5"], ["--seed 5 (the run has 2)"]),
        (["--hidden", "4", "--trials", "2"], ["--hidden 4 (the run has 3)", "--trials 2"]),
        (["--mode", "muscle"], ["--mode muscle (the run has 'skeleton')"]),
        (["--asymmetric"], ["--asymmetric (the run is symmetric)"]),
        (["--lesion-test"], ["--lesion-test (the run has none)"]),
        (["--subpop-size", "5", "--stagnation", "9"], ["--subpop-size 5", "--stagnation 9"]),
    ],
)
def test_resume_refuses_options_that_contradict_the_run(tiny_run, capsys, options, named):
    before = {p.name: p.read_bytes() for p in tiny_run.iterdir()}
    assert main(["evolve", "--resume", str(tiny_run), *options]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and all(name in err for name in named)
    assert "only --generations, --threads and the backend may change" in err
    assert {p.name: p.read_bytes() for p in tiny_run.iterdir()} == before


def test_resume_accepts_the_runs_own_settings_and_a_new_length(tiny_run, capsys):
    assert main(["evolve", "--resume", str(tiny_run), "--seed", "2", "--hidden", "3",
                 "--generations", "1", "--threads", "1"]) == 0
    assert "finished: 1/1 generations" in capsys.readouterr().out


def test_a_full_disk_during_replay_is_one_error_line(tiny_run, capsys, monkeypatch):
    before = {p.name: p.read_bytes() for p in tiny_run.iterdir()}

    def full_disk(descriptor):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "fsync", full_disk)
    assert main(["replay", str(tiny_run)]) == 2
    err = capsys.readouterr().err
    assert err == (
        f"error: No space left on device, {tiny_run / 'trajectory.npz'}; free some disk space "
        "and run the command again (a run goes on with evolve --resume)\n"
    )
    assert {p.name: p.read_bytes() for p in tiny_run.iterdir()} == before


def unstable_frog_file(folder: Path) -> Path:
    """The paper frog with 100 times its muscles' forces and one physics step per
    control step: valid, but every network makes it diverge."""
    spec = presets.paper_frog()
    for muscle in spec.muscles:
        muscle.max_force_n *= 100
    spec.environment.substeps = 1
    spec.environment.episode_steps = 20
    path = folder / "unstable.json"
    save_spec(spec, path)
    return path


def test_a_run_where_every_simulation_diverged_fails_and_writes_no_trajectory(
    tmp_path, capsys
):
    folder = tmp_path / "run"
    spec = unstable_frog_file(tmp_path)
    args = ["evolve", "--spec", str(spec), "--generations", "1", *TINY, "--out", str(folder)]
    assert main(args) == EXIT_UNSTABLE
    captured = capsys.readouterr()
    assert "error: the model is unstable: 4 of 4 simulations diverged (all of them)" in (
        captured.err
    )
    assert "holds no trajectory" in captured.err
    assert not (folder / "trajectory.json").exists()
    assert "QACC" in (folder / MUJOCO_LOG_FILE).read_text()  # MuJoCo's own words, kept
    assert main(["replay", str(folder)]) == 2
    assert "nothing worth replaying" in capsys.readouterr().err
    # what Blender's Bake and Bake Comparison call: refused, and still nothing replayed
    before = sorted(path.name for path in folder.iterdir())
    with pytest.raises(ValueError, match="nothing to bake: the model is unstable"):
        best_trajectory(folder)
    assert sorted(path.name for path in folder.iterdir()) == before


def test_mujoco_writes_no_log_file_into_the_current_folder(tmp_path):
    spec = unstable_frog_file(tmp_path)
    folder = tmp_path / "run"
    result = subprocess.run(
        [sys.executable, "-m", "frog_addon", "evolve", "--spec", str(spec), "--generations",
         "1", *TINY, "--out", str(folder)],
        cwd=tmp_path, capture_output=True, text=True,
        env={**os.environ, "PYTHONPATH": str(REPO_ROOT)},
    )
    assert result.returncode == EXIT_UNSTABLE, result.stderr
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
    assert "WARNING: Nan" not in result.stdout + result.stderr  # MuJoCo's own printing is off
    assert "MuJoCo: Nan, Inf or huge value in QACC" in (folder / MUJOCO_LOG_FILE).read_text()
