"""Which MuJoCo settings the frog's physics needs: how far each candidate
setting moves the frog from a converged reference, and what it costs.

  nice -n 10 .venv-bpy45/bin/python -m lab.physics_study --repeats 3

Per candidate (lab/physics_candidates.py), against guards.REFERENCE_*
(40 substeps, tolerance 1e-12), with the bounds of lab/guards.py:

(a) rest (guards.rest): the relaxed muscle frog and the servo-held skeleton
    frog after 1 s: torso height (mm off the reference, worse mode) and the
    largest joint-angle difference (degrees, worse mode);
(b) jump (guards.extensor_jump): the muscle frog's all-extensors pulse:
    flight time and head rise (and their difference from the reference);
    `airborne` is all the time without floor contact, landing hops included;
(c) evolved networks, per mode: the mean fitness of the 100 networks of the
    last generation against the reference's (the bound), the median of the
    100 networks' own relative differences, and Spearman's rank correlation
    of the 100 with the reference's; the head paths of the 12 best evolved
    controllers (median over them of the largest distance from the
    reference's path, mm);
audit (lab/physics_audit.py) over the 12 best controllers' episodes: the
    deepest floor penetration (mm) and the most mechanical energy an episode
    gained beyond its actuators' positive work (J: energy the integrator made);
cost: the 100 evolved networks through BatchEvaluator (a paper-scale
    generation), median seconds over --repeats rounds (candidates
    interleaved), and the speed against V1 (the settings of 8722dd5).

Controllers: by default evolved by physics_candidates.evolved_controllers
(the 12 best of 2 seeds' short runs under V1's physics, and the last
generation of the first). `--runs DIR` takes them from the finished runs in
DIR's run folders instead (physics_candidates.run_controllers: each run's
best network, and 10 networks of each run's evolved subpopulations, 100 for
10 runs), e.g. the 10-seed reproduction's /work/runs/paper10/runs.

Per-network fitness is not a converged quantity: the contacts are chaotic,
and 8722dd5's own setting differs from the reference by up to 7 % on single
networks (Spearman about 0.75). The mean over 100 networks converges; it is
what the bound holds (docs/model.md, "Physics settings").
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import time
from dataclasses import dataclass

import mujoco
import numpy as np

from frog_addon.sim.evaluation import BatchEvaluator, default_thread_count
from frog_addon.sim.trajectory import replay
from lab import guards
from lab.physics_audit import audit_genome
from lab.physics_candidates import (
    CANDIDATES,
    MODES,
    REFERENCE,
    V1,
    Candidate,
    RunsError,
    default_spec,
    evolved_controllers,
    run_controllers,
)


@dataclass
class Physics:
    """What one setting's frog does, per mode."""

    rest: dict[str, guards.Rest]
    jump: guards.Jump
    servo_reach_rad: float
    fitness: dict[str, np.ndarray]
    """(100,): the last generation's networks."""
    head_paths_m: dict[str, np.ndarray]
    """(C, frames, 3): the best controllers' head paths."""
    penetration_m: dict[str, float]
    """Median over the best controllers of their episodes' deepest penetration."""
    energy_made_j: dict[str, float]


def spearman(a: np.ndarray, b: np.ndarray) -> float:
    """Spearman's rank correlation (no ties: fitnesses are continuous; scipy
    is not in the venvs)."""
    rank_a, rank_b = (np.argsort(np.argsort(x)).astype(float) for x in (a, b))
    return float(np.corrcoef(rank_a, rank_b)[0, 1])


