"""Test of hypothesis 1 in docs/results.md: does the skeleton frog beat the
muscle frog because its servos have no force-velocity limit?

A muscle's pull at full activation, U (1 - K x - B v_shortening), falls by
U B r per rad/s of joint speed on a moment arm r: a torque-speed slope of
U B r^2 per muscle. This gives each hinge of the paper frog a joint damping
of the sum of U B r^2 over the muscles crossing it (arms measured in the
initial pose), so that a servo at full torque slows like the muscles
crossing its joint, and evolves the skeleton frog with it under the paper's
Table 2 settings (the same as `compare`). The damping also acts when the
servo is idle, where a muscle at rest would not brake: if anything, the
servo frog is handicapped more than the muscles are.

    python tools/servo_speed_ablation.py --seeds 1,2,3 --out reports/servo-speed

Each run is an ordinary `evolve` run folder under --out (rerunning resumes);
the table printed at the end is also written to --out/table.md.
"""

from __future__ import annotations

import argparse
import dataclasses
import subprocess
import sys
from pathlib import Path

import mujoco

REPO_ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO_ROOT))

from frog_addon import mjcf, presets  # noqa: E402
from frog_addon.metrics import episode_metrics  # noqa: E402
from frog_addon.model import save_spec  # noqa: E402
from frog_addon.run import CHECKPOINT_FILE  # noqa: E402
from frog_addon.trajectory import load_trajectory  # noqa: E402


def muscle_torque_speed_slopes(spec) -> dict[str, float]:
    """Per hinge, the sum over muscles of U B r^2 (N m s/rad) in the initial pose."""
    compiled = mjcf.build_model(spec, "muscle")
    model = compiled.model
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, compiled.layout.initial_key)
    mujoco.mj_forward(model, data)
    arms = mjcf.tendon_jacobian(model, data)
    slopes = {}
    for joint in spec.joints:
        dof = model.joint(joint.name).dofadr[0]
        slopes[joint.name] = sum(
            muscle.max_force_n
            * muscle.viscous_b_s_per_m
            * float(arms[model.tendon(muscle.name).id, dof]) ** 2
            for muscle in spec.muscles
        )
    return slopes


def damped_frog():
    spec = presets.paper_frog(control_mode="skeleton")
    slopes = muscle_torque_speed_slopes(spec)
    spec.joints = [
        dataclasses.replace(
            joint, damping_nms_per_rad=joint.damping_nms_per_rad + slopes[joint.name]
        )
        for joint in spec.joints
    ]
    return spec, slopes


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="1,2,3", help="comma-separated seeds")
    parser.add_argument("--generations", type=int, default=100)
    parser.add_argument("--out", type=Path, required=True)
    arguments = parser.parse_args(argv)
    seeds = [int(seed) for seed in arguments.seeds.split(",")]

    spec, slopes = damped_frog()
    arguments.out.mkdir(parents=True, exist_ok=True)
    spec_path = arguments.out / "skeleton_with_muscle_damping.json"
    save_spec(spec, spec_path)
    print("joint damping added (sum of U B r^2 over the muscles crossing it, N m s/rad):")
    for name, slope in slopes.items():
        print(f"  {name:14s} {slope:.6f}")

    rows = []
    for seed in seeds:
        folder = arguments.out / f"skeleton-damped-seed{seed}"
        command = [sys.executable, "-m", "frog_addon", "evolve"]
        if (folder / CHECKPOINT_FILE).exists():
            command += ["--resume", str(folder)]
        else:
            command += ["--spec", str(spec_path), "--mode", "skeleton", "--seed", str(seed),
                        "--generations", str(arguments.generations), "--hidden", "20",
                        "--subpop-size", "10", "--trials", "10", "--stagnation", "5",
                        "--out", str(folder)]
        print("$", " ".join(command[1:]), flush=True)
        subprocess.run(command, cwd=REPO_ROOT, check=True)
        metrics = episode_metrics(load_trajectory(folder / "trajectory.json"))
        rows.append((seed, metrics))

    lines = ["| seed | cumulative distance (m) | forward (m) | jumps | max head height (m) |",
             "|---|---|---|---|---|"]
    for seed, m in rows:
        lines.append(f"| {seed} | {m.cumulative_distance_m:.3f} | {m.forward_distance_m:.3f} | "
                     f"{m.jumps} | {m.max_head_height_m:.3f} |")
    table = "\n".join(lines)
    (arguments.out / "table.md").write_text(table + "\n")
    print(table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
