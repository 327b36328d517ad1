"""Kill a tiny `evolve` at each of its file operations, then finish every run.

Run by test_crash_points.py as `python crash_points.py WORKDIR` (or
`WORKDIR compare`: the same for a tiny comparison); prints one
JSON line: the number of file operations; per crash point, what the killed
process left ("absent": no run at --out, "run": a run folder), whether the
run, finished afterwards (`evolve --resume`, or `evolve --out` again where no
run was left), ended bit-identical to a run never killed, and the files its
folder holds then; the never-killed run's files; and what is left beside the
run folders (half-built runs nobody removed).

The process imports everything once and forks a child per crash point (fork
keeps each child cheap); a child counts the os-level file operations of the
core that change what is on disk (open, replace, rename, unlink, mkdir, rmdir,
ftruncate) and SIGKILLs itself just before operation N. Crash points are
picked by counting operations, never by time. fsync is not a crash point: a
SIGKILL loses nothing the kernel holds, so a kill just before an fsync leaves
the disk as a kill just after the operation before it (files.py's fsyncs are
for power losses, which this cannot simulate).
"""

import json
import os
import signal
import sys
from pathlib import Path

import numpy as np

from frog_addon.cli.main import main
from frog_addon.model import presets
from frog_addon.model.spec import save_spec

OPERATIONS = ("open", "replace", "rename", "unlink", "mkdir", "rmdir", "ftruncate")
# One generation already replaces a checkpoint (the creation's) and deletes the
# old arrays; a second would only repeat those operations.
GENERATIONS = 1
SETTINGS = ["--hidden", "2", "--subpop-size", "4", "--trials", "1", "--seed", "3",
            "--threads", "1", "--mode", "skeleton"]


def count_operations(kill_at: int | None) -> list[int]:
    """Wrap os's file operations: count them, SIGKILL before number `kill_at`."""
    count = [0]
    for name in OPERATIONS:
        real = getattr(os, name)

        def counted(*args, _real=real, **kwargs):
            count[0] += 1
            if count[0] == kill_at:
                os.kill(os.getpid(), signal.SIGKILL)
            return _real(*args, **kwargs)

        setattr(os, name, counted)
    return count


def evolve(spec: Path, folder: Path) -> int:
    return main(["evolve", "--spec", str(spec), "--generations", str(GENERATIONS), *SETTINGS,
                 "--out", str(folder)])


def in_child(work, kill_at: int | None) -> int:
    """Run `work()` in a forked child, operations counted (and killed at
    `kill_at`); the child's operation count, or -1 if it was killed."""
    reading, writing = os.pipe()
    pid = os.fork()
    if pid == 0:
        os.close(reading)
        sys.stdout = sys.stderr = open(os.devnull, "w")  # noqa: SIM115 (the child ends here)
        count = count_operations(kill_at)
        status = work()
        total = count[0]
        os.write(writing, json.dumps([status, total]).encode())
        os._exit(0)
    os.close(writing)
    _, wait_status = os.waitpid(pid, 0)
    report = os.read(reading, 100)
    os.close(reading)
    if os.WIFSIGNALED(wait_status):
        assert os.WTERMSIG(wait_status) == signal.SIGKILL
        return -1
    status, total = json.loads(report)
    assert status == 0, f"the evolve failed with status {status}"
    return total


def final_state(folder: Path):
    """What a finished run folder holds, without its wall times."""
    checkpoint = json.loads((folder / "checkpoint.json").read_text())
    history = [{k: v for k, v in entry.items() if k != "seconds"}
               for entry in checkpoint["history"]]
    with np.load(folder / checkpoint["arrays"]) as arrays:
        state = {name: arrays[name].tobytes() for name in arrays.files}
    with np.load(folder / "trajectory.npz") as arrays:
        trajectory = {name: arrays[name].tobytes() for name in arrays.files}
    return checkpoint["optimizer"], history, state, trajectory