def measure(candidate: Candidate, spec, controllers) -> Physics:
    rests, fitness, paths, penetration, energy_made = {}, {}, {}, {}, {}
    for mode in MODES:
        compiled = candidate.build(spec, mode)
        rests[mode] = guards.rest(compiled, spec)
        if mode == "muscle":
            jump = guards.extensor_jump(compiled)
        else:
            reach = guards.servo_reach(compiled, spec)
        evaluator = BatchEvaluator(compiled, symmetric=True)
        fitness[mode] = evaluator.evaluate(controllers[mode].generation).fitness
        mode_paths, depths, made = [], [], []
        for genome in controllers[mode].genomes:
            mode_paths.append(replay(compiled, genome).head_position_m)
            audit = audit_genome(compiled, genome)
            depths.append(float(audit.deepest_penetration_m.max()))
            made.append(audit.energy_gain_j - audit.positive_work_j)
        paths[mode] = np.stack(mode_paths)
        penetration[mode] = float(np.median(depths))
        energy_made[mode] = max(made)
    return Physics(rests, jump, reach, fitness, paths, penetration, energy_made)


@dataclass
class Deviation:
    """How far one setting moves one mode's frog from the reference."""

    rest_torso_m: float
    rest_angle_rad: float
    mean_fitness_relative: float
    median_fitness_relative: float
    spearman: float
    head_path_m: float
    penetration_m: float
    """Deeper than the reference's (median), m."""


def deviation(physics: Physics, reference: Physics, mode: str) -> Deviation:
    ours, theirs = physics.fitness[mode], reference.fitness[mode]
    distance = np.linalg.norm(physics.head_paths_m[mode] - reference.head_paths_m[mode], axis=2)
    rest, rest_reference = physics.rest[mode], reference.rest[mode]
    return Deviation(
        rest_torso_m=abs(rest.torso_height_m - rest_reference.torso_height_m),
        rest_angle_rad=float(np.abs(rest.joint_angles_rad - rest_reference.joint_angles_rad).max()),
        mean_fitness_relative=float(ours.mean() / theirs.mean() - 1),
        median_fitness_relative=float(np.median(np.abs(ours / theirs - 1))),
        spearman=spearman(ours, theirs),
        head_path_m=float(np.median(distance.max(axis=1))),
        penetration_m=physics.penetration_m[mode] - reference.penetration_m[mode],
    )


def broken_bounds(physics: Physics, reference: Physics, mode: str) -> list[str]:
    g, d = guards, deviation(physics, reference, mode)
    checks = [
        (d.rest_torso_m <= g.REST_TORSO_M, "rest torso height"),
        (d.rest_angle_rad <= g.REST_ANGLE_RAD, "rest joint angle"),
        (abs(d.mean_fitness_relative) <= g.FITNESS_RELATIVE, "fitness"),
        (d.penetration_m <= g.PENETRATION_EXCESS_M, "penetration"),
        (physics.energy_made_j[mode] <= g.ENERGY_MADE_J, "energy made"),
    ]
    if mode == "muscle":
        jump, jump_reference = physics.jump, reference.jump
        checks += [
            (abs(jump.flight_s / jump_reference.flight_s - 1) <= g.FLIGHT_RELATIVE, "flight"),
            (
                abs(jump.head_rise_m / jump_reference.head_rise_m - 1) <= g.HEAD_RISE_RELATIVE,
                "head rise",
            ),
        ]
    else:
        checks.append((physics.servo_reach_rad <= g.SERVO_REACH_RAD, "servo reach"))
    return [message for ok, message in checks if not ok]


def generation_seconds(candidates, spec, controllers, repeats: int, nthread: int) -> dict:
    """Median seconds of a paper-scale generation per candidate and mode,
    candidates interleaved in each round so that the machine's load is shared."""
    evaluators = {
        (c.name, mode): BatchEvaluator(c.build(spec, mode), symmetric=True, nthread=nthread)
        for c in candidates for mode in MODES
    }
    times = {key: [] for key in evaluators}
    for _ in range(repeats):
        for key, evaluator in evaluators.items():
            start = time.perf_counter()
            evaluator.evaluate(controllers[key[1]].generation)
            times[key].append(time.perf_counter() - start)
    return {key: statistics.median(values) for key, values in times.items()}


