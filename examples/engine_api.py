"""The bpy-free core on its own: spec -> MJCF -> EvolutionRun -> replay -> trajectory.

    .venv-bpy45/bin/python examples/engine_api.py [--out runs/engine_api]

No Blender here: the core (`frog_addon/`) needs only numpy and mujoco, so this
runs in any Python that has them (docs/core_api.md is the reference). With
FROG_EXAMPLE_QUICK=1 the budget is a few seconds (how `make test` runs it).
"""

import argparse
import os
import shutil
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the repository root

from frog_addon.evolve.run import EvolutionRun  # noqa: E402
from frog_addon.evolve.run_settings import RunSettings  # noqa: E402
from frog_addon.model import presets  # noqa: E402
from frog_addon.model.spec import save_spec  # noqa: E402
from frog_addon.model.validation import validate  # noqa: E402
from frog_addon.sim import mjcf  # noqa: E402
from frog_addon.sim.metrics import episode_metrics  # noqa: E402
from frog_addon.sim.trajectory import load_trajectory, replay, save_trajectory  # noqa: E402

QUICK = os.environ.get("FROG_EXAMPLE_QUICK") == "1"


def print_progress(event):
    if event.kind == "generation":
        print(f"generation {event.generation}/{event.generations}: best"
              f" {event.best_fitness:.1f} m, {event.evaluations_per_s:.0f} evaluations/s,"
              f" ETA {event.eta_s:.0f} s", flush=True)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("runs/engine_api"))
    out = parser.parse_args(argv).out

    # 1. The model: the paper's frog as plain dataclasses (a FrogSpec). Change
    #    anything (a muscle's U, a joint's range, the episode's length) here.
    spec = presets.paper_frog(control_mode="muscle")
    if QUICK:
        spec.environment.episode_steps = 30
    problems = validate(spec)
    if problems:
        raise SystemExit("\n".join(f"error: {problem}" for problem in problems))
    out.mkdir(parents=True, exist_ok=True)
    save_spec(spec, out / "frog.json")  # the JSON that `--spec` and Blender's import read

    # 2. MJCF: a self-contained MuJoCo model, compiled, and the layout saying
    #    which actuators the network drives and which sensors it reads.
    compiled = mjcf.build_model(spec)
    (out / "frog.xml").write_text(compiled.xml)
    print(f"MJCF: {compiled.model.nbody - 1} bodies, {compiled.model.njnt} joints,"
          f" {compiled.model.nu} actuators, {len(compiled.layout.output_actuators(True))}"
          " network outputs (symmetric)")

    # 3. Evolution: ESP in a run folder, checkpointed after every generation.
    #    run.start() would evolve in a background thread (poll run.events);
    #    run.run() blocks. The paper's Table 2 settings are the defaults.
    settings = RunSettings(mode="muscle", generations=10, seed=1)
    if QUICK:
        settings = RunSettings(mode="muscle", generations=2, seed=1, n_hidden=4,
                               subpop_size=4, trials_per_neuron=2)
    folder = out / "run"
    if folder.exists():
        shutil.rmtree(folder)  # this example's own earlier run: start afresh
    run = EvolutionRun.create(folder, spec, settings)
    run.callback = print_progress  # called from the run's thread after each generation
    status = run.run()
    print(f"{status.state}: {status.evaluations} evaluations, best fitness"
          f" {run.best_fitness:.2f} m (the head's distance to the light summed over the"
          " episode; lower is better)")

    # 4. Replay: the best network on one MjData, recorded frame by frame. It is
    #    exact: the replayed fitness is the one evolution measured.
    trajectory = replay(run.compiled, run.best_genome, settings.symmetric)
    assert trajectory.fitness == run.best_fitness, (trajectory.fitness, run.best_fitness)
    save_trajectory(trajectory, folder)  # trajectory.json + .npz: what Blender bakes

    # 5. The trajectory: arrays per frame (bodies, joints, muscles, head, feet).
    trajectory = load_trajectory(folder)
    metrics = episode_metrics(trajectory)
    head = trajectory.head_position_m
    print(f"trajectory: {trajectory.n_frames} frames at {1 / trajectory.control_step_s:.0f}"
          f" fps; head {head[-1, 0] - head[0, 0]:+.3f} m forward, highest {head[:, 2].max():.3f} m;"
          f" jumps: {metrics.jumps}")
    print(f"outputs in {out}")


if __name__ == "__main__":
    main()
