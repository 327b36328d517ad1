"""Whole runs as Ray tasks (`compare --runs-as-tasks`): each of compare's runs
one Ray task that evolves the whole EvolutionRun on its worker.

RayRunTasks submits each run as one task (evolve_run_task) that evolves it
with a local evaluator, checkpointing into the run folder, which must be on a
filesystem every node shares; a task whose worker dies is retried by Ray and
resumes from the last checkpoint (docs/ray.md). The connection to the
cluster is sim/ray_cluster.py's (Ray is optional: see its sharp edges).

  run_tasks = RayRunTasks(address="auto", threads_per_run=2)
  Comparison(folder, settings, run_tasks=run_tasks).run()

  python -m frog_addon compare --backend ray --runs-as-tasks --out reports/x
"""

from __future__ import annotations

import os
import secrets
import socket
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ..evolve.run import EvolutionRun
from ..evolve.run_folder import RunFolderError, read_json
from ..model.files import write_json
from ..sim.ray_cluster import ACTOR_FAULTS, RayBackendError, connect, ray

RUN_TASKS_FILE = "ray-tasks.json"
"""In the report folder while run tasks are out: a nonce each task checks, to
know it sees the driver's folder (a shared filesystem), not a copy or nothing."""


@dataclass(frozen=True)
class RayRunTasks:
    """Independent runs (compare's seeds x modes), each one Ray task that
    evolves the whole EvolutionRun on a worker with a local evaluator.

    The run folders must be on a filesystem every node sees at the same path
    (on a loopback or one-machine cluster: this disk; on a real cluster: NFS or
    the like). Each task resumes its run from the folder's last checkpoint,
    evolves it to the end, replays the best network into the folder and
    returns a short summary; the driver only writes the report. A task whose
    worker dies is retried by Ray (`max_retries`) and resumes from the last
    checkpoint, so the result is the same, bit for bit.

    threads_per_run: simulation threads of each run, and the CPUs its task
    reserves. on_generation: called on the worker after each checkpointed
    generation with (run name, generation); it must be picklable by Ray (the
    tests use it to kill a worker; None in normal use).
    """

    address: str | None = None
    threads_per_run: int = 1
    max_retries: int = 3
    on_generation: Callable[[str, int], None] | None = None

    def __post_init__(self):
        if int(self.threads_per_run) != self.threads_per_run or self.threads_per_run < 1:
            raise ValueError(
                f"RayRunTasks.threads_per_run must be a positive integer, got "
                f"{self.threads_per_run!r}"
            )
        if int(self.max_retries) != self.max_retries or self.max_retries < 0:
            raise ValueError(
                f"RayRunTasks.max_retries must be an integer >= 0, got {self.max_retries!r}"
            )

    @property
    def description(self) -> str:
        return (
            f"each run a Ray task ({self.threads_per_run} thread(s), up to "
            f"{self.max_retries} retries)"
        )

    def run_all(self, report_folder, runs: list[tuple[str, Path, int]]):
        """Evolve `runs` ((name, run folder, generations), each folder already
        holding a run: compare creates and checks it) as Ray tasks at once;
        yield (name, summary dict) as each finishes, in finishing order.

        A task's own error (RayTaskError) or a worker that died more than
        max_retries times raises RayBackendError naming the run; the other
        tasks are cancelled, and their folders keep their last checkpoints."""
        connect(self.address)
        report_folder = Path(report_folder).resolve()
        nonce = secrets.token_hex(16)
        marker = report_folder / RUN_TASKS_FILE
        write_json(marker, {"nonce": nonce, "driver_host": socket.gethostname()})
        task = ray.remote(evolve_run_task).options(
            num_cpus=self.threads_per_run,
            max_retries=self.max_retries,  # worker deaths only: our own errors are not retried
            retry_exceptions=False,
        )
        pending = {
            task.remote(
                str(report_folder), nonce, str(Path(folder).resolve()), name, generations,
                self.threads_per_run, self.on_generation,
            ): name
            for name, folder, generations in runs
        }  # fmt: skip
        try:
            while pending:
                ready, _ = ray.wait(list(pending), num_returns=1)
                name = pending.pop(ready[0])
                try:
                    yield name, ray.get(ready[0])
                except ray.exceptions.RayTaskError as error:
                    cause = getattr(error, "cause", None) or error
                    raise RayBackendError(
                        f"{name}: the run failed on the cluster: {cause}"
                    ) from None
                except ACTOR_FAULTS as error:
                    raise RayBackendError(
                        f"{name}: its worker died on each of its {self.max_retries + 1} "
                        f"attempt(s) (last: {type(error).__name__}); its folder keeps the last "
                        "checkpoint: rerun the same command to resume"
                    ) from None
        finally:
            for ref in pending:  # stopped early (an error, Ctrl-C): the folders keep checkpoints
                ray.cancel(ref, force=True)
            marker.unlink(missing_ok=True)


def evolve_run_task(
    report_folder: str,
    nonce: str,
    folder: str,
    name: str,
    generations: int,
    nthread: int,
    on_generation: Callable[[str, int], None] | None = None,
) -> dict:
    """The body of one run task (made remote by RayRunTasks.run_all): on the
    worker, resume the run in `folder` from its last checkpoint, evolve it to
    `generations` with a local evaluator of `nthread` threads, checkpointing
    into the folder after every generation, then replay its best network into
    trajectory.json/.npz. A retry after a dead worker does the same and so
    continues where the dead one last checkpointed."""
    try:
        seen = read_json(Path(report_folder) / RUN_TASKS_FILE, "the driver's task marker")
    except RunFolderError:
        seen = {}
    if seen.get("nonce") != nonce:
        raise RayBackendError(
            f"node {ray.util.get_node_ip_address()} does not see the driver's report folder "
            f"{report_folder}: runs as tasks need it on a filesystem every node shares at the "
            "same path (docs/ray.md); without one use --backend ray without --runs-as-tasks"
        )
    run = EvolutionRun.resume(folder, generations=generations, nthread=nthread)
    started_at = run.optimizer.generation

    def progress(event) -> None:
        if event.kind != "generation":
            return
        # Ray forwards a task's stdout to the driver, prefixed with the task
        print(f"{name}: generation {event.generation}/{event.generations} best "
              f"{event.best_fitness:.2f}", flush=True)  # fmt: skip
        if on_generation is not None:
            on_generation(name, event.generation)

    run.callback = progress
    status = run.run()
    if status.state != "finished":
        raise RayBackendError(f"the run ended {status.state}: {status.error}")
    run.replay_best()
    return {
        "started_at_generation": started_at,
        "generations": run.optimizer.generation,
        "best_fitness": float(run.best_fitness),
        "node": ray.util.get_node_ip_address(),
        "pid": os.getpid(),
    }
