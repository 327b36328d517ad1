"""A SIGKILL at every file operation of `evolve` leaves no run or a resumable one
(crash_points.py does the killing; see its docstring)."""

import errno
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent


def crash_report(tmp_path, *command):
    """What crash_points.py found killing `command` (its arguments after the
    work folder) at each of its file operations, over 30 of them."""
    result = subprocess.run(
        [sys.executable, str(HERE / "crash_points.py"), str(tmp_path), *command],
        cwd=HERE.parents[1], capture_output=True, text=True,
        env={**os.environ, "PYTHONPATH": str(HERE.parents[1])},
    )
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["operations"] > 30 and len(report["crash_points"]) == report["operations"]
    return report


@pytest.mark.skipif(sys.platform == "win32", reason="forks a child per crash point")
def test_every_crash_point_leaves_no_run_or_one_that_resumes_bit_identically(tmp_path):
    report = crash_report(tmp_path)
    points = report["crash_points"]
    wrong = {at: point for at, point in points.items() if not point["same"]}
    assert wrong == {}
    # both outcomes occur: a kill while the run is built leaves none
    assert {point["left"] for point in points.values()} == {"absent", "run"}
    assert all(point["files"] == report["reference_files"] for point in points.values())
    assert report["leftovers"] == []


@pytest.mark.slow
@pytest.mark.skipif(sys.platform == "win32", reason="forks a child per crash point")
def test_a_comparison_killed_at_any_file_operation_is_finished_by_the_same_command(tmp_path):
    report = crash_report(tmp_path, "compare")
    points = report["crash_points"]
    assert {at: point for at, point in points.items() if not point["same"]} == {}
    assert report["leftovers"] == []


ALGORITHM_OPTIONS = {"esp": ["--subpop-size", "4", "--trials", "1"], "cosyne": [], "cmaes": []}


@pytest.mark.skipif(not Path("/proc/self/fd").is_dir(), reason="names a descriptor by /proc")
@pytest.mark.parametrize("algorithm", ["esp", "cosyne", "cmaes"])
def test_a_full_disk_mid_checkpoint_keeps_the_last_complete_generation(
        algorithm, tmp_path, capsys, monkeypatch):
    """The disk fills while generation 2's checkpoint is written: an `error:`
    line and exit status 2 say the folder keeps generation 1, which it does,
    and `--resume` then ends as a run the disk never stopped."""
    from crash_points import final_state

    from frog_addon.cli.main import main
    from frog_addon.model import presets
    from frog_addon.model.spec import save_spec

    spec = presets.paper_frog(control_mode="skeleton")
    spec.environment.episode_steps = 5
    save_spec(spec, tmp_path / "frog.json")
    command = ["evolve", "--spec", str(tmp_path / "frog.json"), "--generations", "3",
               "--hidden", "2", "--seed", "3", "--threads", "1", "--algorithm", algorithm,
               *ALGORITHM_OPTIONS[algorithm]]
    assert main([*command, "--out", str(tmp_path / "reference")]) == 0
    real_fsync = os.fsync

    def full_disk(descriptor):
        if "checkpoint-000002.npz" in os.readlink(f"/proc/self/fd/{descriptor}"):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        real_fsync(descriptor)

    monkeypatch.setattr(os, "fsync", full_disk)
    folder = tmp_path / "full"
    capsys.readouterr()
    assert main([*command, "--out", str(folder)]) == 2
    err = capsys.readouterr().err
    assert (f"\nerror: {os.strerror(errno.ENOSPC)}, {folder / 'checkpoint-000002.npz'}; free "
            "some disk space") in err, err
    assert "keeps the last complete generation (1)" in err
    assert len(json.loads((folder / "checkpoint.json").read_text())["history"]) == 1
    monkeypatch.setattr(os, "fsync", real_fsync)
    assert main(["evolve", "--resume", str(folder), "--threads", "1"]) == 0
    assert final_state(folder) == final_state(tmp_path / "reference")
