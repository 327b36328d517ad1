"""An evolution run: ESP, CoSyNE or CMA-ES on a frog model, in a background
thread, checkpointed.

A run lives in its folder (the *run folder*): the model, the settings, a
checkpoint after every generation, and later the replayed trajectory. It can
be started, polled, cancelled and resumed; resumed, it ends bit-identical to a
run never interrupted.

  run = EvolutionRun.create("runs/x", presets.paper_frog(), RunSettings(mode="muscle"))
  run.start()                          # background thread; or run.run() to block
  event = run.events.get()             # ProgressEvent: generation, best, evals/s, ETA
  run.cancel(); run.join()
  run = EvolutionRun.resume("runs/x"); run.run()

Files in the run folder (JSON and .npz only; nothing is pickled, so a folder
from elsewhere cannot run code when opened):

- ``run.json``: format marker, RunSettings, the SHA-256 of ``spec.json``;
- ``spec.json``: the FrogSpec (model.spec.save_spec); ``model.xml``: its MJCF;
- ``checkpoint.json``: the algorithm's state (``optimizer``; ``esp`` in
  checkpoints from before the other algorithms), the per-generation history,
  and the name and SHA-256 of its arrays file ``checkpoint-<generation>.npz``;
- ``trajectory.json`` + ``trajectory.npz``: the best network replayed
  (trajectory.py), tied to the checkpoint's best network by its SHA-256
  (trajectory_is_current);
- ``mujoco.log``: MuJoCo's warnings while the run worked (only if there were any).

Sharp edges:

- Every file is written whole or not at all (model/files.py). The arrays file
  of each checkpoint has its own name and the JSON that points to it is
  replaced last, so a crash at any moment leaves the previous complete
  checkpoint; older arrays files are deleted afterwards.
- create() builds the run in a hidden folder beside the target and renames it
  into place: a crash leaves no run or a resumable one. It takes only a new or
  empty folder, never one with anyone's files in it.
- run.json and checkpoint.json carry a SHA-256 of their own content: a hand
  edit or a flipped bit is refused like any corrupt file.
- start()/run() hold the folder's lock (files.FolderLock) until the work ends;
  another process's run of the same folder is refused (FolderBusyError), and
  so is going on from a checkpoint another process has since replaced.
- A missing, corrupt or foreign file raises RunFolderError naming the file; the
  folder is left untouched.
- Progress goes to ``events`` (a queue.Queue) and to an optional callback, both
  called from the worker thread: a UI must hand them over to its own thread
  (Blender: a timer draining the queue). Nothing here touches any UI.
- cancel() stops within one control step; the generation in progress is
  dropped and is run again on resume (the checkpoint precedes it).
- The thread count only changes speed, never results; it is not saved.
"""

from __future__ import annotations

import contextlib
import logging
import math
import os
import queue
import shutil
import threading
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np

from ..model import files
from ..model.spec import (
    FrogSpec,
    SpecFormatError,
    load_spec,
    save_spec,
)
from ..optimize.algorithms import optimizer_from_state_dict
from ..optimize.esp import EspSettings
from ..sim.old_folders import (
    never_checkpointed_message,
    trajectory_v2_is_current,
    with_recorded_physics,
)
from ..sim.trajectory import TRAJECTORY_JSON, Trajectory, load_trajectory, replay, save_trajectory
from .run_settings import RunSettings

RUN_FORMAT = "frog_addon.run"
CHECKPOINT_FORMAT = "frog_addon.checkpoint"
FORMAT_VERSION = 2
# Version 1 files (before checksums) are still read.
READABLE_VERSIONS = (1, 2)
RUN_FILE = "run.json"
SPEC_FILE = "spec.json"
MODEL_FILE = "model.xml"
CHECKPOINT_FILE = "checkpoint.json"
MUJOCO_LOG_FILE = "mujoco.log"
# Fields a version 1 file (before checksums) never has: one that says version 1
# and has one was turned back by hand, its checksum dropped.
VERSION_2_FIELDS = {"run": ("sha256", "model_sha256"), "checkpoint": ("sha256",)}
# A run in which at least this share of all simulations diverged has learned
# nothing: the model is unstable (see unstable_model_message).
UNSTABLE_DIVERGED_SHARE = 0.9


class RunFolderError(files.FileFormatError):
    """A run folder's file is missing, corrupt or not ours; the message names it."""


class ResourceError(ValueError):
    """Settings that need more memory or threads than this machine has; the
    message says how much and what to lower. Raised before anything is made."""


