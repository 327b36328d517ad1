"""Quick Check: a run's best network replayed on an edited model, beside the
same network on the run's own model. What an edit (a via point moved, a
wrap added) does to the evolved jump, without evolving: two replays, a
fraction of a second for the paper frog.

    check = quick_check("runs/x", edited_spec)
    check.old.fitness, check.new.fitness      # lower is better
    check.old.head_position_m, check.new.head_position_m

The network is the run's best so far (at its last checkpoint), replayed in
the run's control mode with the run's symmetric setting. Sharp edges: the
edited model must give the network the same inputs and outputs (the same
joints, muscles or servos, eyes); a model that does not raises
QuickCheckError, saying what differs. The run's own replay is its fitness
exactly (`trajectory.replay` is bit for bit the batch evaluation).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from ..model.spec import FrogSpec
from ..sim.evaluation import ControlIO
from ..sim.mjcf import build_model
from ..sim.trajectory import Trajectory, replay
from .run import EvolutionRun


class QuickCheckError(ValueError):
    """The run or the edited model cannot be compared (the message says why)."""


@dataclass(frozen=True)
class QuickCheck:
    generation: int
    old: Trajectory
    new: Trajectory


def quick_check(folder, edited: FrogSpec) -> QuickCheck:
    """The run's best network on its model (old) and on `edited` (new).
    Raises run.RunFolderError for a folder that holds no readable run."""
    run = EvolutionRun.resume(folder, nthread=1)
    settings = run.settings
    if run.optimizer.generation == 0:
        raise QuickCheckError(f"{folder}: no generation evaluated yet; evolve first")
    genome = run.best_genome
    symmetric = settings.symmetric
    # the edited model in the run's mode, with the run's episode length
    edited = replace(
        edited,
        control_mode=settings.mode,
        environment=replace(edited.environment,
                            episode_steps=run.spec.environment.episode_steps),
    )
    compiled = build_model(edited, settings.mode)
    ours = ControlIO.of(run.compiled.layout, symmetric).network_shape(genome.shape[0])
    theirs = ControlIO.of(compiled.layout, symmetric).network_shape(genome.shape[0])
    if ours != theirs:
        raise QuickCheckError(
            f"the edited model's network would have {theirs.n_inputs} inputs and"
            f" {theirs.n_outputs} outputs, the run's has {ours.n_inputs} and {ours.n_outputs}:"
            " the run's controller cannot drive it; evolve again"
        )
    return QuickCheck(
        generation=run.optimizer.generation,
        old=replay(run.compiled, genome, symmetric),
        new=replay(compiled, genome, symmetric),
    )
