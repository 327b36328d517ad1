"""How fast ESP's batched evaluation is, measured side by side in one run.

  .venv-bpy45/bin/python -m lab.bench_evaluation --repeats 5

1. Evaluation efficiency: control steps per second of BatchEvaluator.evaluate
   (networks, inputs, divergence checks, sensors brought up to date) divided
   by the open-loop floor: a plain `Batch.step(nstep=substeps)` loop of the
   same model, nsim, substeps and thread count replaying the very controls the
   networks produced (so both run the same physics, contact for contact).
2. Against the naive peer: one MjData per network, a per-network numpy Elman
   network (matmul), `mj_step` x substeps per control step, as most people
   would write it; single-threaded, as such a loop is.
3. The paper-scale run (Table 2: 20 hidden units, 10 neurons per
   subpopulation, 10 trials per neuron = 100 networks per generation, 100
   generations, 200 control steps of 10 substeps): a few generations of a real
   EvolutionRun (checkpoints included), extrapolated to 100 generations, and
   the ratio of its time to the open-loop floor's.

Timings are medians over --repeats; the machine is shared and noisy. The
ratios are printed last.
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time

import mujoco
import numpy as np
from mujoco import batch as mujoco_batch

from frog_addon.evolve.run import EvolutionRun
from frog_addon.evolve.run_settings import RunSettings
from frog_addon.model import presets
from frog_addon.sim import mjcf
from frog_addon.sim.evaluation import BatchEvaluator, default_thread_count

N_HIDDEN = 20
NETWORKS = 100  # Table 2: trials_per_neuron * subpop_size = 10 * 10


def recorded_controls(evaluator: BatchEvaluator, genomes: np.ndarray) -> np.ndarray:
    """The controls the networks apply at each control step, (steps, N, nu)."""
    batch = evaluator.batch_for(len(genomes))
    ctrl = batch.bind("ctrl")
    steps = evaluator.layout.episode_steps
    record = np.zeros((steps, len(genomes), evaluator.model.nu))
    calls = 0

    def remember():  # called before each control step: ctrl then holds the last one
        nonlocal calls
        if calls:
            record[calls - 1] = ctrl
        calls += 1
        return False

    evaluator.evaluate(genomes, should_stop=remember)
    record[calls - 1] = ctrl
    return record


def open_loop_seconds(model, layout, controls: np.ndarray, nthread: int, persistent: bool) -> float:
    batch = mujoco_batch.Batch(model, controls.shape[1], nthread, persistent=persistent)
    ctrl = batch.bind("ctrl")
    batch.reset(keyframe=layout.initial_key)
    start = time.perf_counter()
    for step_controls in controls:
        ctrl[:] = step_controls
        batch.step(nstep=layout.substeps)
    return time.perf_counter() - start


def naive_control_steps_per_s(compiled, genomes: np.ndarray, output_kind: str, io) -> float:
    """One MjData per network, a numpy network per network, plain Python loops."""
    model, layout = compiled.model, compiled.layout
    n_in = io.n_inputs
    start = time.perf_counter()
    steps = 0
    for genome in genomes:
        w_in, w_rec = genome[:, :n_in], genome[:, n_in : n_in + N_HIDDEN]
        w_out = genome[:, n_in + N_HIDDEN :].T
        data = mujoco.MjData(model)
        mujoco.mj_resetDataKeyframe(model, data, layout.initial_key)
        mujoco.mj_forward(model, data)
        hidden = np.zeros(N_HIDDEN)
        for _ in range(layout.episode_steps):
            inputs = io.inputs(data.sensordata[None], data.qpos[None])[0]
            hidden = 1 / (1 + np.exp(-(w_in @ inputs + w_rec @ hidden)))
            out = w_out @ hidden
            out = 1 / (1 + np.exp(-out)) if output_kind == "sigmoid" else np.tanh(out)
            data.ctrl[:] = out[io.output_of_actuator]
            for _ in range(layout.substeps):
                mujoco.mj_step(model, data)
            steps += 1
    return steps / (time.perf_counter() - start)


def paper_run_generation_seconds(mode: str, generations: int, nthread: int) -> list[float]:
    settings = RunSettings(mode=mode, generations=generations, seed=1)
    with tempfile.TemporaryDirectory() as folder:
        run = EvolutionRun.create(
            os.path.join(folder, "run"), presets.paper_frog(), settings, nthread=nthread
        )
        times = []
        for _ in range(generations):
            start = time.perf_counter()
            run.run(max_generations=1)
            times.append(time.perf_counter() - start)
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--threads", type=int, default=0, help="0: all cores")
    parser.add_argument(
        "--naive-networks", type=int, default=10, help="networks the naive loop runs"
    )
    parser.add_argument("--paper-generations", type=int, default=3, help="generations measured")
    parser.add_argument("--modes", nargs="+", default=["muscle", "skeleton"])
    args = parser.parse_args()
    nthread = args.threads or default_thread_count()
    print(
        f"{os.cpu_count()} cores, {nthread} simulation threads, {NETWORKS} networks, "
        f"{N_HIDDEN} hidden units, repeats {args.repeats}; numpy {np.__version__}, "
        f"mujoco {mujoco.__version__}"
    )
    ratios = []
    for mode in args.modes:
        compiled = mjcf.build_model(presets.paper_frog(), mode)
        model, layout = compiled.model, compiled.layout
        evaluator = BatchEvaluator(compiled, symmetric=True, nthread=nthread)
        shape = evaluator.network_shape(N_HIDDEN)
        genomes = np.random.default_rng(0).uniform(-6, 6, (NETWORKS, N_HIDDEN, shape.genome_length))
        controls = recorded_controls(evaluator, genomes)
        control_steps = NETWORKS * layout.episode_steps

        closed, floor, floor_persistent = [], [], []
        for _ in range(args.repeats):
            start = time.perf_counter()
            result = evaluator.evaluate(genomes)
            closed.append(time.perf_counter() - start)
            floor.append(open_loop_seconds(model, layout, controls, nthread, persistent=False))
            floor_persistent.append(
                open_loop_seconds(model, layout, controls, nthread, persistent=True)
            )
        assert result.n_diverged == 0, result.messages
        closed_rate = control_steps / statistics.median(closed)
        floor_rate = control_steps / statistics.median(floor)
        floor_persistent_rate = control_steps / statistics.median(floor_persistent)
        best_floor_rate = max(floor_rate, floor_persistent_rate)
        print(
            f"\n{mode} mode ({shape.n_inputs}-{shape.n_hidden}-{shape.n_outputs} networks, "
            f"{model.nu} actuators, {layout.substeps} substeps per control step)"
        )
        print(
            f"  batched ESP evaluation   {closed_rate:9.0f} control steps/s "
            f"({closed_rate * layout.substeps:.0f} physics steps/s)"
        )
        print(
            f"  open-loop Batch.step     {floor_rate:9.0f} control steps/s (default batch), "
            f"{floor_persistent_rate:.0f} (persistent batch)"
        )

        naive = [
            naive_control_steps_per_s(
                compiled, genomes[: args.naive_networks], evaluator.io.output_kind, evaluator.io
            )
            for _ in range(args.repeats)
        ]
        naive_rate = statistics.median(naive)
        print(
            f"  naive loop, one MjData per network  {naive_rate:9.0f} control steps/s "
            f"({args.naive_networks} networks)"
        )

        times = paper_run_generation_seconds(mode, args.paper_generations, nthread)
        generation_s = statistics.median(times)
        floor_generation_s = control_steps / best_floor_rate
        print(
            f"  paper-scale run: generations took {', '.join(f'{t:.2f}' for t in times)} s; "
            f"100 generations ~ {100 * generation_s / 60:.1f} min (extrapolated from "
            f"{len(times)}); the open-loop floor ~ {100 * floor_generation_s / 60:.1f} min"
        )
        ratios.append(
            (
                mode,
                closed_rate / best_floor_rate,
                closed_rate / naive_rate,
                generation_s / floor_generation_s,
                100 * generation_s,
            )
        )

    print()
    for mode, efficiency, speedup, paper_ratio, paper_s in ratios:
        print(
            f"ratio {mode:8s} evaluation efficiency (batched / open-loop floor) = {efficiency:.3f}"
            f"   (target >= 0.9)"
        )
        print(f"ratio {mode:8s} speed-up over the naive loop = {speedup:.2f}x   (target >= 3x)")
        print(
            f"ratio {mode:8s} paper-scale run / open-loop floor = {paper_ratio:.3f}"
            f"   (100 generations ~ {paper_s / 60:.1f} min, extrapolated)"
        )


if __name__ == "__main__":
    main()