# More simulation threads than this many per core only slow a run down (and
# an absurd count fails in MuJoCo's thread pool).
MAX_THREADS_PER_CORE = 4
# Bytes one simulation of the batch evaluator holds besides MuJoCo's arena
# (which is reserved, and only touched as contacts need it): mjData's
# arrays, a little more than the model's own size (mj_sizeModel).
_SIMULATION_BYTES_PER_MODEL_BYTE = 1.5


def physical_memory_bytes() -> int | None:
    """This machine's memory (None where the OS does not say)."""
    try:
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, ValueError, OSError):
        return None


def _gib(count: float) -> str:
    return f"{count / 2**30:.3g} GiB"


def estimated_memory_bytes(settings: RunSettings, shape, compiled) -> int:
    """A lower estimate of the memory a run of `settings` on `compiled` takes
    at its largest: the algorithm's population, one generation's genomes and
    simulations, the replay's frames. Python integers: no value overflows."""
    import mujoco

    length = shape.genome_length
    hidden = settings.n_hidden
    if settings.algorithm == "esp":
        esp = EspSettings(hidden, max(length, 2), **settings._esp_options())
        networks = esp.networks_per_generation
        population = hidden * esp.neurons_evaluated * length
        extra = 0
    elif settings.algorithm == "cosyne":
        from ..optimize.cosyne import CosyneSettings

        networks = CosyneSettings(hidden, length).networks_per_generation
        population = networks * hidden * length
        extra = 0
    else:  # CMA-ES: a covariance matrix of the whole genome, and its eigenbasis
        dimension = hidden * length
        networks = 4 + int(3 * math.log(max(dimension, 1)))  # pycma's default population
        population = networks * dimension
        extra = 3 * dimension * dimension * 8
    simulation = int(_SIMULATION_BYTES_PER_MODEL_BYTE * mujoco.mj_sizeModel(compiled.model))
    layout = compiled.layout
    frame_values = (7 * len(layout.body_ids) + len(layout.joint_names) + 3 * compiled.model.nu
                    + len(layout.foot_geom_ids) + 4)
    return (8 * (population + 2 * networks * hidden * length) + networks * simulation + extra
            + 8 * (layout.episode_steps + 1) * frame_values)


def check_resources(settings: RunSettings, shape, compiled, nthread: int) -> None:
    """ResourceError when the run would need more threads or memory than this
    machine has (see estimated_memory_bytes), naming the options to lower."""
    cores = os.cpu_count() or 1
    if nthread > MAX_THREADS_PER_CORE * cores:
        raise ResourceError(
            f"--threads {nthread}: more than {MAX_THREADS_PER_CORE} threads per core of this "
            f"machine's {cores}; give 0 (all cores) or at most {MAX_THREADS_PER_CORE * cores}"
        )
    memory = physical_memory_bytes()
    needed = estimated_memory_bytes(settings, shape, compiled)
    if memory is not None and needed > memory:
        esp = settings.algorithm == "esp"
        sizes = (f", {settings.subpop_size} per subpopulation, {settings.trials_per_neuron} "
                 "trials" if esp else "")
        raise ResourceError(
            f"the run needs at least {_gib(needed)} of memory ({settings.algorithm} with "
            f"{settings.n_hidden} hidden neurons{sizes}; episodes of "
            f"{compiled.layout.episode_steps} steps), more than this machine's {_gib(memory)}; "
            f"lower {'--hidden, --subpop-size or --trials' if esp else '--hidden'} (or the "
            "episode's steps)"
        )


@dataclass(frozen=True)
class ProgressEvent:
    """One report of a run; fitness is the summed head-to-light distance (m), lower is better."""

    kind: str
    """"generation" (one finished), "finished", "cancelled" or "failed"."""
    generation: int
    """Generations completed."""
    generations: int
    evaluations: int
    best_fitness: float
    """Best network so far (inf before any)."""
    generation_best_fitness: float = math.nan
    mean_fitness: float = math.nan
    n_diverged: int = 0
    burst_mutation: bool = False
    evaluations_per_s: float = math.nan
    eta_s: float = math.nan
    message: str = ""


@dataclass(frozen=True)
class RunStatus:
    state: str
    """"ready", "running", "finished", "cancelled" or "failed"."""
    generation: int
    generations: int
    evaluations: int
    best_fitness: float
    error: str | None = None


@dataclass
class _Checkpoint:
    optimizer: object  # algorithms.Esp, Cosyne or Cmaes
    history: list[dict] = field(default_factory=list)
    file_sha256: str | None = None
    """Of the checkpoint.json this state was read from or written to."""


def _finite_or_none(value: float):
    return float(value) if math.isfinite(value) else None


def _float_or_inf(value) -> float:
    return math.inf if value is None else float(value)


def read_json(path: Path, what: str) -> dict:
    try:
        return files.read_json(path, what)
    except files.FileFormatError as error:
        raise RunFolderError(str(error)) from None


