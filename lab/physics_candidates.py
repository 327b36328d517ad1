"""What the physics benches share: the numerical settings they compare and
the evolved controllers they drive the frog with.

A setting is the number of physics substeps per control step (the step is
control step / substeps) and `mjcf.PhysicsSettings` (MuJoCo's `<option>`).
`REFERENCE` is the converged physics the study measures against, `V1` the
settings of every exported frog up to commit 8722dd5.

The controllers are evolved here, with ESP, under the V1 physics: a few
generations of the paper's ESP (Table 2) per seed; each seed gives its
final generation's best distinct networks. Evolution is bit-identical, so
the same preset gives the same controllers on any machine; they are cached
in out/physics_study/ under a hash of everything they depend on. Or they
come from finished evolution runs (`run_controllers`: the best network of
each run, and networks of each run's evolved subpopulations).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from frog_addon.evolve.run import EvolutionRun
from frog_addon.evolve.run_folder import (
    CHECKPOINT_FILE,
    RunFolderError,
    read_json,
    read_run_folder,
)
from frog_addon.evolve.run_settings import RunSettings
from frog_addon.model import files
from frog_addon.model.spec import FrogSpec, spec_to_json
from frog_addon.sim import mjcf
from frog_addon.sim.evaluation import BatchEvaluator
from frog_addon.sim.variants import preset as preset_by_name
from lab.guards import REFERENCE_PHYSICS, REFERENCE_SUBSTEPS, with_substeps

MODES = ("muscle", "skeleton")
N_HIDDEN = 20
REPOSITORY = Path(__file__).resolve().parents[1]
CACHE = REPOSITORY / "out" / "physics_study"


@dataclass(frozen=True)
class Candidate:
    name: str
    substeps: int
    physics: mjcf.PhysicsSettings

    def build(self, spec: FrogSpec, mode: str) -> mjcf.CompiledFrog:
        return mjcf.build_model(with_substeps(spec, self.substeps), mode, physics=self.physics)


V1 = Candidate(
    "8722dd5: 10 substeps, implicitfast", 10, mjcf.PhysicsSettings(integrator="implicitfast")
)
REFERENCE = Candidate(
    "reference: 40 substeps, implicitfast, tolerance 1e-12", REFERENCE_SUBSTEPS, REFERENCE_PHYSICS
)


def _settings(**changes) -> mjcf.PhysicsSettings:
    """V1's settings with `changes`."""
    return dataclasses.replace(V1.physics, **changes)


CANDIDATES = (
    V1,
    Candidate("10 substeps, euler", 10, _settings(integrator="Euler")),
    Candidate("10 substeps, elliptic cone", 10, _settings(cone="elliptic")),
    Candidate("10 substeps, CG solver", 10, _settings(solver="CG")),
    Candidate(
        "10 substeps, 3 iterations, tolerance 1e-5",
        10,
        _settings(iterations=3, ls_iterations=10, tolerance=1e-5),
    ),
    Candidate("8 substeps", 8, _settings()),
    Candidate("7 substeps", 7, _settings()),
    Candidate("7 substeps, euler", 7, _settings(integrator="Euler")),
    Candidate("6 substeps", 6, _settings()),
    Candidate("6 substeps, euler", 6, _settings(integrator="Euler")),
    Candidate("5 substeps", 5, _settings()),
    Candidate("5 substeps, refsafe off", 5, _settings(refsafe=False)),
    Candidate("5 substeps, euler", 5, _settings(integrator="Euler")),
    Candidate("4 substeps", 4, _settings()),
)


def default_spec(preset: str) -> FrogSpec:
    return preset_by_name(preset)


@dataclass(frozen=True)
class Controllers:
    """Evolved networks for one mode: `genomes` (C, H, L) the study's
    controllers, `generation` (N, H, L) the last generation of the first seed
    (a paper-scale generation of evolved networks, for timing)."""

    genomes: np.ndarray
    generation: np.ndarray


