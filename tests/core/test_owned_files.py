"""No command writes outside what it owns: a report, an example or a replay
goes only into a new or empty folder or one of its own kind; a lock that is a
link is not followed; a write never replaces a link, a FIFO or a device; an
empty path is refused."""

import json
import os
import shutil
import stat
import sys
from pathlib import Path

import pytest
from frogs import short_frog

from frog_addon.cli import main as cli
from frog_addon.evolve.example_runs import EXAMPLE_FILE, shipped_examples
from frog_addon.evolve.run import EvolutionRun
from frog_addon.evolve.run_settings import RunSettings
from frog_addon.model import files

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="links and FIFOs of POSIX")

SETTINGS = RunSettings(mode="skeleton", generations=2, n_hidden=2, subpop_size=4,
                       trials_per_neuron=1, seed=1)


def snapshot(folder: Path) -> dict:
    """Every entry under `folder`: a file's bytes, a link's target, a folder's mark."""
    found = {}
    for path in sorted(folder.rglob("*")):
        key = str(path.relative_to(folder))
        if path.is_symlink():
            found[key] = ("link", os.readlink(path))
        elif path.is_dir():
            found[key] = "folder"
        elif stat.S_ISFIFO(path.lstat().st_mode):
            found[key] = "fifo"
        else:
            found[key] = path.read_bytes()
    return found


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """A run one generation into two (unfinished) and a finished one, each replayed."""
    base = tmp_path_factory.mktemp("runs")
    unfinished = EvolutionRun.create(base / "unfinished", short_frog(steps=5), SETTINGS,
                                     nthread=1)
    unfinished.run(max_generations=1)
    unfinished.replay_best()
    finished = EvolutionRun.create(base / "finished", short_frog(steps=5), SETTINGS, nthread=1)
    finished.run()
    finished.replay_best()
    return {"unfinished": unfinished.folder, "finished": finished.folder}


def copied(folder: Path, tmp_path: Path) -> Path:
    return Path(shutil.copytree(folder, tmp_path / folder.name, symlinks=True))


def test_compare_refuses_a_folder_of_the_users_files(tmp_path, capsys):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "summary.md").write_text("my notes\n")
    (out / "table.csv").write_text("my,table\n")
    before = snapshot(out)
    status = cli.main(["compare", "--seeds", "1", "--generations", "1", "--out", str(out)])
    assert status == cli.EXIT_USER_ERROR
    error = capsys.readouterr().err
    assert error.startswith(f"error: {out}: not empty (summary.md, table.csv)")
    assert snapshot(out) == before


def test_a_lock_that_is_a_link_is_not_followed(tmp_path):
    victim = tmp_path / "victim.txt"
    victim.write_text("the user's\n")
    folder = tmp_path / "received"
    folder.mkdir()
    (folder / files.LOCK_NAME).symlink_to(victim)
    with pytest.raises(files.NotRegularFileError, match="a symbolic link"):
        files.FolderLock(folder).acquire()
    assert victim.read_text() == "the user's\n"
    assert (folder / files.LOCK_NAME).is_symlink()


def test_a_run_received_with_a_linked_lock_is_refused_and_left_alone(runs, tmp_path, capsys):
    folder = copied(runs["unfinished"], tmp_path)
    victim = tmp_path / "victim.txt"
    victim.write_text("the user's\n")
    (folder / files.LOCK_NAME).symlink_to(victim)
    before = snapshot(folder)
    assert cli.main(["evolve", "--resume", str(folder), "--threads", "1"]) == cli.EXIT_USER_ERROR
    assert f"{folder / files.LOCK_NAME}: a symbolic link" in capsys.readouterr().err
    assert victim.read_text() == "the user's\n" and snapshot(folder) == before


def test_a_lock_that_is_a_fifo_is_refused(tmp_path):
    os.mkfifo(tmp_path / files.LOCK_NAME)
    with pytest.raises(files.NotRegularFileError, match="a FIFO"):
        files.FolderLock(tmp_path).acquire()


