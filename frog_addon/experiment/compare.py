"""The paper's experiment: skeleton control against muscle control, with figures.

Runs ESP for both control modes on the same frog, with the same seeds and the
same evaluation budget (Table 2 by default), one run folder per seed and mode,
and writes a report: fitness curves, the best frogs' head paths (side view,
like the paper's Fig. 3), a table of metrics per run, and summary.md. This
module runs the experiment; settings.py holds what it is run with, report.py
the tables and summary, plots.py the figures.

  settings = CompareSettings(seeds=(1, 2, 3, 4, 5), generations=100)
  report = Comparison("reports/x", settings).run()      # resumes unfinished runs
  report.rows                                           # one RunRow per seed and mode
  Comparison("reports/x", settings, run_tasks=RayRunTasks("auto")).run()
                                # every run one Ray task at once (ray_backend, docs/ray.md)

Report folder: `compare.json` (settings, and every invocation that worked on
it), `runs/<mode>-seed<seed>/` (EvolutionRun folders, each with its replayed
`trajectory.json/.npz`), `best/<mode>/trajectory.json/.npz` (the best run of
each mode, for the Blender bake), `fitness_curves.png`,
`head_trajectories.png`, `table.csv`, `summary.md`.

Sharp edges: rerunning with the same folder resumes (finished runs are only
replayed again, which is exact); different settings are refused, naming the
option. A lock file stops two processes working on one report. The report is
rewritten after each finished run, so a stopped comparison leaves a partial
but true report (summary.md says which runs are missing). Plotting needs
matplotlib (optional: `pip install matplotlib`), imported only in plots.py, Agg.
"""

from __future__ import annotations

import contextlib
import datetime
import json
import math
import os
import platform
import re
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np

from ..evolve.run import EvolutionRun
from ..evolve.run_folder import (
    CHECKPOINT_FILE,
    RunFolderError,
    read_history,
    read_run_folder,
    trajectory_is_current,
)
from ..evolve.run_settings import RunSettings
from ..model import files
from ..model.spec import FrogSpec, spec_to_json
from ..optimize.algorithms import ALGORITHM_NAMES
from ..sim.metrics import JumpRule
from ..sim.old_folders import evolved_with_other_physics
from ..sim.physics_options import describe_joint_limits, joint_limits, substeps
from .plots import plot_fitness_curves, plot_head_trajectories
from .report import Report, RunRow, run_row, summary_markdown, table_csv
from .settings import CompareError, CompareSettings, esp_options_ignored

COMPARE_FORMAT = "frog_addon.compare"
COMPARE_VERSION = 2
# Version 1 (before compare.json carried a SHA-256 of its content) is still
# read, and written as version 2 by the next invocation.
READABLE_COMPARE_VERSIONS = (1, 2)
COMPARE_FILE = "compare.json"


def run_name(mode: str, seed: int) -> str:
    return f"{mode}-seed{seed}"


def finished_run(folder: Path):
    """(RunRow, trajectory) of any finished, replayed run folder (`evolve`'s
    or compare's), its mode and seed read from its run.json."""
    from ..sim.trajectory import load_trajectory

    try:
        settings = read_run_folder(folder)[0]
    except RunFolderError as error:
        raise CompareError(str(error)) from None
    history = _finished_history(folder, settings.generations)
    if history is None or not _trajectory_is_current(folder):
        raise CompareError(f"{folder}: not a finished, replayed run")
    trajectory = load_trajectory(folder)
    return run_row(settings.mode, settings.seed, history, trajectory), trajectory


def default_spec(mode: str, settings: CompareSettings) -> FrogSpec:
    """The settings' preset for `mode`, its episode length as they say."""
    from ..sim.variants import preset

    spec = preset(settings.preset, control_mode=mode)
    if settings.episode_steps is not None:
        spec.environment.episode_steps = settings.episode_steps
    return spec


