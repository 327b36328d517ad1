"""Where a paper-scale run's time goes beyond the open-loop floor of its
generations.

  nice -n 10 .venv-bpy45/bin/python -m lab.bench_run_overhead --generations 4

Per mode, a real EvolutionRun (the paper preset, the paper's ESP, seed 1) in a
temporary folder, one generation per `run.run(max_generations=1)` call, each
timed whole. Its parts are timed by wrapping the run's own objects (nothing
in frog_addon changes): the optimizer's ask and tell, the checkpoint
(`_save_checkpoint`: the .npz, the JSON, their fsyncs and the SHA-256), and
within `BatchEvaluator.evaluate` the batch calls (`Batch.step`, and
`Batch.forward` where an evaluator calls it), the network step, and the rest of the control loop
(network inputs, controls, divergence checks, fitness: evaluate less the
timed parts).

After each generation, its open-loop floor: the controls that generation's
networks applied, recorded in an untimed evaluation on another evaluator,
replayed by a plain `Batch.step(nstep=substeps)` loop (the same model, nsim,
substeps and threads; a persistent batch, the evaluator's kind, and a default
one; the floor is the faster of the two). The run and its floor alternate, so
that they share the machine's load. Figures are medians over the generations
(the first one included: ESP's initial population), wall clock and, beside
it, the process's CPU time (all threads), which a loaded machine disturbs
less. The ratio printed last is run / floor, both modes.
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from collections import defaultdict
from contextlib import contextmanager

import mujoco
import numpy as np
from mujoco import batch as mujoco_batch

from frog_addon.evolve.run import EvolutionRun
from frog_addon.evolve.run_settings import RunSettings
from frog_addon.model import presets
from frog_addon.sim import controller
from frog_addon.sim.evaluation import BatchEvaluator, default_thread_count
from lab.bench_evaluation import recorded_controls

MODES = ("muscle", "skeleton")


class Clock:
    """Wall and CPU seconds per part, for the generation being timed."""

    def __init__(self):
        self.on = False
        self.reset()

    def reset(self) -> None:
        self.wall: dict[str, float] = defaultdict(float)
        self.cpu: dict[str, float] = defaultdict(float)

    @contextmanager
    def part(self, name: str):
        if not self.on:
            yield
            return
        wall, cpu = time.perf_counter(), time.process_time()
        try:
            yield
        finally:
            self.wall[name] += time.perf_counter() - wall
            self.cpu[name] += time.process_time() - cpu

    def wrap(self, name: str, function):
        def timed(*args, **kwargs):
            with self.part(name):
                return function(*args, **kwargs)

        return timed


def instrument(run: EvolutionRun, clock: Clock, genomes_seen: list) -> None:
    """Time the run's parts by wrapping its objects' methods (this process only)."""
    optimizer, evaluator = run.optimizer, run.evaluator
    optimizer.ask = clock.wrap("ask", optimizer.ask)
    optimizer.tell = clock.wrap("tell", optimizer.tell)
    run._save_checkpoint = clock.wrap("checkpoint", run._save_checkpoint)
    make_batch = evaluator.batch_for

    def batch_for(nsim: int):
        batch = make_batch(nsim)
        if not getattr(batch, "_timed", False):
            object.__setattr__(batch, "step", clock.wrap("Batch.step", batch.step))
            object.__setattr__(batch, "forward", clock.wrap("Batch.forward", batch.forward))
            object.__setattr__(batch, "_timed", True)
        return batch

    evaluator.batch_for = batch_for
    evaluate = evaluator.evaluate

    def evaluate_and_remember(genomes, *args, **kwargs):
        genomes_seen.append(np.array(genomes))
        with clock.part("evaluate"):
            return evaluate(genomes, *args, **kwargs)

    evaluator.evaluate = evaluate_and_remember


def open_loop(model, layout, controls: np.ndarray, nthread: int, persistent: bool):
    """Wall and CPU seconds of a plain Batch.step loop over the recorded controls."""
    batch = mujoco_batch.Batch(model, controls.shape[1], nthread, persistent=persistent)
    ctrl = batch.bind("ctrl")
    batch.reset(keyframe=layout.initial_key)
    wall, cpu = time.perf_counter(), time.process_time()
    for step_controls in controls:
        ctrl[:] = step_controls
        batch.step(nstep=layout.substeps)
    return time.perf_counter() - wall, time.process_time() - cpu


def measure_mode(mode: str, generations: int, nthread: int) -> dict[str, list[tuple[float, float]]]:
    """Per part, one (wall, cpu) pair per generation."""
    clock = Clock()
    step_network = controller.ElmanNetworks.step
    controller.ElmanNetworks.step = clock.wrap("network step", step_network)
    parts: dict[str, list[tuple[float, float]]] = defaultdict(list)
    try:
        with tempfile.TemporaryDirectory() as folder:
            settings = RunSettings(mode=mode, generations=generations, seed=1)
            run = EvolutionRun.create(
                os.path.join(folder, "run"), presets.paper_frog(), settings, nthread=nthread
            )
            recorder = BatchEvaluator(run.compiled, settings.symmetric, nthread)
            model, layout = run.compiled.model, run.compiled.layout
            genomes_seen: list[np.ndarray] = []
            instrument(run, clock, genomes_seen)
            for _ in range(generations):
                clock.reset()
                clock.on = True
                with clock.part("generation"):
                    run.run(max_generations=1)
                clock.on = False
                for name in clock.wall:
                    parts[name].append((clock.wall[name], clock.cpu[name]))
                controls = recorded_controls(recorder, genomes_seen[-1])
                floors = [
                    open_loop(model, layout, controls, nthread, persistent)
                    for persistent in (True, False)
                ]
                parts["floor, persistent batch"].append(floors[0])
                parts["floor, default batch"].append(floors[1])
                parts["floor"].append(min(floors))
    finally:
        controller.ElmanNetworks.step = step_network
    return parts


ROWS = (
    ("generation", "generation, whole (run.run(max_generations=1))"),
    ("evaluate", "  evaluate"),
    ("Batch.step", "    Batch.step"),
    ("Batch.forward", "    Batch.forward (the evaluators before batching)"),
    ("network step", "    network step (ElmanNetworks.step)"),
    ("loop rest", "    rest of the control loop"),
    ("ask", "  ask"),
    ("tell", "  tell"),
    ("checkpoint", "  checkpoint (npz + json, fsync, SHA-256)"),
    ("run rest", "  rest (history, event)"),
    ("floor", "open-loop floor (the faster batch)"),
    ("floor, persistent batch", "  persistent batch"),
    ("floor, default batch", "  default batch"),
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--generations", type=int, default=4)
    parser.add_argument("--threads", type=int, default=0, help="0: all cores")
    parser.add_argument("--modes", nargs="+", default=list(MODES), choices=MODES)
    args = parser.parse_args()
    nthread = args.threads or default_thread_count()
    print(
        f"{os.cpu_count()} cores, {nthread} simulation threads, {args.generations} generations "
        f"per mode, mujoco {mujoco.__version__}, numpy {np.__version__}, load average "
        f"{', '.join(f'{x:.1f}' for x in os.getloadavg())} at the start"
    )
    ratios = []
    for mode in args.modes:
        parts = measure_mode(mode, args.generations, nthread)
        n = args.generations
        for name, (inner, whole) in {
            "loop rest": (("Batch.step", "Batch.forward", "network step"), "evaluate"),
            "run rest": (("evaluate", "ask", "tell", "checkpoint"), "generation"),
        }.items():
            parts[name] = [
                tuple(parts[whole][g][k] - sum(parts[p][g][k] for p in inner if p in parts)
                      for k in (0, 1))
                for g in range(n)
            ]
        print(f"\n{mode}: seconds per generation, median over {n} (wall / CPU of all threads)")
        for key, label in ROWS:
            if not parts[key]:
                continue
            wall = statistics.median(w for w, _ in parts[key])
            cpu = statistics.median(c for _, c in parts[key])
            print(f"  {label:52s} {wall:8.4f} / {cpu:8.4f}")
        pairs = zip(parts["generation"], parts["floor"], strict=True)
        per_generation = [(g[0] / f[0], g[1] / f[1]) for g, f in pairs]
        ratios.append(
            (
                mode,
                statistics.median(r for r, _ in per_generation),
                statistics.median(r for _, r in per_generation),
                [round(r, 3) for r, _ in per_generation],
            )
        )
    print(f"\nload average {', '.join(f'{x:.1f}' for x in os.getloadavg())} at the end")
    for mode, wall, cpu, each in ratios:
        print(
            f"ratio {mode:8s} run / open-loop floor = {wall:.3f} wall, {cpu:.3f} CPU "
            f"(median over generations; wall per generation {each})"
        )


if __name__ == "__main__":
    main()
