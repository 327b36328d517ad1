"""The Ray evaluation backend: a generation's networks evaluated on a Ray cluster.

The networks of a generation are split into chunks; each chunk is evaluated by
a Ray actor that holds its own compiled frog and `mujoco.batch.Batch`
(evaluation.BatchEvaluator). The model is shipped once per actor (the spec's
JSON: the actor writes and compiles the MJCF itself and checks it against the
driver's by SHA-256); per generation only genomes go out and fitnesses come
back. `RayEvaluator.evaluate` has the signature of `BatchEvaluator.evaluate`,
so EvolutionRun and ESP do not know which backend they use. The connection
to the cluster is ray_cluster.py's; whole runs as Ray tasks are the
experiment's (experiment/ray_tasks.py).

  backend = RayBackend(chunk_size=25)      # address as ray.init(); or "auto", "ray://head:10001"
  run = EvolutionRun.create("runs/x", spec, settings, backend=backend)
  run.run()

  python -m frog_addon evolve --preset paper --backend ray --out runs/x    # as ray.init()

Results: a genome's fitness does not depend on the batch it is simulated in
(docs/engine.md, "Batched evaluation, exactly"), so the Ray backend gives the
local backend's fitnesses to the last bit, for any chunk size and actor count
(tests/core/test_ray_backend.py), provided every node has the same numpy and
mujoco builds: each actor reports its versions and a mismatch is an error.

Faults: an actor that dies (its process killed, its node lost) fails its chunk
with a RayActorError; the chunk goes back into the queue, is re-run by the
next idle actor, and the dead actor is replaced by a new one. A chunk that
kills `max_chunk_attempts` actors in a row, or an actor that cannot be started
`max_actor_starts` times, is an error (a bug, not bad luck). When no actor is
left and none can be started within `actor_start_timeout_s`, the cluster is
gone: ClusterLostError. The generation in progress is lost; the run folder
keeps the previous generation's checkpoint, which resumes on any backend.

Sharp edges:

- Ray is optional and comes from ray_cluster.py (see its sharp edges: the
  package shipped to the nodes, token authentication, a lost head).
  actor_start_timeout_s must stay below the 60 s after which Ray itself ends
  a driver cut off from the head.
- An evaluator must not be used from two threads at once (like BatchEvaluator).
"""

from __future__ import annotations

import logging
import math
import os
import re
import sys
import time
from collections import deque
from dataclasses import dataclass
from hashlib import sha256

import mujoco
import numpy as np

from ..model.spec import spec_from_json, spec_to_json
from .evaluation import BatchEvaluator, ControlIO, EvaluationResult, Evaluator
from .mjcf import build_model
from .ray_cluster import (
    ACTOR_FAULTS,
    RayBackendError,
    address_label,
    cluster_cpus,
    connect,
    ray,
    require_ray,
)

log = logging.getLogger(__name__)

# ray.wait's timeout: how often cancellation (should_stop) is polled while
# chunks run. Short enough for a responsive Ctrl-C, long enough to cost nothing.
POLL_S = 0.05
_NETWORK_MESSAGE = re.compile(r"^network (\d+) ")


class ClusterLostError(RayBackendError):
    """No actor is left and none could be started: the cluster has gone away."""


def software_versions() -> dict:
    """What decides the last bit of a fitness, besides the genome."""
    return {
        "python": ".".join(map(str, sys.version_info[:2])),
        "numpy": np.__version__,
        "mujoco": mujoco.__version__,
    }


def chunk_bounds(n_networks: int, chunk_size: int) -> list[tuple[int, int]]:
    """[start, stop) of consecutive chunks of at most chunk_size networks."""
    if chunk_size < 1:
        raise ValueError(f"chunk_size must be a positive integer, got {chunk_size!r}")
    starts = range(0, n_networks, chunk_size)
    return [(start, min(start + chunk_size, n_networks)) for start in starts]