def read_npz(path: Path, sha256: str | None, what: str) -> dict[str, np.ndarray]:
    path = Path(path)
    if not path.is_file():
        raise RunFolderError(f"{path}: missing ({what})")
    if sha256 is not None and files.sha256_of(path) != sha256:
        raise RunFolderError(
            f"{path}: its SHA-256 does not match the one recorded; {what} is corrupt"
        )
    try:
        with np.load(path, allow_pickle=False) as archive:
            return {name: archive[name] for name in archive.files}
    except Exception as error:  # zipfile, ValueError (object arrays), OSError
        raise RunFolderError(f"{path}: not a readable .npz of {what}: {error}") from None


def _read_checked_json(path: Path, kind: str) -> dict:
    """run.json (kind "run") or checkpoint.json ("checkpoint"), its format and
    (from version 2 on) its checksum checked."""
    what, expected_format = {
        "run": ("the run's settings", RUN_FORMAT),
        "checkpoint": ("the run's checkpoint", CHECKPOINT_FORMAT),
    }[kind]
    document = read_json(path, what)
    _check_format(path, document, expected_format, kind)
    newer = [name for name in VERSION_2_FIELDS[kind] if name in document]
    if document["version"] == 1 and newer:
        raise RunFolderError(
            f"{path}: says format version 1 but has {', '.join(newer)}, which only version 2 "
            f"files have ({what} was edited by hand, its checksum taken out); restore the "
            "file, or start again"
        )
    if document["version"] >= 2:
        try:
            document = files.verified(path, document, what)
        except files.FileFormatError as error:
            raise RunFolderError(str(error)) from None
    return document


def check_new_run_folder(folder) -> None:
    """Refuse (RunFolderError) anything at `folder` but nothing or an empty folder."""
    folder = Path(folder)
    if folder.is_symlink():
        raise RunFolderError(
            f"{folder}: a symbolic link (to {os.readlink(folder)}); give the folder itself, or "
            "another folder for the run"
        )
    if (folder / RUN_FILE).exists() and not (folder / CHECKPOINT_FILE).exists():
        raise RunFolderError(never_checkpointed_message(folder, RUN_FILE, CHECKPOINT_FILE))
    if (folder / RUN_FILE).exists():
        raise RunFolderError(
            f"{folder / RUN_FILE}: the folder already holds a run; resume it (evolve --resume "
            f"{folder}) or choose another folder"
        )
    if folder.exists() and not folder.is_dir():
        raise RunFolderError(f"{folder}: a file, not a folder; choose another folder for the run")
    if folder.is_dir() and any(folder.iterdir()):
        raise RunFolderError(
            f"{folder}: not empty ({files.folder_contents(folder)}) and not a run; choose a new or "
            "empty folder (nothing in it was changed)"
        )


def _remove_abandoned_creations(folder: Path) -> None:
    """Delete the half-built run folders that killed creators left beside `folder`:
    each holds its creator's lock while it lives."""
    for candidate in folder.parent.glob(f".{folder.name}.*.tmp"):
        if not candidate.is_dir():
            continue
        if not (candidate / files.LOCK_NAME).exists():
            # killed before it took its lock: nothing in it yet (a live creator
            # that far along fails to take its lock, as it would have anyway)
            with contextlib.suppress(OSError):
                candidate.rmdir()
            continue
        try:
            with files.FolderLock(candidate):
                pass
        except files.FolderBusyError:
            continue
        shutil.rmtree(candidate, ignore_errors=True)


def unstable_model_message(history: list[dict]) -> str | None:
    """What to tell the user when (nearly) every simulation of a run diverged, else None."""
    if not history:
        return None
    diverged = sum(entry["n_diverged"] for entry in history)
    total = history[-1]["evaluations"]
    best = history[-1]["best_fitness_so_far"]
    if best is not None and diverged < UNSTABLE_DIVERGED_SHARE * total:
        return None
    return (
        f"the model is unstable: {diverged} of {total} simulations diverged"
        + ("" if best is not None else " (all of them)")
        + "; check its masses and semi-axes (very light or thin bodies), muscle forces U, "
        "joint stiffness and damping, and the physics step (environment substeps), then "
        "start a new run (`python -m frog_addon validate` and docs/model.md help)"
    )


