"""Fitness of a whole ESP generation of frog controllers, in one MuJoCo batch.

Every network of a generation drives its own simulation of the compiled frog;
all simulations live in one `mujoco.batch.Batch` stepped on a C++ thread pool,
and the networks are stepped together in numpy (controller.ElmanNetworks), so
a control step costs one batched network step plus one `Batch.step` call.

  compiled = mjcf.build_model(presets.paper_frog(), mode="muscle")
  evaluator = BatchEvaluator(compiled, symmetric=True, nthread=0)
  shape = evaluator.network_shape(n_hidden=20)     # 13 inputs, 11 outputs
  result = evaluator.evaluate(genomes)             # neuron genomes (N, 20, L)
  result.fitness                                   # (N,) summed head-to-light distance, m

One episode, per control step t = 1 .. episode_steps (layout.episode_steps):

1. inputs from the state after step t-1 (the initial keyframe for t = 1):
   the light's horizontal and vertical angle in the left and the right eye
   (4, radians), the torso's forward velocity (m/s), the joint angles
   (radians; one side's when symmetric, all otherwise), and the bias 1.0;
2. the networks' outputs: sigmoid -> muscle activations in [0, 1] (muscle
   mode) or tanh -> servo commands in [-1, 1] (skeleton mode); when
   symmetric, an output drives an actuator and its mirror partner;
3. layout.substeps physics steps, then the position and velocity stages at
   the new state, so that the sensors describe it, as `mj_forward` after the
   steps does for a single MjData: one call,
   `Batch.step(nstep=substeps, stage=mjSTAGE_VEL)`. Those stages are no
   extra physics: the persistent batch continues the next step from them
   (`mj_step2`), so each substep runs them once (MuJoCo's timers count one
   position stage per physics step), bit-identically to a full `mj_step`.
   A separate `Batch.forward(stage=mjSTAGE_VEL)` call would do the same
   work with a second thread-pool round trip per control step, and gives
   the same last-bit exceptions (docs/engine.md, "Batched evaluation,
   exactly");
4. fitness += |head - light| (metres), from the head position sensor.

Sharp edges:

- A simulation that diverges (a non-finite qpos, any MuJoCo warning, or a
  `SimulationError`) is stopped, gets fitness +inf (the worst) and is counted
  and logged in `EvaluationResult.diverged` / `.messages`; the others go on.
- The Batch is kept and reused while the number of networks is unchanged;
  an evaluator must not be used from two threads at once.
- `evaluate(..., should_stop=callable)` polls the callable once per control
  step and returns None when it says stop: the generation is abandoned.
- Results equal a loop over one MjData per network (`mj_step` x substeps,
  then `mj_forward` before reading the sensors): the batch is bit-identical
  to such a loop at any thread count (tests/core/test_evaluation.py).
"""

from __future__ import annotations

import logging
import os
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np
from mujoco import batch as mujoco_batch

from .controller import ElmanNetworks, NetworkShape
from .mjcf import CompiledFrog, ControlLayout, light_angles

log = logging.getLogger(__name__)

BIAS_INPUT = 1.0
LIGHT_INPUTS = 4  # horizontal and vertical angle, left and right eye
VELOCITY_INPUTS = 1
DIVERGED_FITNESS = np.inf
# Batch.warning is (nsim, mjNWARNING, 2): mjWarningStat's (lastinfo, number).
WARNING_NUMBER = 1