class Comparison:
    """Both modes, every seed, in one report folder (see the module docstring)."""

    def __init__(
        self,
        folder,
        settings: CompareSettings,
        command: str | None = None,
        nthread: int = 0,
        log=print,
        rule: JumpRule | None = None,
        backend=None,
        run_tasks=None,
        progress=None,
    ):
        self.folder = Path(folder)
        check_report_folder(self.folder)  # before anything is set up or shown
        self.settings = settings
        self.command = command
        self.nthread = nthread
        # where each run's generations are evaluated (evolve/run.py); never changes results
        self.backend = backend
        # ray_tasks.RayRunTasks: every run one Ray task, all at once (None: one
        # after another here); never changes results either
        self.run_tasks = run_tasks
        if run_tasks is not None and backend is not None:
            raise CompareError("run tasks evaluate locally on their worker: give no backend")
        self.log = log
        # called with (run name, ProgressEvent) after each generation evolved
        # here (not by run tasks, whose generations happen on their workers)
        self.progress = progress
        self.rule = JumpRule() if rule is None else rule
        self._feasible = False

    # -- the whole comparison ---------------------------------------------------

    def run(self, report_only: bool = False) -> Report:
        """Evolve every unfinished run, rewriting the report after each; with
        `report_only`, evolve nothing: replay finished runs where needed and
        write the report of what is there."""
        check_report_folder(self.folder)
        self.check_feasible()
        self.folder.mkdir(parents=True, exist_ok=True)
        with files.FolderLock(self.folder, "report"):
            self._remove_temporaries()
            self._record_invocation(report_only)
            report = self.write_report()
            if self.run_tasks is not None and not report_only:
                return self._run_as_tasks(report)
            for seed in self.settings.seeds:
                for mode in self.settings.modes:
                    if self._finish_run(mode, seed, report_only):
                        report = self.write_report()
        return report

    def _run_as_tasks(self, report: Report) -> Report:
        """Every unfinished run as one Ray task, all submitted at once; the
        report is rewritten as each finishes. The runs are created (or checked
        against the settings) here first, so a task only ever resumes a folder."""
        from ..sim.ray_cluster import RayBackendError

        runs = []
        for seed in self.settings.seeds:
            for mode in self.settings.modes:
                folder = self.run_folder(mode, seed)
                settings = self.settings.run_settings(mode, seed)
                spec = default_spec(mode, self.settings)
                if self._done(folder, spec, settings):
                    continue
                run = self._open(folder, spec, settings)
                runs.append((run_name(mode, seed), folder, settings.generations))
                self.log(
                    f"{run_name(mode, seed)}: generation {run.optimizer.generation}/"
                    f"{settings.generations}, as a Ray task"
                )
        try:
            # closing: cancel the tasks still out whatever ends this loop early
            with contextlib.closing(self.run_tasks.run_all(self.folder, runs)) as finished:
                for name, summary in finished:
                    self.log(
                        f"{name}: finished on {summary['node']} (resumed at generation "
                        f"{summary['started_at_generation']}), best fitness "
                        f"{summary['best_fitness']:.2f}"
                    )
                    report = self.write_report()
        except RayBackendError as error:
            raise CompareError(str(error)) from None
        return report

    def _remove_temporaries(self) -> None:
        """Delete what a killed comparison left half-written: temporaries in the
        report folder and its best/<mode>/, and in each run folder (under the
        run's lock, which also removes a killed process's lock file there): a
        finished run is not opened again, so nothing else would."""
        files.remove_temporaries(self.folder)
        for mode in self.settings.modes:
            if (self.folder / "best" / mode).is_dir():
                files.remove_temporaries(self.folder / "best" / mode)
            for seed in self.settings.seeds:
                folder = self.run_folder(mode, seed)
                if (folder / files.LOCK_NAME).exists() or any(folder.glob(".*.tmp")):
                    with files.FolderLock(folder, "run"):
                        files.remove_temporaries(folder)

    def check_feasible(self) -> None:
        """CompareError unless every mode's model builds and its runs fit this
        machine (evolve.resources.check_resources): checked before compare.json is
        written, so a refused comparison leaves nothing to refuse the next."""
        if self._feasible:
            return
        from ..evolve.resources import ResourceError, check_resources
        from ..model.validation import ModelError
        from ..sim.evaluation import ControlIO
        from ..sim.mjcf import build_model

        for mode in self.settings.modes:
            settings = self.settings.run_settings(mode, self.settings.seeds[0])
            try:
                compiled = build_model(default_spec(mode, self.settings), mode)
                shape = ControlIO.of(compiled.layout, settings.symmetric).network_shape(
                    settings.n_hidden)
                check_resources(settings, shape, compiled, self.nthread)
            except (ModelError, ResourceError, ValueError) as error:
                raise CompareError(f"{mode} mode: {error}") from None
        self._feasible = True

    def generations_done(self) -> tuple[int, int]:
        """(generations evaluated so far, generations in all) over every run,
        from the run folders' checkpoints: what a progress bar starts from."""
        done = total = 0
        for seed in self.settings.seeds:
            for mode in self.settings.modes:
                generations = self.settings.run_settings(mode, seed).generations
                folder = self.run_folder(mode, seed)
                history = _history(folder) if (folder / CHECKPOINT_FILE).exists() else []
                done += min(len(history), generations)
                total += generations
        return done, total

    def run_folder(self, mode: str, seed: int) -> Path:
        return self.folder / "runs" / run_name(mode, seed)

    def _record_invocation(self, report_only: bool = False) -> None:
        path = self.folder / COMPARE_FILE
        now = datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")
        invocation = {
            "command": self.command,
            "started_utc": now,
            "machine": machine_text(),
            "report_only": report_only,
        }
        if path.exists():
            document = read_compare_file(path)
            try:
                saved = CompareSettings.from_json(document["settings"])
            except (TypeError, ValueError) as error:
                raise CompareError(f"{path}: bad settings: {error}") from None
            if saved.used() == self.settings.used():
                saved = self.settings
            if saved != self.settings and not self._any_run():
                # nothing was evolved under the saved settings (a refused or
                # stopped first try): the corrected command takes the folder
                document["settings"] = self.settings.to_json()
                saved = self.settings
            if saved != self.settings:
                differences = [
                    f"{name}: saved {getattr(saved, name)!r}, "
                    f"asked {getattr(self.settings, name)!r}"
                    for name in saved.to_json()
                    if getattr(saved, name) != getattr(self.settings, name)
                ]
                raise CompareError(
                    f"{path}: this report was made with other settings ("
                    + "; ".join(differences)
                    + "); rerun with the saved ones or choose another --out"
                )
            document["invocations"].append(invocation)
            document["version"] = COMPARE_VERSION
        else:
            document = {
                "format": COMPARE_FORMAT,
                "version": COMPARE_VERSION,
                "settings": self.settings.to_json(),
                "invocations": [invocation],
            }
        # every existing run is checked before anything is written: a refused
        # comparison leaves its folder as it was
        for seed in self.settings.seeds:
            for mode in self.settings.modes:
                folder = self.run_folder(mode, seed)
                if (folder / "run.json").exists():
                    self._check_saved(folder, default_spec(mode, self.settings),
                                      self.settings.run_settings(mode, seed), report_only)
        files.write_checked_json(path, document)

    def _any_run(self) -> bool:
        """Whether the report folder holds a run folder (of any seed or mode)."""
        runs = self.folder / "runs"
        return runs.is_dir() and any(runs.iterdir())

    def _finish_run(self, mode: str, seed: int, report_only: bool = False) -> bool:
        """Create or resume one run and evolve it to the end; True when it was
        evolved or replayed in this call, False when it was already done (or,
        with `report_only`, is not finished)."""

        folder = self.run_folder(mode, seed)
        settings = self.settings.run_settings(mode, seed)
        if report_only and _finished_history(folder, settings.generations) is None:
            return False
        spec = default_spec(mode, self.settings)
        if self._done(folder, spec, settings, report_only):
            return False
        run = self._open(folder, spec, settings, report_only)
        name = run_name(mode, seed)
        if run.optimizer.generation < settings.generations:
            self.log(
                f"{name}: generation {run.optimizer.generation}/{settings.generations}, "
                f"{run.optimizer.settings.networks_per_generation} networks per generation, "
                f"{run.evaluator.nthread} threads"
            )
            run.callback = self._progress_logger(name)
            status = run.run()
            if status.state != "finished":
                raise CompareError(f"{name}: the run ended {status.state}: {status.error}")
        # replay is exact (bit-identical to the evaluation), so redoing it is safe
        run.replay_best()
        self.log(f"{name}: finished, best fitness {run.best_fitness:.2f}")
        return True

    def _done(self, folder: Path, spec: FrogSpec, settings: RunSettings,
              report_only: bool = False) -> bool:
        """Whether the run in `folder` is finished and replayed (checked to be
        this comparison's, not reopened: reopening rebuilds the algorithm's
        state, for CMA-ES a replay of every generation)."""
        if _finished_history(folder, settings.generations) is None:
            return False
        if not _trajectory_is_current(folder):
            return False
        self._check_saved(folder, spec, settings, report_only)
        return True

    def _open(self, folder: Path, spec: FrogSpec, settings: RunSettings,
              report_only: bool = False) -> EvolutionRun:
        if not (folder / "run.json").exists():
            try:
                return EvolutionRun.create(
                    folder, spec, settings, nthread=self.nthread, backend=self.backend
                )
            except ValueError as error:  # ESP's settings checks (e.g. subpopulation size)
                raise CompareError(str(error)) from None
        self._check_saved(folder, spec, settings, report_only)
        try:
            return EvolutionRun.resume(
                folder,
                generations=settings.generations,
                nthread=self.nthread,
                backend=self.backend,
            )
        except RunFolderError as error:
            raise CompareError(str(error)) from None

    def _check_saved(self, folder: Path, spec: FrogSpec, settings: RunSettings,
                     report_only: bool) -> None:
        """CompareError unless the run in `folder` is one of this comparison's."""
        try:
            saved_settings, saved_spec = read_run_folder(folder)
        except RunFolderError as error:
            raise CompareError(str(error)) from None
        wanted = replace(settings, generations=saved_settings.generations)
        if esp_options_ignored(saved_settings) != esp_options_ignored(wanted):
            raise CompareError(
                f"{folder}: its run has settings {asdict(saved_settings)}, this comparison "
                f"wants {asdict(settings)}; remove the folder or choose another --out"
            )
        if spec_to_json(saved_spec) != spec_to_json(spec):
            # read_run_folder gives a run the physics step and joint limits its
            # model.xml records
            if evolved_with_other_physics(saved_spec, spec):
                if not report_only:
                    saved = saved_spec.environment
                    other = []
                    if saved.substeps != spec.environment.substeps:
                        other.append(
                            f"at {saved.substeps} physics substeps per control step (the "
                            f"default when it started; {substeps(spec, settings.mode)} now)")
                    if saved.joint_limits != spec.environment.joint_limits:
                        other.append(
                            f"with the joint limits {describe_joint_limits(saved.joint_limits)}"
                            f" (the default when it started; "
                            f"{describe_joint_limits(joint_limits(spec, settings.mode))} now)")
                    raise CompareError(
                        f"{folder}: the run was evolved {' and '.join(other)}, so new runs "
                        "would not be comparable with it; choose another --out, or report "
                        "the comparison as it is with --report-only"
                    )
            else:
                raise CompareError(
                    f"{folder / 'spec.json'}: the run's model differs from today's preset "
                    f"{self.settings.preset!r} (it changed since the run started, or the run "
                    "used another preset); choose another --out"
                )

    def _progress_logger(self, name: str):
        def report(event) -> None:
            if event.kind != "generation":
                return
            if self.progress is not None:
                self.progress(name, event)
            eta = f", ETA {event.eta_s / 60:.1f} min" if math.isfinite(event.eta_s) else ""
            self.log(
                f"{name}: generation {event.generation}/{event.generations} best "
                f"{event.best_fitness:.2f} mean {event.mean_fitness:.2f} "
                f"{event.evaluations_per_s:.0f} evals/s{eta}"
            )

        return report

    # -- the report -------------------------------------------------------------

    def collect(self):
        """(rows, histories, trajectories, missing) of the finished runs."""
        from ..sim.trajectory import load_trajectory

        rows, histories, trajectories, missing = [], {}, {}, []
        for seed in self.settings.seeds:
            for mode in self.settings.modes:
                folder = self.run_folder(mode, seed)
                done = _finished_history(folder, self.settings.generations)
                if done is None or not _trajectory_is_current(folder):
                    missing.append(run_name(mode, seed))
                    continue
                trajectory = load_trajectory(folder)
                rows.append(run_row(mode, seed, done, trajectory, self.rule))
                histories[(mode, seed)] = done
                trajectories[(mode, seed)] = trajectory
        return rows, histories, trajectories, missing

    def write_report(self) -> Report:
        rows, histories, trajectories, missing = self.collect()
        written = [self.folder / "table.csv", self.folder / "summary.md"]
        files.write_text(self.folder / "table.csv", table_csv(rows))
        best_runs = self._copy_best(rows)
        if rows:
            plot_fitness_curves(histories, self.folder / "fitness_curves.png",
                                ALGORITHM_NAMES[self.settings.algorithm])
            plot_head_trajectories(trajectories, rows, self.folder / "head_trajectories.png")
            written += [self.folder / "fitness_curves.png", self.folder / "head_trajectories.png"]
        invocations = read_compare_file(self.folder / COMPARE_FILE)["invocations"]
        files.write_text(
            self.folder / "summary.md",
            summary_markdown(self.settings, self.rule, invocations, rows, missing, best_runs),
        )
        return Report(self.folder, rows, missing, written)

    def _copy_best(self, rows: list[RunRow]) -> dict[str, str]:
        """best/<mode>/trajectory.*: the run with the lowest fitness per mode;
        {mode: that run's folder, relative to the report's}. best/<mode>/source.json
        names it for a person: nothing reads it back (the copied trajectory
        carries its own checksums)."""
        best = {}
        for mode in self.settings.modes:
            candidates = [row for row in rows if row.mode == mode]
            if not candidates:
                continue
            winner = min(candidates, key=lambda row: row.cumulative_distance_m)
            target = self.folder / "best" / mode
            target.mkdir(parents=True, exist_ok=True)
            source = self.run_folder(mode, winner.seed)
            for name in ("trajectory.json", "trajectory.npz"):
                files.copy_file(source / name, target / name)
            run = f"runs/{run_name(mode, winner.seed)}"
            files.write_text(
                target / "source.json", json.dumps({"run": run, "seed": winner.seed}) + "\n"
            )
            best[mode] = run
        return best