def distinct_best(generation, fitness, count: int) -> list:
    """The genomes of the `count` fittest networks of an ESP generation with
    finite fitness and each a neuron set of its own, fittest first."""
    chosen, seen = [], set()
    for index in np.argsort(fitness, kind="stable"):
        neurons = tuple(generation.neuron_indices[index])
        if neurons in seen or not np.isfinite(fitness[index]):
            continue
        seen.add(neurons)
        chosen.append(generation.genomes[index])
        if len(seen) == count:
            break
    return chosen


def evolved_controllers(
    spec: FrogSpec, mode: str, seeds=(1, 2), generations: int = 5, per_seed: int = 6
) -> Controllers:
    evolved_on = with_substeps(spec, V1.substeps)
    key = hashlib.sha256(
        json.dumps([spec_to_json(evolved_on), mode, list(seeds), generations, per_seed]).encode()
    ).hexdigest()[:16]
    path = CACHE / f"controllers-{mode}-{key}.npz"
    if path.exists():
        with np.load(path, allow_pickle=False) as arrays:
            return Controllers(arrays["genomes"], arrays["generation"])
    evaluator = BatchEvaluator(V1.build(spec, mode), symmetric=True)
    shape = evaluator.network_shape(N_HIDDEN)
    chosen, first_generation = [], None
    for seed in seeds:
        esp = RunSettings(mode=mode, seed=seed).make_optimizer(shape.genome_length)
        for _ in range(generations):
            generation = esp.ask()
            fitness = evaluator.evaluate(generation.genomes, N_HIDDEN).fitness
            esp.tell(fitness)
        if first_generation is None:
            first_generation = generation.genomes
        chosen += distinct_best(generation, fitness, per_seed)
    controllers = Controllers(np.stack(chosen), first_generation)
    files.make_parent_folder(path)
    files.write_npz(path, {"genomes": controllers.genomes, "generation": controllers.generation})
    return controllers


class RunsError(Exception):
    """The run folders cannot give controllers; the message says what to change."""


def run_controllers(folder, spec: FrogSpec, mode: str, per_run: int = 10) -> Controllers:
    """Controllers from the finished runs in `mode` among the run folders
    directly under `folder` (sorted by name): `genomes` each run's best
    network, `generation` the first `per_run` networks of each run's next
    generation (ESP's ask() on its last checkpoint, in memory: networks of
    its evolved subpopulations). Every run must be of `spec`, symmetric,
    with N_HIDDEN hidden units; unfinished runs are left out and named."""
    folder = Path(folder)
    if not folder.is_dir():
        raise RunsError(f"--runs {folder}: no such folder; give the folder that holds the runs")
    best, generation, unfinished = [], [], []
    for run_folder in sorted(p for p in folder.iterdir() if (p / "run.json").is_file()):
        try:
            settings, run_spec = read_run_folder(run_folder)
            if settings.mode != mode:
                continue
            # a running run replaces its checkpoint: look at its history first
            done = len(read_json(run_folder / CHECKPOINT_FILE, "the checkpoint")["history"])
            if done < settings.generations:
                unfinished.append(f"{run_folder.name} ({done} of {settings.generations})")
                continue
            run = EvolutionRun.resume(run_folder)
        except RunFolderError as error:
            raise RunsError(f"{error}; fix or remove that run folder") from None
        # the model the run evolved on; its control mode is the run's
        same_model = dataclasses.replace(run_spec, control_mode=spec.control_mode) == spec
        if not same_model or not settings.symmetric or settings.n_hidden != N_HIDDEN:
            raise RunsError(
                f"{run_folder}: not a symmetric run of {N_HIDDEN} hidden units on the study's "
                f"model ({spec.name}); pass --preset of its model or remove the folder"
            )
        best.append(run.best_genome)
        optimizer = run.optimizer
        networks = (optimizer.pending or optimizer.ask()).genomes
        generation.append(networks[:per_run])
    if unfinished:
        print(f"{mode}: left out unfinished runs (generations done): {', '.join(unfinished)}")
    if not best:
        raise RunsError(
            f"--runs {folder}: no finished {mode} run in it; wait for the runs to finish "
            f"or give another folder"
        )
    return Controllers(np.stack(best), np.concatenate(generation))
