"""Where a control step's physics time goes: MuJoCo's own per-stage timers
(`MjData.timer`) for both modes of the paper frog, driven by evolved
controllers, for each physics setting of lab/physics_candidates.py.

  nice -n 10 .venv-bpy45/bin/python -m lab.bench_physics_profile [--settings 0 7]

Each evolved controller (12 per mode) runs its episode on one MjData as the
evaluator does (substeps x mj_step, then mj_forward for the sensors); the
timers are summed over all of them and printed in microseconds per control
step. Stages: kinematics (with tendons and sensors' frames), inertia (mass
matrix and its factor), collision, constraint making, the constraint solver,
velocity, actuation, integration (advance); `forward` is every mj_forward's
total (the ones inside mj_step and the extra one), `step` every mj_step's.
The timers add up to the stages MuJoCo times; one MjData on one thread, so
the figures are the physics alone, without the batch's threads.
"""

from __future__ import annotations

import argparse
import os

import mujoco
import numpy as np

from frog_addon.sim.evaluation import ControlIO
from frog_addon.sim.mjcf import initial_data
from lab.guards import network_episode
from lab.physics_candidates import CANDIDATES, MODES, default_spec, evolved_controllers

STAGES = (
    ("step", mujoco.mjtTimer.mjTIMER_STEP),
    ("forward", mujoco.mjtTimer.mjTIMER_FORWARD),
    ("kinematics", mujoco.mjtTimer.mjTIMER_POS_KINEMATICS),
    ("inertia", mujoco.mjtTimer.mjTIMER_POS_INERTIA),
    ("collision", mujoco.mjtTimer.mjTIMER_POS_COLLISION),
    ("make constraints", mujoco.mjtTimer.mjTIMER_POS_MAKE),
    ("solver", mujoco.mjtTimer.mjTIMER_CONSTRAINT),
    ("velocity", mujoco.mjtTimer.mjTIMER_VELOCITY),
    ("actuation", mujoco.mjtTimer.mjTIMER_ACTUATION),
    ("advance", mujoco.mjtTimer.mjTIMER_ADVANCE),
)


def profile(compiled, genomes: np.ndarray) -> tuple[dict[str, float], float, float]:
    """Per control step: microseconds per stage; contacts and solver
    iterations per physics step."""
    model, layout = compiled.model, compiled.layout
    io = ControlIO.of(layout, True)
    totals = dict.fromkeys((name for name, _ in STAGES), 0.0)
    contacts = iterations = physics_steps = 0
    for genome in genomes:
        data = initial_data(compiled)
        before = {name: data.timer[timer].duration for name, timer in STAGES}
        for _ in network_episode(model, layout, io, genome, data):
            contacts += data.ncon
            iterations += int(data.solver_niter[0])
            physics_steps += 1
        for name, timer in STAGES:
            totals[name] += data.timer[timer].duration - before[name]
    control_steps = len(genomes) * layout.episode_steps
    per_step = {name: 1e6 * seconds / control_steps for name, seconds in totals.items()}
    return per_step, contacts / physics_steps, iterations / physics_steps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--preset", default="paper")
    parser.add_argument(
        "--settings", type=int, nargs="+", default=None,
        help="indices into physics_candidates.CANDIDATES (default: all)",
    )
    args = parser.parse_args()
    spec = default_spec(args.preset)
    chosen = CANDIDATES if args.settings is None else [CANDIDATES[i] for i in args.settings]
    print(f"{os.cpu_count()} cores, 1 thread, preset {args.preset!r}, mujoco {mujoco.__version__}")
    header = "| setting | mode | " + " | ".join(n for n, _ in STAGES) + " | contacts | solver its |"
    print("microseconds per control step (one MjData)\n\n" + header)
    print("|" + "---|" * (header.count("|") - 1))
    for mode in MODES:
        genomes = evolved_controllers(spec, mode).genomes
        for candidate in chosen:
            per_step, contacts, iterations = profile(candidate.build(spec, mode), genomes)
            print(
                f"| {candidate.name} | {mode} | "
                + " | ".join(f"{per_step[n]:.0f}" for n, _ in STAGES)
                + f" | {contacts:.1f} | {iterations:.2f} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