class ChunkEvaluator:
    """The actor's class (made remote by RayEvaluator): one compiled frog and a
    BatchEvaluator per chunk size it has seen (a Batch is sized to its number
    of simulations; keeping one per size avoids rebuilding it for the last,
    shorter chunk of every generation)."""

    def __init__(self):
        # Nothing that can fail: an exception here would look like a dead
        # actor to Ray; load() reports its errors as errors.
        self.compiled = None

    def load(self, spec_json: str, mode: str, symmetric: bool, nthread: int, xml_sha256: str):
        self.compiled = build_model(spec_from_json(spec_json, "the driver's model"), mode)
        actual = sha256(self.compiled.xml.encode()).hexdigest()
        if actual != xml_sha256:
            raise RayBackendError(
                f"this node writes a different MJCF for the model (SHA-256 {actual[:12]}, the "
                f"driver's {xml_sha256[:12]}): its frog_addon differs from the driver's"
            )
        self.symmetric, self.nthread = symmetric, nthread
        self.evaluators = {}
        return {"pid": os.getpid(), "node": ray.util.get_node_ip_address(), **software_versions()}

    def evaluate(self, genomes: np.ndarray, n_hidden: int):
        evaluator = self.evaluators.get(len(genomes))
        if evaluator is None:
            evaluator = BatchEvaluator(self.compiled, self.symmetric, self.nthread)
            self.evaluators[len(genomes)] = evaluator
        result = evaluator.evaluate(genomes, n_hidden)
        return result.fitness, result.diverged, list(result.messages), result.control_steps


@dataclass
class RayStatistics:
    """What happened on the cluster since the evaluator was made (for tests and logs)."""

    generations: int = 0
    chunks: int = 0
    chunk_retries: int = 0
    """Chunks re-run because the actor evaluating them died."""
    actors_started: int = 0
    actors_replaced: int = 0
    chunk_seconds: list[float] | None = None
    """Driver-side seconds from submitting each chunk to receiving its result."""


@dataclass(frozen=True)
class RayBackend:
    """How EvolutionRun evaluates on Ray (see the module docstring).

    chunk_size: networks per chunk (None: as many chunks as actors).
    actors: how many actors (None: one per `threads_per_actor` cluster CPUs).
    """

    address: str | None = None
    chunk_size: int | None = None
    actors: int | None = None
    threads_per_actor: int = 1
    actor_start_timeout_s: float = 30.0
    max_chunk_attempts: int = 3
    max_actor_starts: int = 3

    def __post_init__(self):
        for name in ("chunk_size", "actors"):
            value = getattr(self, name)
            if value is not None and (int(value) != value or value < 1):
                raise ValueError(f"RayBackend.{name} must be a positive integer, got {value!r}")
        if not 0 < self.actor_start_timeout_s < 60:
            # Ray ends a driver cut off from the head for 60 s: we must notice first.
            raise ValueError(
                f"RayBackend.actor_start_timeout_s must be in (0, 60) s, got "
                f"{self.actor_start_timeout_s!r}"
            )

    def make_evaluator(self, spec, compiled, symmetric: bool, nthread: int) -> RayEvaluator:
        # nthread is the local backend's: on Ray each actor uses threads_per_actor.
        connect(self.address)
        return RayEvaluator(spec, compiled, symmetric, self)


