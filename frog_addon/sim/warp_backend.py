"""The MuJoCo Warp backend: a generation's networks as the worlds of one GPU batch.

Every network of a generation drives its own world of one `mujoco_warp` Data;
the networks themselves are stepped on the same device by a warp kernel
(sim/warp_kernels.py), so nothing crosses to the host during an episode: per
control step one network kernel, `substeps` MuJoCo Warp steps, one forward
pass for the sensors, one fitness kernel. On a CUDA device that whole control
step is captured once as a CUDA graph and replayed `episode_steps` times.

  backend = WarpBackend()                  # warp's default device: the GPU if any
  run = EvolutionRun.create("runs/x", spec, settings, backend=backend)
  python -m frog_addon evolve --preset paper --backend warp --out runs/x

Optional: `warp-lang` (a 149 MB wheel) and `mujoco-warp` are neither bundled in
the extension nor in the default venvs; `make setup-gpu` makes `.venv-gpu` from
requirements/gpu.txt. Without them, choosing this backend is a clear error
(WarpUnavailable), and nothing else in the core imports warp.

What it guarantees, and what it does not (docs/engine.md, "The GPU backend"):

- MuJoCo Warp computes in float32 with its own solver, so fitnesses differ
  from the CPU backend's in their digits, and a chaotic episode may take
  another course. What holds instead, tested on warp's CPU device
  (tests/gpu/): the rest pose and the all-extensors jump pulse agree with
  MuJoCo's within stated tolerances, the same controllers rank alike, and
  the same genomes on the same device give the same fitness bits
  (MuJoCo Warp's deterministic mode is switched on: stable contact order,
  canonical constraint rows, invariant atomic sums).
- A run's checkpoints are ordinary run folders: a run evolved on the GPU
  resumes on the CPU and the other way round, but from the switch on its
  fitnesses are the other backend's. The best network's replay (the
  trajectory Blender bakes) is MuJoCo's on the CPU: its fitness is close to
  the GPU's figure, not equal, and `evolve` prints both.
- A world whose state becomes non-finite, or that overflows MuJoCo Warp's
  preallocated contact or constraint rows, is stopped (fitness +inf) and
  reported like a diverged CPU simulation; it keeps its slot in the batch,
  driven with zero controls.
"""

from __future__ import annotations

import dataclasses
import logging

import mujoco
import numpy as np

from .controller import split_neuron_genomes
from .evaluation import DIVERGED_FITNESS, ControlIO, EvaluationResult, Evaluator
from .mjcf import CompiledFrog

log = logging.getLogger(__name__)

INSTALL_HINT = (
    "install the optional GPU backend with `make setup-gpu` and run with "
    ".venv-gpu/bin/python (requirements/gpu.txt: warp-lang and mujoco-warp)"
)


class WarpUnavailable(RuntimeError):
    """MuJoCo Warp (warp-lang + mujoco-warp) is not importable here."""


def import_warp():
    """(warp, mujoco_warp, warp_kernels), or WarpUnavailable naming what to install."""
    try:
        import mujoco_warp
        import warp

        from . import warp_kernels
    except ImportError as error:
        raise WarpUnavailable(
            f"the warp backend needs MuJoCo Warp, which is not installed ({error}); {INSTALL_HINT}"
        ) from None
    return warp, mujoco_warp, warp_kernels


def warp_available() -> bool:
    try:
        import_warp()
    except WarpUnavailable:
        return False
    return True


@dataclasses.dataclass(frozen=True)
class WarpBackend:
    """Evaluation on a warp device; `device` as warp names it ("cuda:0", "cpu"),
    None for warp's default (the first GPU, else the CPU)."""

    device: str | None = None

    def make_evaluator(self, spec, compiled: CompiledFrog, symmetric: bool, nthread: int):
        return WarpEvaluator(compiled, symmetric, device=self.device)