def machine_text() -> str:
    import mujoco

    return (
        f"{os.cpu_count()} cores ({platform.processor() or platform.machine()}), "
        f"{platform.system()} {platform.release()}, Python {platform.python_version()}, "
        f"numpy {np.__version__}, mujoco {mujoco.__version__}"
    )


# --- files -----------------------------------------------------------------------


def _finished_history(folder: Path, generations: int) -> list[dict] | None:
    """The run's history when it has `generations` generations, else None."""
    if not (folder / CHECKPOINT_FILE).exists():
        return None
    history = _history(folder)
    return history[:generations] if len(history) >= generations else None


def _history(folder: Path) -> list[dict]:
    try:
        return read_history(folder)
    except RunFolderError as error:
        raise CompareError(str(error)) from None


def _trajectory_is_current(folder: Path) -> bool:
    try:
        return trajectory_is_current(folder)
    except RunFolderError as error:
        raise CompareError(str(error)) from None


def _is_a_report(folder: Path) -> bool:
    """A comparison's folder: its compare.json, or (before its first write)
    nothing but its runs/ of run folders named as a comparison names them."""
    if (folder / COMPARE_FILE).is_file():
        return True
    names = {path.name for path in folder.iterdir() if not files.is_own_leftover(path)}
    runs = folder / "runs"
    return names == {"runs"} and runs.is_dir() and not runs.is_symlink() and all(
        re.fullmatch(r"(skeleton|muscle)-seed\d+", path.name) and path.is_dir()
        for path in runs.iterdir()
    )