class RayEvaluator(Evaluator):
    """Evaluates generations on Ray actors, as BatchEvaluator does here."""

    def __init__(self, spec, compiled, symmetric: bool, backend: RayBackend):
        require_ray()
        if not ray.is_initialized():
            connect(backend.address)
        self.backend = backend
        self.compiled = compiled
        self.io = ControlIO.of(compiled.layout, symmetric)
        self._load_arguments = (
            spec_to_json(spec),
            compiled.layout.mode,
            symmetric,
            backend.threads_per_actor,
            sha256(compiled.xml.encode()).hexdigest(),
        )
        n_actors = backend.actors or max(1, cluster_cpus() // backend.threads_per_actor)
        self._actor_class = ray.remote(ChunkEvaluator).options(
            num_cpus=backend.threads_per_actor,
            max_restarts=0,  # we replace dead actors ourselves (see _replace)
        )
        self._versions = software_versions()
        self.nthread = n_actors * backend.threads_per_actor  # simulation threads in all
        self.statistics = RayStatistics(chunk_seconds=[])
        self.cluster_lost = False
        self._actors: list = [None] * n_actors
        self.actor_info: list[dict | None] = [None] * n_actors
        """Per actor slot, once started: its pid, node address and software versions."""
        self._starting: dict = {}  # load() ref -> actor slot
        self._start_failures = [0] * n_actors
        self._idle: deque[int] = deque()
        # when the latest actor fault happened, while no actor has started since:
        # a cluster that has gone away shows as faults and then no start at all
        self._fault_since: float | None = None
        for slot in range(n_actors):
            self._start(slot)

    @property
    def n_actors(self) -> int:
        return len(self._actors)

    @property
    def description(self) -> str:
        size = self.backend.chunk_size
        chunks = "one chunk per actor" if size is None else f"chunks of {size} networks"
        return (
            f"Ray backend ({self.n_actors} actors x {self.backend.threads_per_actor} threads, "
            f"{chunks})"
        )

    def actor_handles(self) -> list:
        """The live actors' handles (a test kills one with ray.kill)."""
        return [actor for actor in self._actors if actor is not None]

    def chunk_size_for(self, n_networks: int) -> int:
        return self.backend.chunk_size or max(1, math.ceil(n_networks / self.n_actors))

    def wait_for_actors(self, timeout_s: float = 120.0) -> None:
        """Block until every actor has started (evaluate() does not wait for all:
        it hands chunks to those already up)."""
        deadline = time.perf_counter() + timeout_s
        while self._starting:
            remaining = deadline - time.perf_counter()
            if remaining <= 0:
                raise RayBackendError(
                    f"{len(self._starting)} of {self.n_actors} evaluation actors did not start "
                    f"within {timeout_s:.0f} s: does the cluster have {self.n_actors} free CPUs?"
                )
            ready, _ = ray.wait(list(self._starting), num_returns=1, timeout=remaining)
            for ref in ready:
                self._started(ref, self._starting.pop(ref))

    def close(self) -> None:
        """Let the actors go (Ray ends an actor whose last handle is dropped)."""
        self._actors = [None] * self.n_actors
        self._starting.clear()
        self._idle.clear()

    # -- actors ---------------------------------------------------------------

    def _start(self, slot: int) -> None:
        actor = self._actor_class.remote()
        self._actors[slot] = actor
        self._starting[actor.load.remote(*self._load_arguments)] = slot
        self.statistics.actors_started += 1

    def _replace(self, slot: int) -> None:
        # Dropping the handle (rather than ray.kill, which blocks on the head
        # when the head is gone) lets Ray end the actor if it still runs.
        self._actors[slot] = None
        self.actor_info[slot] = None
        if slot in self._idle:
            self._idle.remove(slot)
        self.statistics.actors_replaced += 1
        self._start(slot)

    def _started(self, ref, slot: int) -> None:
        try:
            info = ray.get(ref)
        except ray.exceptions.RayTaskError as error:
            raise RayBackendError(
                f"an evaluation actor could not load the model: {error}"
            ) from None
        except ACTOR_FAULTS as error:
            self._start_failures[slot] += 1
            if self._start_failures[slot] >= self.backend.max_actor_starts:
                raise RayBackendError(
                    f"an evaluation actor failed to start {self._start_failures[slot]} times: "
                    f"{error}. Every node needs numpy and mujoco-core (the project's "
                    "requirements file) for the Python it runs"
                ) from None
            log.warning("an evaluation actor failed to start (%s); starting another", error)
            self._fault_since = time.perf_counter()
            self._start(slot)
            return
        versions = {key: info[key] for key in self._versions}
        if versions != self._versions:
            raise RayBackendError(
                f"node {info['node']} runs {versions} but this driver {self._versions}: the "
                "fitnesses would differ in the last bits; install the same requirements file "
                "on every node"
            )
        self._start_failures[slot] = 0
        self._fault_since = None
        self.actor_info[slot] = info
        self._idle.append(slot)

    # -- a generation -----------------------------------------------------------

    def _evaluate(self, genomes: np.ndarray, n_hidden: int, should_stop) -> EvaluationResult | None:
        genomes = np.ascontiguousarray(genomes)  # its chunks of rows go out as they are
        bounds = chunk_bounds(len(genomes), self.chunk_size_for(len(genomes)))
        pending = deque(range(len(bounds)))
        attempts = [0] * len(bounds)
        results: list = [None] * len(bounds)
        running: dict = {}  # evaluate() ref -> (chunk, slot, submitted at)
        done = 0
        while done < len(bounds):
            while pending and self._idle:
                chunk, slot = pending.popleft(), self._idle.popleft()
                start, stop = bounds[chunk]
                ref = self._actors[slot].evaluate.remote(genomes[start:stop], n_hidden)
                running[ref] = (chunk, slot, time.perf_counter())
            if should_stop is not None and should_stop():
                # Chunks still running finish on their actors and are ignored.
                return None
            waiting = list(running) + list(self._starting)
            ready, _ = ray.wait(waiting, num_returns=1, timeout=POLL_S)
            if not ready:
                self._check_alive(running)
                continue
            ref = ready[0]
            if ref in self._starting:
                self._started(ref, self._starting.pop(ref))
                continue
            chunk, slot, submitted = running.pop(ref)
            try:
                results[chunk] = ray.get(ref)
            except ray.exceptions.RayTaskError as error:
                raise RayBackendError(
                    f"evaluating networks {bounds[chunk][0]}..{bounds[chunk][1] - 1} raised an "
                    f"error on the cluster: {error}"
                ) from None
            except ACTOR_FAULTS as error:
                attempts[chunk] += 1
                start, stop = bounds[chunk]
                if attempts[chunk] >= self.backend.max_chunk_attempts:
                    raise RayBackendError(
                        f"networks {start}..{stop - 1}: {attempts[chunk]} actors died evaluating "
                        f"them (last: {error}); giving up"
                    ) from None
                log.warning(
                    "the actor evaluating networks %d..%d died (%s); re-running them",
                    start, stop - 1, type(error).__name__,
                )
                self.statistics.chunk_retries += 1
                self._fault_since = time.perf_counter()
                pending.appendleft(chunk)
                self._replace(slot)
                continue
            self.statistics.chunk_seconds.append(time.perf_counter() - submitted)
            self._idle.append(slot)
            done += 1
        self.statistics.generations += 1
        self.statistics.chunks += len(bounds)
        return self._merge(bounds, results)

    def _check_alive(self, running: dict) -> None:
        """ClusterLostError when actors died, none is left and none started for too long.

        Not before the first fault: a first start may wait on a busy cluster."""
        if running or self._idle or self._fault_since is None:
            return
        waited = time.perf_counter() - self._fault_since
        if waited > self.backend.actor_start_timeout_s:
            self.cluster_lost = True
            raise ClusterLostError(
                f"lost the Ray cluster at {address_label(self.backend.address)}: its evaluation "
                f"actors died and no new one started within {waited:.0f} s"
            )

    @staticmethod
    def _merge(bounds, results) -> EvaluationResult:
        fitness = np.concatenate([result[0] for result in results])
        diverged = np.concatenate([result[1] for result in results])
        messages = []
        for (start, _), result in zip(bounds, results, strict=True):
            for message in result[2]:
                # the actor numbers networks within its chunk; the run, within the generation
                messages.append(
                    _NETWORK_MESSAGE.sub(lambda m, s=start: f"network {int(m[1]) + s} ", message)
                )
        for message in messages:
            log.warning(message)
        control_steps = sum(int(result[3]) for result in results)
        return EvaluationResult(fitness, diverged, tuple(messages), control_steps)