class EvolutionRun:
    """One evolution run in its folder (see module docstring). Use create() or resume()."""

    def __init__(
        self,
        folder: Path,
        spec: FrogSpec,
        settings: RunSettings,
        checkpoint: _Checkpoint | None,
        nthread: int = 0,
        callback: Callable[[ProgressEvent], None] | None = None,
        backend=None,
    ):
        from ..sim.evaluation import ControlIO, LocalBackend
        from ..sim.mjcf import build_model

        self.folder = Path(folder)
        self.spec = spec
        self.settings = settings
        self.compiled = build_model(spec, settings.mode)
        # The backend (evaluation.LocalBackend or ray_backend.RayBackend) only
        # changes where the networks run, never the results: it is not saved.
        check_resources(settings, ControlIO.of(self.compiled.layout, settings.symmetric)
                        .network_shape(settings.n_hidden), self.compiled, nthread)
        backend = LocalBackend() if backend is None else backend
        self.evaluator = backend.make_evaluator(spec, self.compiled, settings.symmetric, nthread)
        self.shape = self.evaluator.network_shape(settings.n_hidden)
        if checkpoint is None:
            checkpoint = _Checkpoint(
                settings.make_optimizer(self.shape.genome_length, self.shape.n_inputs)
            )
        elif checkpoint.optimizer.settings.genome_length != self.shape.genome_length:
            raise RunFolderError(
                f"{self.folder / CHECKPOINT_FILE}: its genomes have "
                f"{checkpoint.optimizer.settings.genome_length} weights but the model in "
                f"{self.folder / SPEC_FILE} needs {self.shape.genome_length}"
            )
        self._checkpoint = checkpoint
        self.events: queue.Queue[ProgressEvent] = queue.Queue()
        self.callback = callback
        self._cancel = threading.Event()
        self._thread: threading.Thread | None = None
        self._lock = threading.Lock()
        self._state = "finished" if self.optimizer.generation >= settings.generations else "ready"
        self._error: str | None = None
        self.failure: Exception | None = None
        """What ended the run "failed" (an OSError for a full disk), else None."""
        self.saved_generation = self.optimizer.generation
        """The generation of the checkpoint on disk: what a failed run keeps."""

    # -- opening ------------------------------------------------------------

    @classmethod
    def create(cls, folder, spec: FrogSpec, settings: RunSettings, **options) -> EvolutionRun:
        """A new run in `folder`, which must be new or empty (anything else is refused
        and left as it was). The run is built in a hidden folder beside it and renamed
        into place complete, so a crash leaves either no run or one that resumes."""
        folder = Path(folder)
        check_new_run_folder(folder)
        folder.parent.mkdir(parents=True, exist_ok=True)
        _remove_abandoned_creations(folder)
        building = folder.with_name(f".{folder.name}.{os.urandom(4).hex()}.tmp")
        building.mkdir()
        lock = files.FolderLock(building, "run")
        try:
            lock.acquire()
            run = cls(building, spec, settings, None, **options)
            save_spec(spec, building / SPEC_FILE)
            files.write_text(building / MODEL_FILE, run.compiled.xml)
            run._save_checkpoint()
            files.write_checked_json(
                building / RUN_FILE,
                {
                    "format": RUN_FORMAT,
                    "version": FORMAT_VERSION,
                    "settings": asdict(settings),
                    "spec_sha256": files.sha256_of(building / SPEC_FILE),
                    "model_sha256": files.sha256_of(building / MODEL_FILE),
                },
            )
            check_new_run_folder(folder)  # a folder made meanwhile
            if folder.is_dir():
                folder.rmdir()  # empty: replaced by the complete run
            os.rename(building, folder)
        except BaseException:
            lock.release()
            shutil.rmtree(building, ignore_errors=True)
            raise
        lock.release(moved_to=folder)
        files.fsync_folder(folder.parent)
        run.folder = folder
        return run

    @classmethod
    def resume(cls, folder, generations: int | None = None, **options) -> EvolutionRun:
        """The run saved in `folder`, at its last checkpoint; `generations` may
        extend (or shorten) its length: ESP does not depend on it."""
        folder = Path(folder)
        settings, spec = read_run_folder(folder)
        checkpoint = _load_checkpoint(folder)
        if generations is not None and generations != settings.generations:
            settings = replace(settings, generations=generations)
        try:
            run = cls(folder, spec, settings, checkpoint, **options)
        except ResourceError as error:
            if checkpoint.optimizer.generation > 0:
                raise
            raise ResourceError(
                f"{folder}: {error}; the run evaluated nothing yet (an earlier version made it "
                "without checking), so nothing is lost by deleting the folder and starting "
                "the run again with smaller settings"
            ) from None
        _check_same_model(folder, run)
        if generations is not None:
            document = _read_checked_json(folder / RUN_FILE, "run")
            if document["settings"] != asdict(settings):
                document["settings"] = asdict(settings)
                with files.FolderLock(folder, "run"):
                    if _read_checked_json(folder / CHECKPOINT_FILE, "checkpoint")["version"] < 2:
                        # never a run.json of version 2 beside a checkpoint of version 1
                        # (_check_versions): the checkpoint gets its checksum first
                        run._save_checkpoint()
                    files.write_checked_json(
                        folder / RUN_FILE, {**document, "version": FORMAT_VERSION}
                    )
        return run

    # -- state --------------------------------------------------------------

    @property
    def optimizer(self):
        """The run's algorithm (algorithms.Esp, Cosyne or Cmaes) and its state."""
        return self._checkpoint.optimizer

    @property
    def history(self) -> list[dict]:
        """One dict per completed generation (JSON values; None for a non-finite one)."""
        return self._checkpoint.history

    @property
    def best_genome(self) -> np.ndarray:
        return self.optimizer.best_genome

    @property
    def best_fitness(self) -> float:
        return self.optimizer.best_fitness

    def replay_best(self, genome: np.ndarray | None = None) -> tuple[Trajectory, Path]:
        """Replay the best network so far and save it as trajectory.json/.npz in
        the run folder: (the trajectory, the .json's path). A UI previewing while
        the run goes on passes `genome`, a copy of best_genome taken on its own
        thread, as the worker changes the optimizer meanwhile."""
        genome = self.best_genome if genome is None else genome
        trajectory = replay(self.compiled, genome, self.settings.symmetric)
        json_path, _ = save_trajectory(trajectory, self.folder)
        return trajectory, json_path

    def unstable_message(self) -> str | None:
        """Why this run taught nothing when (nearly) every simulation diverged, else None."""
        return unstable_model_message(self.history)

    def poll(self) -> RunStatus:
        with self._lock:
            return RunStatus(
                state=self._state,
                generation=self.optimizer.generation,
                generations=self.settings.generations,
                evaluations=self.optimizer.evaluations,
                best_fitness=self.optimizer.best_fitness,
                error=self._error,
            )

    # -- running ------------------------------------------------------------

    def start(self) -> None:
        """Run the remaining generations in a background thread. Raises
        files.FolderBusyError when another process works on the folder."""
        if self._thread is not None and self._thread.is_alive():
            raise RuntimeError("the run is already running")
        self._take_folder()
        self._cancel.clear()
        with self._lock:
            self._state = "running"
        self._thread = threading.Thread(
            target=self._work, name=f"evolution {self.folder}", daemon=True
        )
        self._thread.start()

    def cancel(self) -> None:
        """Ask the run to stop; it stops within one control step (join() waits)."""
        self._cancel.set()

    def join(self, timeout: float | None = None) -> RunStatus:
        if self._thread is not None:
            self._thread.join(timeout)
        return self.poll()

    def run(self, max_generations: int | None = None) -> RunStatus:
        """Run in the calling thread (until done, cancelled, or max_generations more)."""
        self._take_folder()
        self._cancel.clear()
        with self._lock:
            self._state = "running"
        self._work(max_generations)
        return self.poll()

    def _emit(self, event: ProgressEvent) -> None:
        self.events.put(event)
        if self.callback is not None:
            self.callback(event)

    def _final_event(self, kind: str, message: str = "") -> ProgressEvent:
        return ProgressEvent(
            kind=kind,
            generation=self.optimizer.generation,
            generations=self.settings.generations,
            evaluations=self.optimizer.evaluations,
            best_fitness=self.optimizer.best_fitness,
            message=message,
        )

    def _take_folder(self) -> None:
        """Hold the folder's lock for the work to come, and make sure the folder
        still holds the checkpoint this object continues (nobody else went on)."""
        self._folder_lock = files.FolderLock(self.folder, "run")
        self._folder_lock.acquire()
        try:
            on_disk = files.sha256_of(self.folder / CHECKPOINT_FILE)
        except OSError:
            on_disk = None
        if on_disk != self._checkpoint.file_sha256:
            self._folder_lock.release()
            raise RunFolderError(
                f"{self.folder / CHECKPOINT_FILE}: changed since this run was opened (another "
                "process went on with it); open the run again"
            )
        files.remove_temporaries(self.folder)
        self._remove_old_arrays()

    def _work(self, max_generations: int | None = None) -> None:
        from ..sim.mjcf import MUJOCO_LOGGER

        log = logging.FileHandler(self.folder / MUJOCO_LOG_FILE, delay=True, encoding="utf-8")
        log.setFormatter(logging.Formatter("%(asctime)s %(message)s"))
        MUJOCO_LOGGER.addHandler(log)
        try:
            state = self._evolve(max_generations)
        except Exception as error:  # reported to the UI thread, not raised into nothing
            failure = error
        else:
            failure = None
        finally:
            MUJOCO_LOGGER.removeHandler(log)
            log.close()
            self._folder_lock.release()
        if failure is not None:
            with self._lock:
                self._state, self._error = "failed", f"{type(failure).__name__}: {failure}"
                self.failure = failure
            self._emit(self._final_event("failed", self._error))
            if threading.current_thread() is threading.main_thread():
                raise failure
            return
        with self._lock:
            self._state = state
        self._emit(self._final_event(state))

    def _evolve(self, max_generations: int | None) -> str:
        optimizer, total = self.optimizer, self.settings.generations
        started, generations_done = time.perf_counter(), 0
        while optimizer.generation < total:
            if max_generations is not None and generations_done >= max_generations:
                return "ready"
            generation_started = time.perf_counter()
            generation = optimizer.pending or optimizer.ask()
            # The networks' size is the genomes' (H, L): with ESP's lesion test
            # it changes during the run.
            result = self.evaluator.evaluate(generation.genomes, should_stop=self._cancel.is_set)
            if result is None:
                # Drop the generation: the checkpoint (before its ask) is the
                # state to resume from, so reload it for a later start().
                self._checkpoint = _load_checkpoint(self.folder)
                return "cancelled"
            report = optimizer.tell(result.fitness)
            seconds = time.perf_counter() - generation_started
            generations_done += 1
            self.history.append(
                {
                    "generation": report.number,
                    "evaluations": report.evaluations,
                    "best_fitness": _finite_or_none(report.best_fitness),
                    "mean_fitness": _finite_or_none(report.mean_fitness),
                    "best_fitness_so_far": _finite_or_none(report.best_fitness_so_far),
                    "n_diverged": result.n_diverged,
                    "burst_mutation": report.burst_mutation,
                    "seconds": seconds,
                }
            )
            self._save_checkpoint()
            per_generation = (time.perf_counter() - started) / generations_done
            self._emit(
                ProgressEvent(
                    kind="generation",
                    generation=optimizer.generation,
                    generations=total,
                    evaluations=optimizer.evaluations,
                    best_fitness=optimizer.best_fitness,
                    generation_best_fitness=report.best_fitness,
                    mean_fitness=report.mean_fitness,
                    n_diverged=result.n_diverged,
                    burst_mutation=report.burst_mutation,
                    evaluations_per_s=len(result.fitness) / seconds,
                    eta_s=per_generation * (total - optimizer.generation),
                    message="; ".join(result.messages[:3]),
                )
            )
            if self._cancel.is_set():
                return "cancelled"
        return "finished"

    # -- checkpoints ----------------------------------------------------------

    def _save_checkpoint(self) -> None:
        meta, arrays = self.optimizer.state_dict()
        arrays_name = f"checkpoint-{self.optimizer.generation:06d}.npz"
        arrays_path = self.folder / arrays_name
        files.write_npz(arrays_path, {f"optimizer/{k}": v for k, v in arrays.items()})
        path = self.folder / CHECKPOINT_FILE
        files.write_checked_json(
            path,
            {
                "format": CHECKPOINT_FORMAT,
                "version": FORMAT_VERSION,
                "arrays": arrays_name,
                "arrays_sha256": files.sha256_of(arrays_path),
                "optimizer": meta,
                "history": self.history,
            },
        )
        self._checkpoint.file_sha256 = files.sha256_of(path)
        self.saved_generation = self.optimizer.generation
        self._remove_old_arrays()

    def _remove_old_arrays(self) -> None:
        """Delete the arrays files of earlier checkpoints (a kill may have left one)."""
        current = f"checkpoint-{self.optimizer.generation:06d}.npz"
        for old in self.folder.glob("checkpoint-*.npz"):
            if old.name != current:
                old.unlink(missing_ok=True)


