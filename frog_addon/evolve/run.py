"""An evolution run: ESP, CoSyNE or CMA-ES on a frog model, in a background
thread, checkpointed.

A run lives in its folder (the *run folder*, run_folder.py): the model, the
settings, a checkpoint after every generation, and later the replayed
trajectory. It can be started, polled, cancelled and resumed; resumed, it
ends bit-identical to a run never interrupted.

  run = EvolutionRun.create("runs/x", presets.paper_frog(), RunSettings(mode="muscle"))
  run.start()                          # background thread; or run.run() to block
  event = run.events.get()             # ProgressEvent: generation, best, evals/s, ETA
  run.cancel(); run.join()
  run = EvolutionRun.resume("runs/x"); run.run()

Sharp edges:

- create() builds the run in a hidden folder beside the target and renames it
  into place: a crash leaves no run or a resumable one. It takes only a new or
  empty folder, never one with anyone's files in it.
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

import logging
import math
import os
import queue
import shutil
import threading
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from ..model import files
from ..model.spec import FrogSpec, save_spec
from ..optimize.algorithms import ALGORITHM_NAMES, algorithm_of
from ..sim.trajectory import Trajectory, load_trajectory, replay, save_trajectory
from .history import history_entry, unstable_model_message
from .resources import ResourceError, check_resources
from .run_folder import (
    CHECKPOINT_FILE,
    FORMAT_VERSION,
    MODEL_FILE,
    MUJOCO_LOG_FILE,
    RUN_FILE,
    SPEC_FILE,
    Checkpoint,
    RunFolderError,
    check_new_run_folder,
    check_same_model,
    checkpoint_best,
    load_checkpoint,
    read_checked_json,
    read_run_folder,
    remove_abandoned_creations,
    remove_old_arrays,
    save_checkpoint,
    trajectory_is_current,
    write_run_file,
)
from .run_settings import RunSettings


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


class EvolutionRun:
    """One evolution run in its folder (see module docstring). Use create() or resume()."""

    def __init__(
        self,
        folder: Path,
        spec: FrogSpec,
        settings: RunSettings,
        checkpoint: Checkpoint | None,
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
            checkpoint = Checkpoint(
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
        remove_abandoned_creations(folder)
        building = folder.with_name(f".{folder.name}.{os.urandom(4).hex()}.tmp")
        building.mkdir()
        lock = files.FolderLock(building, "run")
        try:
            lock.acquire()
            run = cls(building, spec, settings, None, **options)
            save_spec(spec, building / SPEC_FILE)
            files.write_text(building / MODEL_FILE, run.compiled.xml)
            run._save_checkpoint()
            write_run_file(building, settings)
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
        checkpoint = load_checkpoint(folder)
        saved_algorithm = algorithm_of(checkpoint.optimizer)
        if saved_algorithm != settings.algorithm:  # never go on under another name
            raise RunFolderError(
                f"{folder / CHECKPOINT_FILE}: holds {ALGORITHM_NAMES[saved_algorithm]}'s state, "
                f"but {folder / RUN_FILE} says the run is {ALGORITHM_NAMES[settings.algorithm]}'s;"
                " restore the run's files, or start a new run"
            )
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
        check_same_model(folder, run.compiled.xml, settings.mode)
        if generations is not None:
            document = read_checked_json(folder / RUN_FILE, "run")
            if document["settings"] != asdict(settings):
                document["settings"] = asdict(settings)
                with files.FolderLock(folder, "run"):
                    if read_checked_json(folder / CHECKPOINT_FILE, "checkpoint")["version"] < 2:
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
        remove_old_arrays(self.folder, self.optimizer.generation)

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
                self._checkpoint = load_checkpoint(self.folder)
                return "cancelled"
            report = optimizer.tell(result.fitness)
            seconds = time.perf_counter() - generation_started
            generations_done += 1
            self.history.append(history_entry(report, result, seconds))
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
        self._checkpoint.file_sha256 = save_checkpoint(self.folder, self.optimizer, self.history)
        self.saved_generation = self.optimizer.generation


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