class WarpEvaluator(Evaluator):
    """The evaluator's interface (evaluation.Evaluator: evaluate, network_shape;
    and a description) on MuJoCo Warp."""

    # The best network's replay (trajectory.replay, what Blender bakes) runs
    # on MuJoCo on the CPU, so its fitness is near this backend's, not equal.
    replays_exactly_on_cpu = False

    def __init__(self, compiled: CompiledFrog, symmetric: bool = True, device: str | None = None):
        wp, mjw, kernels = import_warp()
        self._wp, self._mjw, self._kernels = wp, mjw, kernels
        self.compiled = compiled
        self.layout = compiled.layout
        self.io = ControlIO.of(compiled.layout, symmetric)
        self.device = wp.get_device(device)
        with wp.ScopedDevice(self.device):
            self._model = mjw.put_model(compiled.model)
            # Same genomes, same device -> same bits (the property tests rely on).
            self._model.opt.deterministic = int(mjw.DeterminismType.ALL)
            # Overflows are reported per world (d.overflow) and stop that world;
            # the solver's iteration limit is not an error, as on the CPU.
            self._overflow_mask = int(
                mjw.OverflowType.ALL
                & ~mjw.OverflowType.ITERATIONS
                & ~mjw.OverflowType.LS_ITERATIONS
            )
            self._model.opt.warn_overflow = 0
            self._index_arrays = (
                wp.array(self.io.joint_qposadr.astype(np.int32), dtype=wp.int32),
                wp.array(self.io.output_of_actuator.astype(np.int32), dtype=wp.int32),
            )
        self._data = None
        self._nworld = 0

    @property
    def description(self) -> str:
        return f"MuJoCo Warp on {self.device.alias}"

    def _data_for(self, nworld: int):
        if self._data is None or self._nworld != nworld:
            mjm = self.compiled.model
            # Ellipsoid-plane contacts: one per geom at most; each contact has
            # up to 2*(condim-1) pyramidal rows, plus every joint limit.
            nconmax = max(int(mjm.ngeom), 1)
            njmax = int(2 * mjm.njnt + nconmax * 2 * max(int(mjm.geom_condim.max()) - 1, 1))
            self._data = self._mjw.make_data(mjm, nworld=nworld, nconmax=nconmax, njmax=njmax)
            self._nworld = nworld
        return self._data

    def _evaluate(self, genomes, n_hidden, should_stop) -> EvaluationResult | None:
        wp, mjw, kernels = self._wp, self._mjw, self._kernels
        shape = self.network_shape(n_hidden)
        w_in, w_rec, w_out = split_neuron_genomes(shape, genomes)
        n = genomes.shape[0]
        layout, io = self.layout, self.io
        with wp.ScopedDevice(self.device):
            m, d = self._model, self._data_for(n)

            def device_array(values, dtype=wp.float32):
                return wp.array(np.ascontiguousarray(values, dtype=np.float32), dtype=dtype)

            weights = (device_array(w_in), device_array(w_rec), device_array(w_out))
            inputs = wp.zeros((n, shape.n_inputs), dtype=wp.float32)
            hidden = wp.zeros((n, shape.n_hidden), dtype=wp.float32)
            hidden_next = wp.zeros((n, shape.n_hidden), dtype=wp.float32)
            outputs = wp.zeros((n, shape.n_outputs), dtype=wp.float32)
            fitness = wp.zeros(n, dtype=wp.float64)
            failed = wp.zeros(n, dtype=wp.int32)
            failed_step = wp.zeros(n, dtype=wp.int32)
            step_counter = wp.zeros(1, dtype=wp.int32)
            joint_qposadr, output_of_actuator = self._index_arrays
            left, right = layout.eye_sensor_adr
            light = wp.vec3(*[float(v) for v in layout.light_position_m])

            mjw.reset_data_keyframe(m, d, layout.initial_key)
            mjw.forward(m, d)  # sensors of the initial state: the first inputs

            def control_step():
                wp.launch(kernels.advance_counter, dim=1, inputs=[step_counter])
                wp.launch(
                    kernels.network_step,
                    dim=n,
                    inputs=[
                        d.sensordata, d.qpos, joint_qposadr, output_of_actuator,
                        int(left), int(right), int(layout.velocity_sensor_adr),
                        int(io.output_kind == "sigmoid"), *weights, failed,
                        inputs, hidden, hidden_next, outputs, d.ctrl,
                    ],
                )
                for _ in range(layout.substeps):
                    mjw.step(m, d)
                mjw.forward(m, d)  # sensors of the new state, as the CPU evaluator
                wp.launch(
                    kernels.accumulate_fitness,
                    dim=n,
                    inputs=[
                        d.sensordata, d.qpos, d.overflow, self._overflow_mask,
                        int(layout.head_sensor_adr), light, step_counter,
                        fitness, failed, failed_step,
                    ],
                )

            graph = None
            if self.device.is_cuda:
                with wp.ScopedCapture() as capture:
                    control_step()
                graph = capture.graph
            for _ in range(layout.episode_steps):
                if should_stop is not None and should_stop():
                    return None
                if graph is None:
                    control_step()
                else:
                    wp.capture_launch(graph)
            wp.synchronize_device(self.device)
            fitness_host = fitness.numpy().copy()
            failed_host = failed.numpy()
            failed_step_host = failed_step.numpy()

        diverged = failed_host != kernels.FAILED_NONE
        messages = []
        for world in np.flatnonzero(diverged):
            reason = (
                "non-finite state"
                if failed_host[world] == kernels.FAILED_NON_FINITE
                else "MuJoCo Warp overflow (contact or constraint rows)"
            )
            message = (
                f"network {int(world)} diverged at control step {int(failed_step_host[world])}: "
                f"{reason}"
            )
            messages.append(message)
            log.warning(message)
        fitness_host[diverged] = DIVERGED_FITNESS
        steps_run = np.where(diverged, failed_step_host, layout.episode_steps)
        return EvaluationResult(fitness_host, diverged, tuple(messages), int(steps_run.sum()))


