"""`make demo`: the smallest real run of the pipeline that exists so far.

    .venv-bpy45/bin/python tools/demo.py [--out out/demo]

Exports the paper's frog in both control modes with the core's command line
(``python -m frog_addon export --preset paper --mode M -o out/demo/frog_M.xml``),
then loads each MJCF file back with MuJoCo, lets the frog stand for one
episode (3.33 s, no control) from its initial keyframe and prints a summary.
Later issues grow this into author -> evolve -> bake -> render.
"""

import argparse
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MODES = ("muscle", "skeleton")
EPISODE_S = 200 / 60  # the paper: 200 control steps of 1/60 s


def export(mode, path):
    command = [sys.executable, "-m", "frog_addon", "export", "--preset", "paper",
               "--mode", mode, "-o", str(path)]
    print("$ python", " ".join(command[1:]), flush=True)
    subprocess.run(command, cwd=ROOT, check=True)


def stand_for_one_episode(path):
    import mujoco
    import numpy as np

    model = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(model)
    if model.nkey:
        mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_forward(model, data)
    free = [j for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE]
    if not free:
        raise SystemExit(f"demo: {path.name} has no free root joint")
    root_z = model.jnt_qposadr[free[0]] + 2  # a free joint's qpos: x y z, then a quaternion
    start_height = float(data.qpos[root_z])
    steps = round(EPISODE_S / model.opt.timestep)
    began = time.perf_counter()
    mujoco.mj_step(model, data, nstep=steps)
    wall_s = time.perf_counter() - began
    if not np.all(np.isfinite(data.qpos)):
        raise SystemExit(f"demo: {path.name}: the simulation diverged")
    return model, start_height, float(data.qpos[root_z]), steps, wall_s


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "out" / "demo")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)

    rows = []
    for mode in MODES:
        path = args.out / f"frog_{mode}.xml"
        export(mode, path)
        model, z0, z1, steps, wall_s = stand_for_one_episode(path)
        rows.append((mode, path, model, z0, z1, steps, wall_s))

    import mujoco

    print(f"\nSummary (MuJoCo {mujoco.__version__}, the paper's frog):")
    print(f"{'mode':9} {'bodies':>6} {'hinges':>6} {'tendons':>7} {'actuators':>9} "
          f"{'root z start->end (m)':>22} {'sim steps/s':>11}  file")
    for mode, path, model, z0, z1, steps, wall_s in rows:
        hinges = int((model.jnt_type == mujoco.mjtJoint.mjJNT_HINGE).sum())
        print(f"{mode:9} {model.nbody - 1:6d} {hinges:6d} {model.ntendon:7d} {model.nu:9d} "
              f"{z0:10.3f} -> {z1:7.3f}   {steps / wall_s:11.0f}  "
              f"{path.relative_to(ROOT) if path.is_relative_to(ROOT) else path}")
    print(f"\nEach model stood for one episode ({EPISODE_S:.2f} s) with no control.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
