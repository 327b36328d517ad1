"""Look for physics artefacts in a run's best frog: contact penetration, joint
and segment speeds, and the mechanical energy against the actuators' work.

    .venv-bpy45/bin/python -m lab.physics_audit reports/full/runs/skeleton-seed1 [...]

It replays the run's best network on one MjData with every physics substep
inspected (the Trajectory only samples control frames), and prints per run:
the deepest floor penetration per body, the fastest joint (rad/s) and body
point (m/s), the peak mechanical power, and the energy gained against the
actuators' work (positive work only). Used for the physics
settings (docs/model.md, "Physics settings"). Sharp edge: it rebuilds the MJCF from the run's
spec.json with today's mjcf.py, as resuming a run does.
"""

from __future__ import annotations

import copy
import sys
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Audit:
    """What one replayed episode did, every physics substep inspected."""

    deepest_penetration_m: np.ndarray
    """(ngeom,) deepest floor penetration per geom, >= 0."""
    fastest_joint_rad_s: np.ndarray
    """(nv,) fastest speed per degree of freedom."""
    fastest_body_m_s: np.ndarray
    """(nbody,) fastest linear speed per body."""
    positive_work_j: float
    """The actuators' positive work over the episode."""
    energy_gain_j: float
    """Mechanical energy at the end minus at the start."""
    head_x_m: float
    """Where the head ends, forwards."""


def audit_genome(compiled, genome: np.ndarray, symmetric: bool = True) -> Audit:
    """Replay one network (neuron genomes (H, L)) on one MjData, as the
    evaluator runs it, inspecting every substep."""
    import mujoco

    from frog_addon.sim.evaluation import ControlIO
    from lab.guards import network_episode

    layout = compiled.layout
    model = copy.copy(compiled.model)  # the energy flag must not leak into the caller's model
    model.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
    io = ControlIO.of(layout, symmetric)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, layout.initial_key)
    mujoco.mj_forward(model, data)
    deepest = np.zeros(model.ngeom)
    joint_speed = np.zeros(model.nv)
    body_speed = np.zeros(model.nbody)
    positive_work = 0.0
    start_energy = float(data.energy.sum())
    for _ in network_episode(model, layout, io, genome, data):
        power = data.actuator_force * data.actuator_velocity
        positive_work += float(power[power > 0].sum()) * model.opt.timestep
        for contact in data.contact[: data.ncon]:
            geom = contact.geom2 if contact.geom1 == layout.floor_geom_id else contact.geom1
            deepest[geom] = min(deepest[geom], contact.dist)
        joint_speed = np.maximum(joint_speed, np.abs(data.qvel))
        # each body origin's linear velocity, as mj_objectVelocity gives it:
        # cvel is (angular, linear) at the subtree centre of mass of the root
        offset = data.xpos - data.subtree_com[model.body_rootid]
        linear = data.cvel[:, 3:] - np.cross(offset, data.cvel[:, :3])
        body_speed = np.maximum(body_speed, np.linalg.norm(linear, axis=1))
    return Audit(
        deepest_penetration_m=-deepest,
        fastest_joint_rad_s=joint_speed,
        fastest_body_m_s=body_speed,
        positive_work_j=positive_work,
        energy_gain_j=float(data.energy.sum()) - start_energy,
        head_x_m=float(data.sensordata[layout.head_sensor_adr]),
    )


def audit(folder: str) -> str:
    import mujoco

    from frog_addon.evolve.run import EvolutionRun

    run = EvolutionRun.resume(folder, nthread=1)
    model, layout = run.compiled.model, run.compiled.layout
    result = audit_genome(run.compiled, run.best_genome, run.settings.symmetric)
    hinge = [j for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE]
    speed = result.fastest_joint_rad_s
    fastest_joint = max(hinge, key=lambda j: speed[model.jnt_dofadr[j]])
    fastest_body = int(np.argmax(result.fastest_body_m_s))
    depth = result.deepest_penetration_m
    worst_geom = int(np.argmax(depth))
    torso_geom = model.body_geomadr[layout.root_body_id]
    return (
        f"{folder}: {layout.mode}, best fitness {run.best_fitness:.2f}, head ends at x "
        f"{result.head_x_m:+.3f} m\n"
        f"  deepest floor penetration {depth[worst_geom] * 1000:.1f} mm "
        f"({model.geom(worst_geom).name}); torso {depth[torso_geom] * 1000:.1f} mm\n"
        f"  fastest joint {model.joint(fastest_joint).name} "
        f"{speed[model.jnt_dofadr[fastest_joint]]:.0f} rad/s; fastest body "
        f"{model.body(fastest_body).name} {result.fastest_body_m_s[fastest_body]:.1f} m/s\n"
        f"  actuators' positive work {result.positive_work_j:.2f} J; mechanical energy at the end "
        f"{result.energy_gain_j:+.2f} J against the start"
    )


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    for argument in sys.argv[1:]:
        print(audit(argument))