def open_loop_on_both(compiled: CompiledFrog, controls: np.ndarray, device: str | None = None):
    """The same open-loop controls (steps, nu), one per physics step from the
    initial keyframe, on MuJoCo and on MuJoCo Warp (one world): a check of the
    GPU's physics on any creature. Returns ((head positions (steps, 3), contact
    counts (steps,)) on the CPU, the same on warp), after each step."""
    wp, mjw, _ = import_warp()
    mjm, layout = compiled.model, compiled.layout
    head = layout.head_body_id
    data = mujoco.MjData(mjm)
    mujoco.mj_resetDataKeyframe(mjm, data, layout.initial_key)
    cpu_head, cpu_contacts = [], []
    for ctrl in controls:
        data.ctrl[:] = ctrl
        mujoco.mj_step(mjm, data)
        cpu_head.append(data.xpos[head].copy())
        cpu_contacts.append(data.ncon)
    with wp.ScopedDevice(wp.get_device(device)):
        m = mjw.put_model(mjm)
        d = mjw.make_data(mjm, nworld=1, nconmax=max(int(mjm.ngeom), 1), njmax=128)
        mjw.reset_data_keyframe(m, d, layout.initial_key)
        warp_head, warp_contacts = [], []
        for ctrl in controls:
            wp.copy(d.ctrl, wp.array(np.asarray(ctrl, np.float32)[None, :], dtype=wp.float32))
            mjw.step(m, d)
            # step() leaves xpos and the contacts at the state before its
            # integration, as mj_step does: both lists hold the same instants.
            warp_head.append(d.xpos.numpy()[0, head].astype(np.float64))
            warp_contacts.append(int(d.nacon.numpy()[0]))
    return (
        (np.array(cpu_head), np.array(cpu_contacts)),
        (np.array(warp_head), np.array(warp_contacts)),
    )
