"""How stiff a joint may be for the physics step: the paper frog with one
joint's passive stiffness set to s times I / dt^2 (I the mass matrix's
diagonal for the joint in the initial pose, dt the physics step), the joint
bent 0.05 rad from the initial pose, 1 s of zero control. Per s: whether it
diverged (a non-finite state or a MuJoCo warning). docs/model.md, "Plausible
strength", quotes the result.

    python -m lab.stiffness_probe
"""

import dataclasses

import mujoco
import numpy as np

from frog_addon.model.presets import paper_frog
from frog_addon.sim.mjcf import build_model, initial_data
from frog_addon.sim.physics_checks import stiffness_ratios

JOINTS = ("knee.L", "tmt.L", "wrist.L")
FACTORS = (0.5, 1, 2, 3, 4, 6, 8, 16)


def diverges(spec, joint_name):
    compiled = build_model(spec)
    model, data = compiled.model, initial_data(compiled)
    index = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint_name)
    data.qpos[model.jnt_qposadr[index]] += 0.05
    for _ in range(round(1.0 / model.opt.timestep)):
        mujoco.mj_step(model, data)
        if not np.all(np.isfinite(data.qpos)) or any(w.number for w in data.warning):
            return True
    return False


def main():
    spec = paper_frog()
    units = {name: unit for name, (_, unit) in stiffness_ratios(spec).items()}
    print("joint | k at dt^2 k / I = 1 (N m/rad) | diverged at s = dt^2 k / I")
    for name in JOINTS:
        results = []
        for factor in FACTORS:
            joints = [dataclasses.replace(j, stiffness_nm_per_rad=factor * units[name])
                      if j.name == name else j for j in spec.joints]
            diverged = diverges(dataclasses.replace(spec, joints=joints), name)
            results.append(f"{factor:g}: {'yes' if diverged else 'no'}")
        print(f"{name} | {units[name]:.4g} | {', '.join(results)}")


if __name__ == "__main__":
    main()