def pair(values: dict[str, float], form: str) -> str:
    return " / ".join(format(values[m], form) for m in MODES)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--preset", default="paper")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--threads", type=int, default=0, help="0: all cores")
    parser.add_argument(
        "--settings", type=int, nargs="+", default=None,
        help="indices into physics_candidates.CANDIDATES (default: all; V1 is always timed)",
    )
    parser.add_argument("--no-cost", action="store_true", help="skip the timing")
    parser.add_argument(
        "--runs", default=None,
        help="a folder of finished run folders to take the controllers from (default: evolve "
        "them, physics_candidates.evolved_controllers)",
    )
    args = parser.parse_args()
    chosen = CANDIDATES if args.settings is None else [CANDIDATES[i] for i in args.settings]
    timed = [] if args.no_cost else list(dict.fromkeys([V1, *chosen]))
    nthread = args.threads or default_thread_count()
    spec = default_spec(args.preset)
    print(
        f"{os.cpu_count()} cores, {nthread} simulation threads, preset {args.preset!r}, "
        f"mujoco {mujoco.__version__}, numpy {np.__version__}"
    )
    try:
        controllers = {
            mode: evolved_controllers(spec, mode) if args.runs is None
            else run_controllers(args.runs, spec, mode)
            for mode in MODES
        }
    except RunsError as error:
        raise SystemExit(f"error: {error}") from None
    print(
        "controllers: " + ("evolved here (physics_candidates.evolved_controllers)"
                           if args.runs is None else f"from the runs in {args.runs}") + "; "
        + ", ".join(f"{m} {len(c.genomes)} best and a generation of {len(c.generation)}"
                    for m, c in controllers.items())
    )
    reference = measure(REFERENCE, spec, controllers)
    print(
        f"reference: rest torso {reference.rest['muscle'].torso_height_m * 1000:.2f} / "
        f"{reference.rest['skeleton'].torso_height_m * 1000:.2f} mm (muscle / skeleton); jump "
        f"flight {reference.jump.flight_s:.4f} s, airborne {reference.jump.airborne_s:.4f} s, "
        f"head rise {reference.jump.head_rise_m * 1000:.1f} mm; mean fitness "
        f"{reference.fitness['muscle'].mean():.2f} / {reference.fitness['skeleton'].mean():.2f}; "
        f"median deepest penetration {reference.penetration_m['muscle'] * 1000:.2f} / "
        f"{reference.penetration_m['skeleton'] * 1000:.2f} mm"
    )
    seconds = generation_seconds(timed, spec, controllers, args.repeats, nthread)
    print(
        "\n| setting | mode | rest torso mm | rest angle deg | jump flight s / airborne s / "
        "head rise mm, or servo reach deg | mean fitness | median network | Spearman | "
        "head path mm | penetration mm | energy made J | generation s | speed-up | bounds |"
    )
    print("|---" * 14 + "|")
    for candidate in chosen:
        physics = measure(candidate, spec, controllers)
        for mode in MODES:
            d = deviation(physics, reference, mode)
            jump = physics.jump
            jumped = (
                f"{jump.flight_s:.4f} / {jump.airborne_s:.4f} / {jump.head_rise_m * 1000:.1f}"
                if mode == "muscle" else f"{math.degrees(physics.servo_reach_rad):.1f}"
            )
            if candidate in timed:
                generation = seconds[(candidate.name, mode)]
                cost = f"{generation:.2f} | {seconds[(V1.name, mode)] / generation:.2f}x"
            else:
                cost = "- | -"
            broken = broken_bounds(physics, reference, mode)
            print(
                f"| {candidate.name} | {mode} | {d.rest_torso_m * 1000:.2f} | "
                f"{math.degrees(d.rest_angle_rad):.2f} | {jumped} | "
                f"{d.mean_fitness_relative:+.2%} | {d.median_fitness_relative:.2%} | "
                f"{d.spearman:.2f} | {d.head_path_m * 1000:.0f} | "
                f"{physics.penetration_m[mode] * 1000:.2f} | {physics.energy_made_j[mode]:.4f} | "
                f"{cost} | {'outside: ' + ', '.join(broken) if broken else 'inside'} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
