"""Every bad input is one `error:` line and exit status 2, checked before any
folder is made (so a refused command leaves nothing that refuses the
corrected one), and the messages say what is true."""

import csv
import io
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from frogs import replayed_run, short_frog, straight_arm

from frog_addon.cli import main as cli
from frog_addon.evolve.run import EvolutionRun, best_trajectory
from frog_addon.evolve.run_folder import trajectory_is_current
from frog_addon.evolve.run_settings import RunSettings
from frog_addon.experiment.compare import COMPARE_FILE
from frog_addon.experiment.settings import CompareSettings
from frog_addon.model import files
from frog_addon.model.spec import save_spec

REPO_ROOT = Path(__file__).resolve().parents[2]
HUGE = str(10**30)
TINY_COMPARE = ["--seeds", "1", "--generations", "1", "--hidden", "2", "--subpop-size", "4",
                "--trials", "1", "--episode-steps", "5", "--mode", "skeleton", "--threads", "1"]


def error_line(capsys) -> str:
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.startswith("error: ")]
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


@pytest.mark.parametrize("option", [
    ["--hidden", str(10**11)], ["--subpop-size", HUGE], ["--trials", HUGE],
    ["--threads", str(10**6)],
])
def test_evolve_refuses_what_the_machine_cannot_hold_before_making_a_folder(
        option, tmp_path, capsys):
    out = tmp_path / "run"
    status = cli.main(["evolve", "--preset", "paper", *option, "--out", str(out)])
    assert status == cli.EXIT_USER_ERROR
    line = error_line(capsys)
    assert option[0] in line or "memory" in line
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("option", [
    ["--hidden", str(10**11)], ["--trials", HUGE], ["--seeds", str(10**12)],
    ["--threads", str(10**6)], ["--threads", "-1"], ["--seed-list", ""],
    ["--episode-steps", str(10**6)],
])
def test_compare_refuses_bad_settings_before_making_its_folder(option, tmp_path, capsys):
    out = tmp_path / "report"
    status = cli.main(["compare", "--seeds", "1", *option, "--out", str(out)])
    assert status == cli.EXIT_USER_ERROR
    error_line(capsys)
    assert not out.exists()


def test_a_folder_a_refused_comparison_left_takes_the_corrected_command(tmp_path, capsys):
    out = tmp_path / "report"
    out.mkdir()
    # what an earlier version left when it refused a comparison late
    refused = CompareSettings(seeds=(1,), n_hidden=10**11, modes=("skeleton",))
    files.write_checked_json(out / COMPARE_FILE, {
        "format": "frog_addon.compare", "version": 2, "settings": refused.to_json(),
        "invocations": [{"command": "compare --hidden 100000000000", "started_utc": "x",
                         "machine": "y", "report_only": False}],
    })
    assert cli.main(["compare", *TINY_COMPARE, "--out", str(out)]) == 0
    document = files.read_checked_json(out / COMPARE_FILE, "compare.json")
    assert document["settings"]["n_hidden"] == 2 and len(document["invocations"]) == 2


@pytest.mark.parametrize("algorithm", ["cosyne", "cmaes"])
@pytest.mark.parametrize("option", [["--trials", "2"], ["--subpop-size", "5"],
                                    ["--stagnation", "3"]])
def test_esp_options_are_refused_for_another_algorithm(algorithm, option, tmp_path, capsys):
    for command in (["evolve", "--preset", "paper"], ["compare", "--seeds", "1"]):
        out = tmp_path / command[0]
        status = cli.main([*command, "--algorithm", algorithm, *option, "--out", str(out)])
        assert status == cli.EXIT_USER_ERROR
        assert f"{option[0]}: ESP's options" in error_line(capsys)
        assert not out.exists()


def test_moment_arms_refuses_a_figure_it_cannot_write(tmp_path, capsys):
    plot = tmp_path / "x.txt"
    status = cli.main(["moment-arms", "--preset", "paper", "--plot", str(plot)])
    assert status == cli.EXIT_USER_ERROR
    assert ".png, .pdf, .svg" in error_line(capsys)
    assert not plot.exists()


def test_moment_arms_of_a_model_without_a_hinge_is_an_error_line(tmp_path, capsys):
    spec = straight_arm()
    spec.joints, spec.muscles = [], []
    spec.bodies = spec.bodies[:1]
    path = tmp_path / "no-hinge.json"
    save_spec(spec, path)
    status = cli.main(["moment-arms", "--spec", str(path), "--csv", str(tmp_path / "a.csv")])
    assert status == cli.EXIT_USER_ERROR
    assert "no hinge" in error_line(capsys)


def test_a_joint_named_twice_is_swept_once(tmp_path):
    once, twice = tmp_path / "once.csv", tmp_path / "twice.csv"
    assert cli.main(["moment-arms", "--preset", "paper", "--joint", "knee.L",
                     "--csv", str(once)]) in (0, cli.EXIT_USER_ERROR)
    assert cli.main(["moment-arms", "--preset", "paper", "--joint", "knee.L", "--joint",
                     "knee.L", "--csv", str(twice)]) in (0, cli.EXIT_USER_ERROR)
    rows = list(csv.reader(io.StringIO(twice.read_text())))
    assert len(rows) > 1 and twice.read_text() == once.read_text()