def main_script(work: Path) -> None:
    spec_path = work / "frog.json"
    spec = presets.paper_frog(control_mode="skeleton")
    spec.environment.episode_steps = 5
    save_spec(spec, spec_path)
    reference = work / "reference"
    total = in_child(lambda: evolve(spec_path, reference), None)
    expected = final_state(reference)
    left = {}
    for kill_at in range(1, total + 1):
        folder = work / f"killed-at-{kill_at}"
        assert in_child(lambda f=folder: evolve(spec_path, f), kill_at) == -1
        left[kill_at] = "run" if folder.exists() else "absent"
    results = {}
    for kill_at, what in left.items():
        folder = work / f"killed-at-{kill_at}"
        with open(os.devnull, "w") as quiet:
            sys.stdout, sys.stderr = quiet, quiet
            try:
                if what == "run":
                    status = main(["evolve", "--resume", str(folder), "--threads", "1"])
                else:
                    status = evolve(spec_path, folder)
            finally:
                sys.stdout, sys.stderr = sys.__stdout__, sys.__stderr__
        same = status == 0 and final_state(folder) == expected
        names = sorted(p.name for p in folder.iterdir())
        results[kill_at] = {"left": what, "status": status, "same": same, "files": names}
    reference_files = sorted(p.name for p in reference.iterdir())
    leftovers = sorted(p.name for p in work.iterdir() if p.name.startswith("."))
    print(json.dumps({"operations": total, "crash_points": results,
                      "reference_files": reference_files, "leftovers": leftovers}))


COMPARE = ["compare", "--mode", "skeleton", "--generations", "1",
           "--hidden", "2", "--subpop-size", "4", "--trials", "1", "--seed-list", "3",
           "--episode-steps", "5", "--threads", "1"]


def compare(folder: Path) -> int:
    return main([*COMPARE, "--out", str(folder)])


def report_state(folder: Path):
    """What a finished report holds, without wall times: its run's final
    state, table.csv without the evolution seconds, the files it holds."""
    import csv

    rows = [{k: v for k, v in row.items() if k != "evolution_s"}
            for row in csv.DictReader((folder / "table.csv").open())]
    names = sorted(str(p.relative_to(folder)) for p in folder.rglob("*")
                   if p.is_file() and "runs" not in p.parts)
    return final_state(folder / "runs" / "skeleton-seed3"), rows, names


def compare_script(work: Path) -> None:
    """As main_script, for `compare`: killed at each of its file operations,
    then the same command again, which must end with the report a never
    killed comparison writes."""
    import shutil

    # a first comparison fills the caches on disk (matplotlib's fonts), so
    # that every child after it does the same file operations
    in_child(lambda: compare(work / "warm-up"), None)
    shutil.rmtree(work / "warm-up")
    reference = work / "reference"
    total = in_child(lambda: compare(reference), None)
    for kill_at in range(1, total + 1):
        folder = work / f"killed-at-{kill_at}"
        assert in_child(lambda f=folder: compare(f), kill_at) == -1, kill_at
    expected = report_state(reference)
    results = {}
    for kill_at in range(1, total + 1):
        folder = work / f"killed-at-{kill_at}"
        with open(os.devnull, "w") as quiet:
            sys.stdout, sys.stderr = quiet, quiet
            try:
                status = compare(folder)
            finally:
                sys.stdout, sys.stderr = sys.__stdout__, sys.__stderr__
        same = status == 0 and report_state(folder) == expected
        results[kill_at] = {"status": status, "same": same}
    leftovers = sorted(str(p.relative_to(work)) for p in work.rglob(".*"))
    print(json.dumps({"operations": total, "crash_points": results, "leftovers": leftovers}))


if __name__ == "__main__":
    if sys.argv[2:] == ["compare"]:
        compare_script(Path(sys.argv[1]))
    else:
        main_script(Path(sys.argv[1]))