@dataclass(frozen=True)
class ControlIO:
    """Where the networks read and write, for one control mode and symmetry."""

    layout: ControlLayout
    symmetric: bool
    joint_qposadr: np.ndarray  # (n_joint_inputs,)
    output_of_actuator: np.ndarray  # (nu,): the network output driving each actuator
    n_outputs: int
    output_kind: str  # "sigmoid" (muscles) or "tanh" (servos)
    eye_columns: np.ndarray  # (6,): sensordata columns of the light in the left, then right eye

    @classmethod
    def of(cls, layout: ControlLayout, symmetric: bool) -> ControlIO:
        groups = layout.output_actuators(symmetric)
        output_of_actuator = np.full(len(layout.actuator_names), -1, dtype=np.int64)
        for output, actuators in enumerate(groups):
            output_of_actuator[list(actuators)] = output
        if (output_of_actuator < 0).any():
            missing = [layout.actuator_names[i] for i in np.flatnonzero(output_of_actuator < 0)]
            raise ValueError(f"no network output drives the actuators {missing}")
        return cls(
            layout=layout,
            symmetric=symmetric,
            joint_qposadr=np.asarray(layout.input_joint_qposadr(symmetric), dtype=np.int64),
            output_of_actuator=output_of_actuator,
            n_outputs=len(groups),
            output_kind="sigmoid" if layout.mode == "muscle" else "tanh",
            eye_columns=np.add.outer(layout.eye_sensor_adr, np.arange(3)).ravel(),
        )

    @property
    def n_inputs(self) -> int:
        return LIGHT_INPUTS + VELOCITY_INPUTS + len(self.joint_qposadr) + 1

    def input_names(self) -> list[str]:
        names = ["light_left_horizontal", "light_left_vertical"]
        names += ["light_right_horizontal", "light_right_vertical", "forward_velocity"]
        by_adr = dict(zip(self.layout.joint_qposadr, self.layout.joint_names, strict=True))
        names += [f"angle/{by_adr[int(adr)]}" for adr in self.joint_qposadr]
        return names + ["bias"]

    def network_shape(self, n_hidden: int) -> NetworkShape:
        return NetworkShape(self.n_inputs, n_hidden, self.n_outputs)

    def inputs(self, sensordata: np.ndarray, qpos: np.ndarray) -> np.ndarray:
        """Network inputs (P, n_inputs) from sensordata (P, nsensordata) and qpos (P, nq)."""
        layout = self.layout
        n = sensordata.shape[0]
        out = np.empty((n, self.n_inputs))
        out[:, 0:4] = light_angles(sensordata[:, self.eye_columns].reshape(n, 2, 3)).reshape(n, 4)
        out[:, 4] = sensordata[:, layout.velocity_sensor_adr]
        out[:, 5:-1] = qpos[:, self.joint_qposadr]
        out[:, -1] = BIAS_INPUT
        return out

    def controls(self, outputs: np.ndarray) -> np.ndarray:
        """Actuator controls (P, nu) from network outputs (P, n_outputs)."""
        return outputs[:, self.output_of_actuator]

    def head_distance(self, sensordata: np.ndarray) -> np.ndarray:
        """(P,) distance of the head to the light, metres."""
        adr = self.layout.head_sensor_adr
        offset = sensordata[:, adr : adr + 3] - self.layout.light_position_m
        dx, dy, dz = offset[:, 0], offset[:, 1], offset[:, 2]
        # written out, not einsum or norm: their summation order may follow the CPU
        return np.sqrt(dx * dx + dy * dy + dz * dz)


@dataclass(frozen=True)
class EvaluationResult:
    fitness: np.ndarray
    """(N,) the head's distance to the light summed over the episode (m); +inf if diverged."""
    diverged: np.ndarray
    """(N,) bool: the simulation diverged and was stopped."""
    messages: tuple[str, ...]
    """One line per diverged simulation: which network, when, and why."""
    control_steps: int
    """Control steps simulated, summed over the simulations."""

    @property
    def n_diverged(self) -> int:
        return int(self.diverged.sum())


def default_thread_count() -> int:
    """All cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


class Evaluator(ABC):
    """What EvolutionRun asks of the evaluator a backend makes (BatchEvaluator
    here, ray_backend.RayEvaluator, warp_backend.WarpEvaluator): the networks'
    shape for a hidden layer's size, and a generation's fitnesses. A subclass
    sets `io` and implements _evaluate."""

    io: ControlIO

    def network_shape(self, n_hidden: int) -> NetworkShape:
        return self.io.network_shape(n_hidden)

    def evaluate(
        self,
        genomes: np.ndarray,
        n_hidden: int | None = None,
        should_stop: Callable[[], bool] | None = None,
    ) -> EvaluationResult | None:
        """Fitness of each network of neuron genomes (N, H, L), of n_hidden
        (default H) hidden neurons; None if should_stop, polled while the
        networks run, said stop."""
        genomes = np.asarray(genomes, dtype=np.float64)
        return self._evaluate(genomes, genomes.shape[1] if n_hidden is None else n_hidden,
                              should_stop)

    @abstractmethod
    def _evaluate(self, genomes: np.ndarray, n_hidden: int, should_stop) -> EvaluationResult | None:
        """The backend's evaluation of float64 genomes of n_hidden hidden neurons."""