@pytest.mark.skipif(sys.platform == "win32", reason="FIFOs are POSIX")
def test_validate_refuses_a_fifo_without_waiting_on_it(tmp_path, capsys):
    fifo = tmp_path / "frog.json"
    os.mkfifo(fifo)
    assert cli.main(["validate", str(fifo)]) == cli.EXIT_USER_ERROR
    err = capsys.readouterr().err
    assert err.startswith(f"error: {fifo} cannot be read") and "a FIFO, not a regular file" in err


@pytest.mark.parametrize("damage", [
    {"settings": "seeds 1-5"}, {"invocations": {"not": "a list"}}, {"invocations": [3]},
])
def test_a_compare_json_with_a_valid_checksum_but_wrong_types_is_an_error_line(
        damage, tmp_path, capsys):
    settings = CompareSettings(seeds=(1,), generations=1, n_hidden=2, subpop_size=4,
                               trials_per_neuron=1, episode_steps=5, modes=("skeleton",))
    document = {"format": "frog_addon.compare", "version": 2, "settings": settings.to_json(),
                "invocations": [], **damage}
    files.write_checked_json(tmp_path / COMPARE_FILE, document)
    assert cli.main(["compare", *TINY_COMPARE, "--out", str(tmp_path)]) == cli.EXIT_USER_ERROR
    assert "compare.json: 'settings' must be a JSON object" in error_line(capsys)


# A Ctrl-C while a compiled module is imported: Python raises the
# KeyboardInterrupt from the import, a pybind11 module "ImportError:
# initialization failed" caused by it. Both are made here by an import hook,
# so that no test depends on when a signal arrives.
INTERRUPTING_IMPORT = """
import sys
class Interrupt:
    def find_spec(self, name, path=None, target=None):
        if name == "mujoco":
            if {wrapped}:
                try:
                    raise KeyboardInterrupt
                except KeyboardInterrupt as interrupt:
                    raise ImportError("initialization failed") from interrupt
            raise KeyboardInterrupt
sys.meta_path.insert(0, Interrupt())
from frog_addon.cli.main import main
sys.exit(main(sys.argv[1:]))
"""


@pytest.mark.parametrize("wrapped", [False, True])
def test_a_ctrl_c_while_starting_is_an_error_line(wrapped, tmp_path):
    result = subprocess.run(
        [sys.executable, "-c", INTERRUPTING_IMPORT.format(wrapped=wrapped), "evolve",
         "--preset", "paper", "--out", str(tmp_path / "run")],
        cwd=REPO_ROOT, capture_output=True, text=True,
        env={**os.environ, "PYTHONPATH": str(REPO_ROOT)},
    )
    assert result.returncode == cli.EXIT_USER_ERROR, result.stderr
    assert result.stderr.startswith("error: interrupted (Ctrl-C) before the command got to work")
    assert "Traceback" not in result.stderr
    assert not (tmp_path / "run").exists()


SETTINGS = RunSettings(mode="skeleton", generations=3, n_hidden=2, subpop_size=4,
                       trials_per_neuron=1, seed=2)


@pytest.fixture(scope="module")
def half_run(tmp_path_factory):
    """A run two generations into three, replayed."""
    return replayed_run(tmp_path_factory.mktemp("bad-input") / "run", SETTINGS, generations=2)


def test_resume_refuses_fewer_generations_than_done(half_run, tmp_path, capsys):
    folder = Path(shutil.copytree(half_run, tmp_path / "run"))
    status = cli.main(["evolve", "--resume", str(folder), "--generations", "1"])
    assert status == cli.EXIT_USER_ERROR
    assert "the run has evaluated 2 generations already; give 2 or more" in error_line(capsys)


def test_a_deleted_trajectory_npz_is_replayed_again(half_run, tmp_path):
    folder = Path(shutil.copytree(half_run, tmp_path / "run"))
    fitness = json.loads((folder / "trajectory.json").read_text())["fitness"]
    (folder / "trajectory.npz").unlink()
    assert not trajectory_is_current(folder)
    trajectory, _ = best_trajectory(folder)
    assert trajectory.fitness == fitness and (folder / "trajectory.npz").is_file()
    assert trajectory_is_current(folder)


def test_replay_refuses_a_run_another_process_holds(half_run, tmp_path, capsys):
    folder = Path(shutil.copytree(half_run, tmp_path / "run"))
    (folder / "trajectory.json").unlink()
    with files.FolderLock(folder, "run"):  # as a live evolve holds it
        assert cli.main(["replay", str(folder)]) == cli.EXIT_USER_ERROR
    assert "another process" in error_line(capsys)
    assert not (folder / "trajectory.json").exists()


def test_resuming_an_unstarted_run_too_big_for_the_machine_says_what_to_do(tmp_path, capsys):
    """An earlier version checked the memory a run needs only while evolving:
    `--trials 10**30` left a run of generation 0 that could not go on.
    Resuming it says that nothing is lost by starting again (a new run never
    replaces a folder's run: another process may be about to start it)."""
    folder = tmp_path / "run"
    EvolutionRun.create(folder, short_frog(steps=5), SETTINGS, nthread=1)
    document = files.read_checked_json(folder / "run.json", "run.json")
    document["settings"]["trials_per_neuron"] = 10**30
    files.write_checked_json(folder / "run.json", document)
    before = {p.name: p.read_bytes() for p in folder.iterdir()}
    assert cli.main(["evolve", "--resume", str(folder)]) == cli.EXIT_USER_ERROR
    line = error_line(capsys)
    assert "the run needs at least" in line and "nothing is lost by deleting the folder" in line
    assert {p.name: p.read_bytes() for p in folder.iterdir()} == before