def _check_format(path: Path, document: dict, expected: str, what: str) -> None:
    """Refuse a file that is not ours, or of another format version."""
    if document.get("format") != expected:
        raise RunFolderError(
            f"{path}: not a frog_addon {what} (format {document.get('format')!r})"
        )
    if document.get("version") not in READABLE_VERSIONS:
        raise RunFolderError(
            f"{path}: {what} format version {document.get('version')!r} is not one of "
            f"{READABLE_VERSIONS}"
        )


def best_trajectory(folder) -> tuple[Trajectory, FrogSpec]:
    """A run's replayed best network and the model it ran on (what a bake
    shows); a run with no trajectory of its checkpoint's best network (none
    yet, or a stale one: see trajectory_is_current) is replayed first, into
    its folder. ValueError (RunFolderError for a bad file) when the run has
    evaluated no generation, or when (nearly) all its simulations diverged."""
    folder = Path(folder)
    spec = read_run_folder(folder)[1]
    generation, _, history = checkpoint_best(folder)
    if generation == 0:
        raise ValueError(f"{folder}: no generation evaluated yet; nothing to bake")
    unstable = unstable_model_message(history)
    if unstable is not None:
        raise ValueError(f"{folder}: nothing to bake: {unstable}")
    if not trajectory_is_current(folder):
        EvolutionRun.resume(folder, nthread=1).replay_best()
    return load_trajectory(folder), spec