@pytest.mark.parametrize("kind", ["fifo", "link", "dangling link", "link loop"])
def test_a_write_never_replaces_a_link_or_a_special_file(tmp_path, kind):
    target = tmp_path / "table.csv"
    victim = tmp_path / "victim.csv"
    victim.write_text("the user's\n")
    if kind == "fifo":
        os.mkfifo(target)
    elif kind == "link":
        target.symlink_to(victim)
    elif kind == "dangling link":
        target.symlink_to(tmp_path / "nowhere.csv")
    else:
        target.symlink_to(target)
    before = snapshot(tmp_path)
    with pytest.raises(files.NotRegularFileError) as error:
        files.write_text(target, "new\n")
    message = str(error.value)
    assert message.startswith(f"{target}: ") and ".tmp" not in message
    assert snapshot(tmp_path) == before


def test_moment_arms_does_not_turn_a_fifo_into_a_file(tmp_path, capsys):
    fifo = tmp_path / "full"
    os.mkfifo(fifo)  # what /dev/full stands for: a special file the user names
    status = cli.main(["moment-arms", "--preset", "paper", "--joint", "knee.L",
                       "--csv", str(fifo)])
    assert status == cli.EXIT_USER_ERROR
    assert f"error: {fifo}: a FIFO, not a regular file" in capsys.readouterr().err
    assert stat.S_ISFIFO(fifo.lstat().st_mode)


def test_example_refuses_a_users_example_json(runs, tmp_path, capsys):
    out = tmp_path / "mine"
    out.mkdir()
    (out / EXAMPLE_FILE).write_text('{"my": "example"}\n')
    before = snapshot(out)
    status = cli.main(["example", str(runs["finished"]), "--out", str(out),
                       "--description", "a tiny run"])
    assert status == cli.EXIT_USER_ERROR
    assert "not an example run of frog_addon" in capsys.readouterr().err
    assert snapshot(out) == before


def test_example_replaces_its_own_kind(runs, tmp_path):
    out = tmp_path / "example"
    for description in ("first", "second"):
        assert cli.main(["example", str(runs["finished"]), "--out", str(out),
                         "--description", description]) == 0
    assert json.loads((out / EXAMPLE_FILE).read_text())["description"] == "second"


def test_example_refuses_an_unfinished_run(runs, tmp_path, capsys):
    out = tmp_path / "example"
    status = cli.main(["example", str(runs["unfinished"]), "--out", str(out),
                       "--description", "half a run"])
    assert status == cli.EXIT_USER_ERROR
    assert "the run is not finished (1/2 generations)" in capsys.readouterr().err
    assert not out.exists()


def test_replaying_an_example_into_a_run_is_refused(runs, tmp_path, capsys):
    run = copied(runs["finished"], tmp_path)
    before = snapshot(run)
    example = shipped_examples()[0]
    assert cli.main(["replay", str(example), "--out", str(run)]) == cli.EXIT_USER_ERROR
    assert "holds run.json" in capsys.readouterr().err
    assert snapshot(run) == before


TINY = ["--generations", "1", "--hidden", "2", "--subpop-size", "4", "--trials", "1",
        "--mode", "skeleton", "--threads", "1"]


@pytest.mark.parametrize("command", [
    ["compare", "--seeds", "1", *TINY, "--episode-steps", "5", "--out"],
    ["evolve", "--preset", "paper", *TINY, "--no-replay", "--out"],
    ["export", "--preset", "paper", "-o"],
    ["moment-arms", "--preset", "paper", "--csv"],
    ["replay", "examples/runs/paper-muscle", "--out"],
])
def test_an_empty_path_is_refused(command, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as exit_:
        cli.main([*command, ""])
    assert exit_.value.code == cli.EXIT_USER_ERROR
    assert "an empty path" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_a_linked_out_folder_is_named_as_a_link(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    (tmp_path / "link").symlink_to(tmp_path / "empty")
    status = cli.main(["evolve", "--preset", "paper", "--out", str(tmp_path / "link")])
    assert status == cli.EXIT_USER_ERROR
    assert f"{tmp_path / 'link'}: a symbolic link (to {tmp_path / 'empty'})" \
        in capsys.readouterr().err