def check_report_folder(folder) -> None:
    """CompareError unless `folder` is new, empty or a comparison's (it holds a
    compare.json): a comparison never writes its summary.md, table.csv or
    figures over anyone else's files."""
    try:
        files.check_output_folder(folder, _is_a_report, "the report", "a comparison report")
    except files.FileFormatError as error:
        raise CompareError(str(error)) from None


def read_compare_file(path: Path) -> dict:
    """compare.json, its format and (from version 2 on) its checksum checked."""
    what = "the comparison's settings and invocations"
    try:
        document = files.read_json(path, what)
        files.check_format(path, document, COMPARE_FORMAT, READABLE_COMPARE_VERSIONS,
                           "comparison", advice="choose another --out")
        if document["version"] == 1 and "sha256" in document:
            raise CompareError(
                f"{path}: says format version 1 but has a sha256, which only version 2 files "
                "have (edited by hand); restore the file, or "
                "choose another --out"
            )
        if document["version"] >= 2:
            document = files.verified(path, document, what)
    except files.FileFormatError as error:
        raise CompareError(str(error)) from None
    invocations = document.get("invocations")
    if not isinstance(document.get("settings"), dict) or not isinstance(invocations, list) \
            or not all(_is_invocation(entry) for entry in invocations):
        raise CompareError(
            f"{path}: 'settings' must be a JSON object and 'invocations' a list of objects "
            "with a command, started_utc and machine (text); the file is damaged: restore it, "
            "or choose another --out"
        )
    return document


def _is_invocation(entry) -> bool:
    return (isinstance(entry, dict) and isinstance(entry.get("command"), str | None)
            and isinstance(entry.get("started_utc"), str)
            and isinstance(entry.get("machine"), str))