def read_run_folder(folder) -> tuple[RunSettings, FrogSpec]:
    """The settings and model of the run in `folder`; RunFolderError names a bad file."""
    folder = Path(folder)
    run_path = folder / RUN_FILE
    if not run_path.exists() and folder.is_dir():
        raise RunFolderError(
            f"{run_path}: missing; {folder} holds no run (start one with evolve --out)"
        )
    document = _read_checked_json(run_path, "run")
    try:
        settings = RunSettings.from_json(document["settings"])
    except (KeyError, TypeError, ValueError) as error:
        raise RunFolderError(f"{run_path}: bad settings: {error}") from None
    spec_path = folder / SPEC_FILE
    if not spec_path.is_file():
        raise RunFolderError(f"{spec_path}: missing (the run's model)")
    if files.sha256_of(spec_path) != document.get("spec_sha256"):
        raise RunFolderError(
            f"{spec_path}: the model changed since the run started (SHA-256 differs from "
            f"{run_path}); restore it or start a new run"
        )
    try:
        spec = load_spec(spec_path)
    except SpecFormatError as error:
        raise RunFolderError(f"{spec_path}: {error}") from None
    if "model_sha256" in document:
        _check_model_file(folder, document["model_sha256"])
        return settings, with_recorded_physics(folder / MODEL_FILE, spec, settings.mode)
    # older runs: model.xml is compared with what the spec builds on resume
    # (_check_same_model), only a step and joint limits of the day taken from it
    return settings, with_recorded_physics(folder / MODEL_FILE, spec, settings.mode,
                                           unhashed_model=True)