@dataclass(frozen=True)
class LocalBackend:
    """Evaluation on this machine's cores (the default); ray_backend.RayBackend is
    the other backend. EvolutionRun asks a backend for its evaluator."""

    def make_evaluator(self, spec, compiled: CompiledFrog, symmetric: bool, nthread: int):
        return BatchEvaluator(compiled, symmetric, nthread)


class BatchEvaluator(Evaluator):
    """Evaluates generations of networks for one compiled frog (see module docstring)."""

    def __init__(self, compiled: CompiledFrog, symmetric: bool = True, nthread: int = 0):
        self.compiled = compiled
        self.model = compiled.model
        self.layout = compiled.layout
        self.io = ControlIO.of(compiled.layout, symmetric)
        self.nthread = nthread if nthread > 0 else default_thread_count()
        self._batch: mujoco_batch.Batch | None = None

    @property
    def description(self) -> str:
        return f"{self.nthread} threads"

    def batch_for(self, nsim: int) -> mujoco_batch.Batch:
        """The persistent batch that evaluates `nsim` networks at once: the one
        the last evaluation of as many used (its bound arrays hold that
        evaluation's final state), else a new one."""
        if self._batch is None or self._batch.nsim != nsim:
            # persistent: one MjData per simulation, so that bringing the
            # sensors up to date after a step is reused by the next step.
            self._batch = mujoco_batch.Batch(self.model, nsim, self.nthread, persistent=True)
        return self._batch

    def _evaluate(self, genomes: np.ndarray, n_hidden: int, should_stop) -> EvaluationResult | None:
        shape = self.network_shape(n_hidden)
        networks = ElmanNetworks.from_neuron_genomes(shape, genomes, self.io.output_kind)
        n = networks.n_networks
        batch = self.batch_for(n)
        io, layout = self.io, self.layout
        batch.reset(keyframe=layout.initial_key)
        qpos, ctrl = batch.bind("qpos"), batch.bind("ctrl")
        sensordata, warning = batch.bind("sensordata"), batch.warning
        fitness = np.zeros(n)
        diverged = np.zeros(n, dtype=bool)
        messages: list[str] = []
        ids: np.ndarray | None = None  # None: every simulation is still running
        control_steps = 0

        def stop_diverged(which: np.ndarray, step: int, reasons: list[str]) -> None:
            nonlocal ids
            diverged[which] = True
            for sim, reason in zip(which, reasons, strict=True):
                message = f"network {int(sim)} diverged at control step {step}: {reason}"
                messages.append(message)
                log.warning(message)
            ids = np.flatnonzero(~diverged)

        networks.reset()
        for step in range(1, layout.episode_steps + 1):
            if should_stop is not None and should_stop():
                return None
            ctrl[:] = io.controls(networks.step(io.inputs(sensordata, qpos)))
            try:
                batch.step(ids, nstep=layout.substeps, stage=mujoco.mjtStage.mjSTAGE_VEL)
            except mujoco_batch.SimulationError as error:
                failed = np.asarray(error.ids, dtype=np.int64)
                reasons = [batch.error(int(i)) or str(error) for i in failed]
                stop_diverged(failed, step, reasons)
            running = ~diverged
            control_steps += int(running.sum())
            bad = running & (
                ~np.isfinite(qpos).all(axis=1)
                | ~np.isfinite(sensordata).all(axis=1)
                | (warning[:, :, WARNING_NUMBER] > 0).any(axis=1)
            )
            if bad.any():
                failed = np.flatnonzero(bad)
                stop_diverged(failed, step, [self._warning_text(warning[i]) for i in failed])
                running = ~diverged
            if ids is None:
                fitness += io.head_distance(sensordata)
            else:
                fitness[running] += io.head_distance(sensordata[running])
            if ids is not None and ids.size == 0:
                break
        fitness[diverged] = DIVERGED_FITNESS
        return EvaluationResult(fitness, diverged, tuple(messages), control_steps)

    @staticmethod
    def _warning_text(warning_counts: np.ndarray) -> str:
        raised = [
            mujoco.mjtWarning(kind).name
            for kind in np.flatnonzero(warning_counts[:, WARNING_NUMBER] > 0)
        ]
        return ("MuJoCo warning " + ", ".join(raised)) if raised else "non-finite state"
