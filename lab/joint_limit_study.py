"""Which joint-limit settings keep the frog's joints in their ranges: how far
each candidate (mjcf joint limits: solref, solimp, margin) lets evolved
gaits drive a joint past its range, and whether it stays inside the
physics bounds of lab/guards.py.

  nice -n 10 .venv-core/bin/python -m lab.joint_limit_study --mode muscle \\
      --generations 15 --out docs/results/joint-limits/muscle.json
  nice -n 10 .venv-core/bin/python -m lab.joint_limit_study --report \\
      docs/results/joint-limits/muscle.json docs/results/joint-limits/skeleton.json

Per candidate and mode, at the shipped numerics (physics_options.PHYSICS, the mode's
substeps):

- excess: the most any joint goes past its range at any physics step
  (guards.range_excess; degrees, and which joint), for
  (1) replays of the shipped example runs of that mode (their networks were
      evolved on MuJoCo's default limits), and
  (2) a short evolution on the candidate itself (the paper's ESP, Table 2,
      seed 1, --generations): its best network and the best distinct
      networks of its last generation (an evolved controller uses whatever
      the physics lets it; measuring old controllers only is not enough);
  the bound is guards.RANGE_EXCESS_RAD (2 degrees);
- the guards against the converged reference of the same candidate (40
  substeps, implicitfast, 1e-12: guards.REFERENCE_*): rest (torso mm,
  joint angles degrees), the muscle frog's all-extensors pulse (flight and
  head rise, %), the servos' reach (degrees, skeleton), and the audit over
  the evolved networks (lab/physics_audit.py: median deepest floor
  penetration against the reference's, the most energy an episode made);
- the best fitness the short evolution reached, and its CPU seconds.

Every candidate's evolution starts from the same seed, so the rows differ by
the physics only. Results go to --out as JSON (one file per mode, so the
two modes can run side by side); --report prints the table from them.
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import json
import math
import platform
import shlex
import subprocess
import time
from pathlib import Path

import mujoco
import numpy as np

from frog_addon.evolve.example_runs import load_example, shipped_examples
from frog_addon.evolve.run_settings import RunSettings
from frog_addon.model import files
from frog_addon.model.spec import FrogSpec, JointLimits
from frog_addon.sim import mjcf, physics_options
from frog_addon.sim.evaluation import BatchEvaluator
from frog_addon.sim.variants import preset
from lab import guards
from lab.physics_audit import audit_genome
from lab.physics_candidates import distinct_best

MODES = ("muscle", "skeleton")
N_HIDDEN = 20
# The deadbeat limit at the shipped step (1/600 s): a time constant of two
# steps (MuJoCo's floor, refsafe) with damping ratio 0.5 gives b = 1/h and
# k = 1/h^2, so the discrete spring-damper corrects a violation in one step
# (see docs/model.md, "Joint limits").
TWO_STEPS_S = 2.0 / 600.0
DEADBEAT = (TWO_STEPS_S, 0.5)
DEFAULT_SOLIMP = physics_options.MUJOCO_JOINT_LIMITS.solimp

CANDIDATES = {
    "MuJoCo's default (0.02 s, 1)": physics_options.MUJOCO_JOINT_LIMITS,
    "2 steps, critically damped": JointLimits((TWO_STEPS_S, 1.0), DEFAULT_SOLIMP),
    "2 steps, deadbeat": JointLimits(DEADBEAT, DEFAULT_SOLIMP),
    "deadbeat, impedance 0.99-0.999": JointLimits(DEADBEAT, (0.99, 0.999, 0.001, 0.5, 2.0)),
    "deadbeat, margin 2 deg": JointLimits(DEADBEAT, DEFAULT_SOLIMP, math.radians(2.0)),
    "deadbeat, margin 3 deg": JointLimits(DEADBEAT, DEFAULT_SOLIMP, math.radians(3.0)),
    "deadbeat, margin 3 deg, impedance 0.5-0.99 over it": JointLimits(
        DEADBEAT, (0.5, 0.99, math.radians(3.0), 0.5, 2.0), math.radians(3.0)
    ),
}


def with_limits(spec: FrogSpec, limits: JointLimits, substeps: int | None = None) -> FrogSpec:
    environment = dataclasses.replace(spec.environment, joint_limits=limits)
    if substeps is not None:
        environment = dataclasses.replace(environment, substeps=substeps)
    return dataclasses.replace(spec, environment=environment)


def worst(excess: guards.RangeExcess, names) -> dict:
    index = int(np.argmax(excess.every_step_rad))
    return {
        "step_deg": math.degrees(float(excess.every_step_rad[index])),
        "frame_deg": math.degrees(float(excess.every_frame_rad.max())),
        "joint": names[index],
        "fitness": excess.fitness,
    }


def short_evolution(compiled: mjcf.CompiledFrog, mode: str, generations: int, per_run: int):
    """The paper's ESP (Table 2, seed 1) for `generations` on `compiled`: the
    best network, the best distinct networks of the last generation, the
    best fitness, the CPU seconds."""
    start = time.process_time()
    evaluator = BatchEvaluator(compiled, symmetric=True, nthread=1)
    shape = evaluator.network_shape(N_HIDDEN)
    esp = RunSettings(mode=mode, seed=1).make_optimizer(shape.genome_length)
    best_fitness, best_genome = math.inf, None
    for _ in range(generations):
        generation = esp.ask()
        fitness = evaluator.evaluate(generation.genomes, N_HIDDEN).fitness
        esp.tell(fitness)
        index = int(np.argmin(fitness))
        if fitness[index] < best_fitness:
            best_fitness, best_genome = float(fitness[index]), generation.genomes[index].copy()
    chosen = [best_genome, *distinct_best(generation, fitness, per_run)]
    return chosen, best_fitness, time.process_time() - start


def study(mode: str, generations: int, per_run: int, names: list[str]) -> dict:
    spec = preset("paper", control_mode=mode)
    examples = [load_example(f) for f in shipped_examples()]
    examples = [e for e in examples if e.settings.mode == mode]
    rows = {}
    for name, limits in CANDIDATES.items():
        if names and name not in names:
            continue
        candidate = with_limits(spec, limits)
        compiled = mjcf.build_model(candidate, mode)
        reference = mjcf.build_model(
            with_limits(spec, limits, guards.REFERENCE_SUBSTEPS), mode, guards.REFERENCE_PHYSICS
        )
        joints = compiled.layout.joint_names
        replays = {
            e.name: worst(guards.range_excess(compiled, e.genome, e.settings.symmetric), joints)
            for e in examples
        }
        genomes, best_fitness, cpu_s = short_evolution(compiled, mode, generations, per_run)
        evolved = [worst(guards.range_excess(compiled, g), joints) for g in genomes]
        depths, reference_depths, made = [], [], []
        for genome in genomes:
            audit = audit_genome(compiled, genome)
            depths.append(float(audit.deepest_penetration_m.max()))
            made.append(audit.energy_gain_j - audit.positive_work_j)
            reference_depths.append(
                float(audit_genome(reference, genome).deepest_penetration_m.max())
            )
        rest, rest_ref = guards.rest(compiled, candidate), guards.rest(reference, candidate)
        row = {
            "limits": dataclasses.asdict(limits),
            "replays": replays,
            "evolved": evolved,
            "evolved_worst_step_deg": max(e["step_deg"] for e in evolved),
            "evolved_worst_frame_deg": max(e["frame_deg"] for e in evolved),
            "best_fitness": best_fitness,
            "evolution_cpu_s": cpu_s,
            "rest_torso_mm": 1000 * abs(rest.torso_height_m - rest_ref.torso_height_m),
            "rest_angle_deg": math.degrees(
                float(np.abs(rest.joint_angles_rad - rest_ref.joint_angles_rad).max())
            ),
            "penetration_mm": 1000 * float(np.median(depths)),
            "reference_penetration_mm": 1000 * float(np.median(reference_depths)),
            "energy_made_j": max(made),
        }
        if mode == "muscle":
            jump, jump_ref = guards.extensor_jump(compiled), guards.extensor_jump(reference)
            row["flight_pct"] = 100 * (jump.flight_s / jump_ref.flight_s - 1)
            row["head_rise_pct"] = 100 * (jump.head_rise_m / jump_ref.head_rise_m - 1)
        else:
            row["servo_reach_deg"] = math.degrees(guards.servo_reach(compiled, candidate))
        row["bounds"] = verdict(row, mode)
        rows[name] = row
        print(f"{mode} | {name} | {summary(row)}", flush=True)
    return rows


def verdict(row: dict, mode: str) -> str:
    failed = []
    bound = math.degrees(guards.RANGE_EXCESS_RAD)
    if row["evolved_worst_step_deg"] > bound:
        failed.append("excess (evolved)")
    if max(r["step_deg"] for r in row["replays"].values()) > bound:
        failed.append("excess (replays)")
    if row["rest_torso_mm"] > 1000 * guards.REST_TORSO_M:
        failed.append("rest torso")
    if row["rest_angle_deg"] > math.degrees(guards.REST_ANGLE_RAD):
        failed.append("rest angle")
    if row["penetration_mm"] - row["reference_penetration_mm"] > 1000 * guards.PENETRATION_EXCESS_M:
        failed.append("penetration")
    if row["energy_made_j"] > guards.ENERGY_MADE_J:
        failed.append("energy made")
    if mode == "muscle":
        if abs(row["flight_pct"]) > 100 * guards.FLIGHT_RELATIVE:
            failed.append("flight")
        if abs(row["head_rise_pct"]) > 100 * guards.HEAD_RISE_RELATIVE:
            failed.append("head rise")
    elif row["servo_reach_deg"] > math.degrees(guards.SERVO_REACH_RAD):
        failed.append("servo reach")
    return "inside" if not failed else "outside: " + ", ".join(failed)


def summary(row: dict) -> str:
    replays = " ".join(
        f"{name} {r['step_deg']:.2f} ({r['joint']})" for name, r in row["replays"].items()
    )
    mode_guard = (
        f"flight {row['flight_pct']:+.1f} % rise {row['head_rise_pct']:+.1f} %"
        if "flight_pct" in row else f"servo reach {row['servo_reach_deg']:.2f} deg"
    )
    return (
        f"replays {replays} | evolved {row['evolved_worst_step_deg']:.2f} "
        f"(frames {row['evolved_worst_frame_deg']:.2f}) | best {row['best_fitness']:.1f} | "
        f"rest {row['rest_torso_mm']:.2f} mm {row['rest_angle_deg']:.2f} deg | {mode_guard} | "
        f"penetration {row['penetration_mm']:.2f} (ref {row['reference_penetration_mm']:.2f}) mm"
        f" | energy made {row['energy_made_j']:.4f} J | {row['evolution_cpu_s']:.0f} CPU s | "
        f"{row['bounds']}"
    )


def _drive_excess(compiled: mjcf.CompiledFrog, controls, lift_m: float, seconds: float = 1.0):
    """The frog from its keyframe (raised lift_m) under `controls(t)`: the most
    any joint went past its range at any physics step (degrees, joint)."""
    model, layout = compiled.model, compiled.layout
    adr = list(layout.joint_qposadr)
    ranges = np.array([model.joint(n).range for n in layout.joint_names])
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, layout.initial_key)
    data.qpos[2] += lift_m
    mujoco.mj_forward(model, data)
    most = np.zeros(len(adr))
    for step in range(round(seconds / model.opt.timestep)):
        data.ctrl[:] = controls(step * model.opt.timestep)
        mujoco.mj_step(model, data)
        most = np.maximum(most, guards.beyond_range(data.qpos[adr], ranges))
    index = int(np.argmax(most))
    return math.degrees(float(most[index])), layout.joint_names[index]


def _short_of_the_end(compiled: mjcf.CompiledFrog, joint: str, torque_nm: float) -> float:
    """How far short of its upper end (degrees; negative: past it) `joint`
    comes to rest when pushed towards it by `torque_nm`, the frog held in
    the air without gravity (the torso fixed by a weld of its free joint)."""
    model = copy.copy(compiled.model)
    model.opt.gravity[:] = 0.0
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, compiled.layout.initial_key)
    index = model.joint(joint).id
    dof, adr = model.jnt_dofadr[index], model.jnt_qposadr[index]
    for _ in range(round(2.0 / model.opt.timestep)):
        data.qvel[:6] = 0.0  # the torso held still
        data.qfrc_applied[dof] = torque_nm
        mujoco.mj_step(model, data)
    return math.degrees(float(model.jnt_range[index][1] - data.qpos[adr]))


def _drive_row(name: str, limits: JointLimits) -> str:
    spec = with_limits(preset("paper"), limits)
    muscle, skeleton = mjcf.build_model(spec, "muscle"), mjcf.build_model(spec, "skeleton")
    names = muscle.layout.actuator_names
    ext = np.array([("extensor" in n or "plantaris" in n) for n in names], float)
    nu = skeleton.model.nu
    cells = [
        _drive_excess(muscle, lambda t: ext * (t < 0.2), 0.0),
        _drive_excess(muscle, lambda t: 1.0 - ext, 0.3),
        _drive_excess(muscle, lambda t: np.ones(len(names)), 0.0),
        _drive_excess(muscle, lambda t: ext if int(t / 0.25) % 2 == 0 else 1.0 - ext, 0.0),
        _drive_excess(skeleton, lambda t: np.full(nu, 1.0 if int(t / 0.25) % 2 else -1.0), 0.3),
        _drive_excess(skeleton, lambda t: np.full(nu, 1.0 if int(t / 0.25) % 2 else -1.0), 0.0),
    ]
    short = [_short_of_the_end(muscle, "knee.L", t) for t in (0.1, 1.0)]
    return (f"| {name} | " + " | ".join(f"{d:.2f} ({j})" for d, j in cells)
            + f" | {short[0]:.2f} / {short[1]:.2f} deg |")


def drives() -> str:
    """Every candidate under the tests' hard drives (tests/core/test_joint_limits.py)
    and how far short of its end a knee pushed gently against it rests."""
    lines = ["| candidate | extensor pulse | flexors, in the air | every muscle, sitting | "
             "extensors and flexors in turn | servos end to end, in the air | on the floor | "
             "knee pushed by 0.1 / 1 N m: short of its end |", "|---|" + "---|" * 7]
    for name, limits in CANDIDATES.items():
        lines.append(_drive_row(name, limits))
    return "\n".join(lines)


def report(paths: list[str]) -> str:
    lines = []
    for path in paths:
        document = json.loads(Path(path).read_text(encoding="utf-8"))
        lines.append(f"{document['mode']}: commit {document['commit']}, {document['command']}, "
                     f"{document['machine']}")
        lines.append("| candidate | shipped replays: worst excess deg (joint) | evolved: worst "
                     "excess deg, every step (every frame) | best fitness | rest mm / deg | "
                     "pulse or servo reach | penetration mm (reference) | energy made J | "
                     "bounds |")
        lines.append("|---|---|---|---|---|---|---|---|---|")
        for name, row in document["rows"].items():
            replays = ", ".join(f"{n} {r['step_deg']:.2f} ({r['joint']})"
                                for n, r in row["replays"].items())
            guard = (f"flight {row['flight_pct']:+.1f} %, rise {row['head_rise_pct']:+.1f} %"
                     if "flight_pct" in row else f"reach {row['servo_reach_deg']:.2f} deg")
            lines.append(
                f"| {name} | {replays} | {row['evolved_worst_step_deg']:.2f} "
                f"({row['evolved_worst_frame_deg']:.2f}) | {row['best_fitness']:.1f} | "
                f"{row['rest_torso_mm']:.2f} / {row['rest_angle_deg']:.2f} | {guard} | "
                f"{row['penetration_mm']:.2f} ({row['reference_penetration_mm']:.2f}) | "
                f"{row['energy_made_j']:.4f} | {row['bounds']} |"
            )
        lines.append("")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--mode", choices=MODES)
    parser.add_argument("--generations", type=int, default=15)
    parser.add_argument("--per-run", type=int, default=6,
                        help="distinct networks of the last generation measured besides the best")
    parser.add_argument("--candidate", action="append", default=[],
                        help="only this candidate (repeatable; default all)")
    parser.add_argument("--out", help="the JSON file to write")
    parser.add_argument("--report", nargs="+", metavar="JSON", help="print the table")
    parser.add_argument("--drives", action="store_true",
                        help="every candidate under the tests' hard drives (seconds)")
    args = parser.parse_args(argv)
    if args.drives:
        print(drives())
        return 0
    if args.report:
        print(report(args.report))
        return 0
    if args.mode is None or args.out is None:
        parser.error("give --mode and --out (or --report FILES)")
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                            text=True, check=False).stdout.strip()
    rows = study(args.mode, args.generations, args.per_run, args.candidate)
    command = (f"python -m lab.joint_limit_study --mode {args.mode} --generations "
               f"{args.generations} --per-run {args.per_run}"
               + "".join(f" --candidate {shlex.quote(name)}" for name in args.candidate))
    files.make_parent_folder(args.out)
    files.write_json(args.out, {
        "mode": args.mode, "commit": commit, "command": command,
        "machine": f"{platform.machine()}, 2 cores, shared", "rows": rows,
    })
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