def _check_model_file(folder: Path, recorded_sha256) -> None:
    path = folder / MODEL_FILE
    if not path.is_file():
        raise RunFolderError(
            f"{path}: missing (the MJCF the run was evolved on); restore it, or start a new run"
        )
    if files.sha256_of(path) != recorded_sha256:
        raise RunFolderError(
            f"{path}: changed since the run started (its SHA-256 differs from the one "
            f"{folder / RUN_FILE} records); the run's physics is read from it, so an edit "
            "would change what the run evolved on: restore it, or start a new run"
        )


def read_history(folder) -> list[dict]:
    """The per-generation history of the run in `folder` (its checkpoint.json,
    format and checksum checked; RunFolderError otherwise), without loading
    the algorithm's arrays."""
    document = _read_checked_json(Path(folder) / CHECKPOINT_FILE, "checkpoint")
    history = document.get("history")
    if not isinstance(history, list):
        raise RunFolderError(f"{Path(folder) / CHECKPOINT_FILE}: no history list")
    return history


def _check_same_model(folder: Path, run: EvolutionRun) -> None:
    """Refuse to go on with a run whose model.xml (the MJCF it was evolved on,
    physics included) differs from what this code builds from its spec.json and
    mode: e.g. a muscle run started before the physics settings per mode."""
    from ..sim.mjcf import mjcf_differences

    path = folder / MODEL_FILE
    try:
        recorded = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise RunFolderError(
            f"{path}: missing (the MJCF the run was evolved on, which going on with the run "
            "is checked against); restore it, or start a new run"
        ) from None
    except (OSError, UnicodeDecodeError) as error:
        raise RunFolderError(f"{path}: cannot read the run's MJCF: {error}") from None
    differences = mjcf_differences(recorded, run.compiled.xml)
    if differences:
        raise RunFolderError(
            f"{path}: this version of frog_addon builds another model from the run's "
            f"spec.json than the one the run was evolved on ({'; '.join(differences)}); a run "
            "cannot go on, or be replayed, with other physics: go on with the frog_addon "
            "version that started it, or start a new run on its model (evolve --spec "
            f"{folder / SPEC_FILE} --mode {run.settings.mode} --out NEW_FOLDER)"
        )


def _read_checkpoint_files(folder: Path) -> tuple[Path, dict, str, dict]:
    """(path, checkpoint.json's document, the key of its algorithm's state,
    that state's arrays), both files' checksums checked."""
    path = folder / CHECKPOINT_FILE
    if not path.exists() and (folder / RUN_FILE).exists():
        raise RunFolderError(never_checkpointed_message(folder, RUN_FILE, CHECKPOINT_FILE))
    document = _read_checked_json(path, "checkpoint")
    _check_versions(folder, document)
    arrays_name = document.get("arrays")
    if not isinstance(arrays_name, str) or Path(arrays_name).name != arrays_name:
        raise RunFolderError(f"{path}: 'arrays' must name a file in the run folder")
    if not isinstance(document.get("arrays_sha256"), str):
        raise RunFolderError(f"{path}: no SHA-256 of its arrays; the checkpoint is damaged")
    arrays = read_npz(folder / arrays_name, document["arrays_sha256"], "the checkpoint's arrays")
    # Checkpoints from before the other algorithms name the state "esp".
    key = "optimizer" if "optimizer" in document else "esp"
    prefix = f"{key}/"
    state_arrays = {k.removeprefix(prefix): v for k, v in arrays.items() if k.startswith(prefix)}
    return path, document, key, state_arrays


def _check_versions(folder: Path, checkpoint: dict) -> None:
    """Refuse a checkpoint of version 1 beside a run.json of version 2: the run
    was made or continued by a version that writes checksums, so the
    checkpoint was turned back by hand."""
    if checkpoint["version"] >= 2 or not (folder / RUN_FILE).is_file():
        return
    run = read_json(folder / RUN_FILE, "the run's settings")
    if run.get("version") == FORMAT_VERSION:
        raise RunFolderError(
            f"{folder / CHECKPOINT_FILE}: says format version 1, but {folder / RUN_FILE} is of "
            f"version {FORMAT_VERSION}, whose runs write checkpoints of version "
            f"{FORMAT_VERSION} only (edited by hand, its checksum taken out); restore the file, "
            "or start again"
        )


def _checked_history(path: Path, document: dict, generation: int) -> list[dict]:
    history = document.get("history")
    if not isinstance(history, list) or len(history) != generation:
        raise RunFolderError(f"{path}: its history does not have one entry per generation")
    return history


def _load_checkpoint(folder: Path) -> _Checkpoint:
    path, document, key, state_arrays = _read_checkpoint_files(folder)
    try:
        optimizer = optimizer_from_state_dict(document[key], state_arrays)
    except (KeyError, TypeError, ValueError) as error:
        raise RunFolderError(f"{path}: bad {key} state: {error}") from None
    history = _checked_history(path, document, optimizer.generation)
    return _Checkpoint(optimizer, history, files.sha256_of(path))


def checkpoint_best(folder) -> tuple[int, np.ndarray | None, list[dict]]:
    """(generations evaluated, the best genome so far or None before the
    first, the history) of the run's checkpoint, read from its files without
    rebuilding the algorithm: a CMA-ES state is rebuilt by replaying every
    generation through pycma (minutes for the frog), which asking whether a
    trajectory is current, or reporting a finished run, does not need. Going
    on with the run (resume) checks the whole state."""
    path, document, key, state_arrays = _read_checkpoint_files(Path(folder))
    meta = document.get(key)
    generation = meta.get("generation") if isinstance(meta, dict) else None
    if not isinstance(generation, int) or isinstance(generation, bool) or generation < 0:
        raise RunFolderError(f"{path}: bad {key} state: no generation count")
    history = _checked_history(path, document, generation)
    if generation == 0:
        return 0, None, history
    best = state_arrays.get("best_genome")
    if best is None:
        raise RunFolderError(f"{path}: bad {key} state: no best genome")
    return generation, np.asarray(best, dtype=np.float64), history


def trajectory_is_current(folder) -> bool:
    """True when the folder's trajectory shows the best network of its checkpoint
    (not an earlier one): from trajectory version 3 on, by the SHA-256 of that
    network (trajectory.genome_sha256); in a version 2 file, which has none, by
    the rule of the code that wrote it: saved after the last checkpoint (file
    times). A version 1 file (no floor contacts) is never current."""
    from ..sim.trajectory import TrajectoryFormatError, genome_sha256, read_trajectory_meta

    folder = Path(folder)
    try:
        meta = read_trajectory_meta(folder)
    except TrajectoryFormatError:
        return False
    generation, best_genome, _ = checkpoint_best(folder)
    if generation == 0:
        return False
    arrays = folder / str(meta.get("arrays", "trajectory.npz"))
    if not arrays.is_file():
        return False  # its arrays deleted: replayed again (exact), not a blocked bake
    if meta["version"] >= 3:
        return meta.get("genome_sha256") == genome_sha256(best_genome)
    if meta["version"] == 2:
        return trajectory_v2_is_current(folder / TRAJECTORY_JSON, folder / CHECKPOINT_FILE)
    return False


def history_fitness(history: list[dict], key: str) -> np.ndarray:
    """A history column as floats (None -> inf), for plots and summaries."""
    return np.array([_float_or_inf(entry[key]) for entry in history])
