"""What guards the frog's physics against its numerical settings: two
episodes (how it comes to rest, how far the all-extensors pulse throws it),
the converged reference they are measured against, and how far a setting may
move the frog from it (docs/model.md, "Physics settings"). The tests check
the MJCF default with them; lab/physics_study.py measures every candidate.

  resting = rest(compiled, spec)        # Rest: torso height, joint angles after 1 s
  jump = extensor_jump(compiled)        # Jump: flight time, head rise (muscle mode)
  reach = servo_reach(compiled, spec)   # worst angle error of servos driven to their ends
  excess = range_excess(compiled, genome)   # how far a network drives joints past their ranges
  reference = build_model(with_substeps(spec, REFERENCE_SUBSTEPS), mode, REFERENCE_PHYSICS)
"""

from __future__ import annotations

import copy
import dataclasses
import math
from dataclasses import dataclass

import mujoco
import numpy as np

from frog_addon.model.spec import FrogSpec
from frog_addon.sim.controller import ElmanNetworks
from frog_addon.sim.evaluation import ControlIO
from frog_addon.sim.metrics import RANGE_EXCESS_BOUND_RAD, beyond_range
from frog_addon.sim.mjcf import CompiledFrog, PhysicsSettings, initial_data

REST_S = 1.0
PULSE_S = 0.2
JUMP_S = 1.0

# The converged physics: 4 times the substeps of the old default (1/2400 s)
# and a solver run to 1e-12.
REFERENCE_SUBSTEPS = 40
REFERENCE_PHYSICS = PhysicsSettings(
    integrator="implicitfast", iterations=200, tolerance=1e-12, ls_iterations=100
)

# How far a numerical setting may move the frog from the reference.
REST_TORSO_M = 0.001
REST_ANGLE_RAD = math.radians(1.0)
FLIGHT_RELATIVE = 0.05
HEAD_RISE_RELATIVE = 0.05
# evolved controllers, per mode: every fitness within 1 %, or their ranking
# kept (Spearman's rank correlation at least 0.95)
FITNESS_RELATIVE = 0.01
SPEARMAN = 0.95
# lab/physics_audit.py over the best controllers' episodes: the median of
# their deepest floor penetrations at most this much deeper than the
# reference's (a single episode's deepest is one chaotic impact: even the
# reference's range over 12 controllers is 2-9 mm)
PENETRATION_EXCESS_M = 0.001
# servo_reach: within 8 degrees of the commanded end (as the test always had)
SERVO_REACH_RAD = math.radians(8.0)
ENERGY_MADE_J = 0.01
# range_excess: how far any joint may go past its range's end, at any
# physics step of an evolved controller's episode (docs/model.md, "Joint
# limits"; the product's own bound)
RANGE_EXCESS_RAD = RANGE_EXCESS_BOUND_RAD


def with_substeps(spec: FrogSpec, substeps: int) -> FrogSpec:
    """A copy of `spec` with `substeps` physics steps per control step."""
    return dataclasses.replace(
        spec, environment=dataclasses.replace(spec.environment, substeps=substeps)
    )


@dataclass(frozen=True)
class Rest:
    torso_height_m: float
    joint_angles_rad: np.ndarray
    deepest_penetration_m: float
    """Deepest floor contact at the end, >= 0."""
    fastest_dof: float
    """Largest |qvel| at the end (rad/s or m/s)."""


@dataclass(frozen=True)
class Jump:
    flight_s: float
    """The longest stretch of time with no floor contact at all (the jump;
    not the short hops of landing, which come and go with the step)."""
    airborne_s: float
    """All the time with no floor contact, landing hops included."""
    head_rise_m: float
    """Highest head height above its start."""
    head_forward_m: float
    """Where the head ends, forwards (x)."""


def _steps(model: mujoco.MjModel, seconds: float) -> int:
    return round(seconds / model.opt.timestep)


def rest(compiled: CompiledFrog, spec: FrogSpec) -> Rest:
    """The frog after REST_S from its initial keyframe: muscles relaxed, or in
    skeleton mode servos holding the reference pose (every angle 0)."""
    model, layout = compiled.model, compiled.layout
    data = initial_data(compiled)
    if layout.mode == "skeleton":
        # one command per joint, to each of its actuators (servo and limiters)
        commands = [
            (0.0 - 0.5 * (low + high)) / (0.5 * (high - low))
            for low, high in (joint.range_rad for joint in spec.joints)
        ]
        data.ctrl[:] = ControlIO.of(layout, symmetric=False).controls(np.asarray([commands]))[0]
    for _ in range(_steps(model, REST_S)):
        mujoco.mj_step(model, data)
    deepest = min((data.contact[i].dist for i in range(data.ncon)), default=0.0)
    return Rest(
        torso_height_m=float(data.xpos[layout.root_body_id, 2]),
        joint_angles_rad=data.qpos[list(layout.joint_qposadr)].copy(),
        deepest_penetration_m=max(0.0, -float(deepest)),
        fastest_dof=float(np.abs(data.qvel).max()),
    )


def extensor_jump(compiled: CompiledFrog) -> Jump:
    """Every extensor (and the plantaris) fully on for PULSE_S from the sitting
    pose, then relaxed, for JUMP_S in all (muscle mode)."""
    model, layout = compiled.model, compiled.layout
    data = initial_data(compiled)
    extensors = [
        i for i, name in enumerate(layout.actuator_names)
        if "extensor" in name or "plantaris" in name
    ]
    pulse_steps = _steps(model, PULSE_S)
    start = highest = float(data.xpos[layout.head_body_id, 2])
    airborne = longest = total = 0
    for step in range(_steps(model, JUMP_S)):
        data.ctrl[:] = 0.0
        if step < pulse_steps:
            data.ctrl[extensors] = 1.0
        mujoco.mj_step(model, data)
        touching = any(
            layout.floor_geom_id in (data.contact[i].geom1, data.contact[i].geom2)
            for i in range(data.ncon)
        )
        airborne = 0 if touching else airborne + 1
        total += not touching
        longest = max(longest, airborne)
        highest = max(highest, float(data.xpos[layout.head_body_id, 2]))
    return Jump(
        flight_s=longest * model.opt.timestep,
        airborne_s=total * model.opt.timestep,
        head_rise_m=highest - start,
        head_forward_m=float(data.xpos[layout.head_body_id, 0]),
    )


def servo_reach(compiled: CompiledFrog, spec: FrogSpec) -> float:
    """Skeleton mode: every servo commanded to one end of its range, then the
    other, for 1 s each from the initial pose, without gravity and off the
    floor (nothing but the servos moves the limbs); the largest distance of a
    joint from its commanded end at the end of each second (rad)."""
    model = copy.copy(compiled.model)  # gravity off in a copy, not the caller's
    model.opt.gravity[:] = 0.0
    worst = 0.0
    for command in (-1.0, 1.0):
        data = mujoco.MjData(model)
        mujoco.mj_resetDataKeyframe(model, data, compiled.layout.initial_key)
        data.qpos[2] += 0.3
        mujoco.mj_forward(model, data)
        for _ in range(_steps(model, 1.0)):
            data.ctrl[:] = command
            mujoco.mj_step(model, data)
        for joint in spec.joints:
            target = joint.range_rad[0] if command < 0 else joint.range_rad[1]
            worst = max(worst, abs(float(data.joint(joint.name).qpos[0]) - target))
    return worst


@dataclass(frozen=True)
class RangeExcess:
    every_step_rad: np.ndarray
    """(joints,) the most each hinge went past its range at any physics step."""
    every_frame_rad: np.ndarray
    """(joints,) the same at the control frames only (what a Trajectory holds)."""
    fitness: float


def network_episode(model, layout, io: ControlIO, genome: np.ndarray, data):
    """One network's episode (neuron genomes (H, L)) on `data`, as the
    evaluator runs it: each control step the network's controls, `substeps`
    mj_steps, then mj_forward for the sensors. A generator: it yields after
    every mj_step, for the caller to look at `data`."""
    network = ElmanNetworks.from_neuron_genomes(
        io.network_shape(genome.shape[0]), genome[None], io.output_kind
    )
    for _ in range(layout.episode_steps):
        inputs = io.inputs(data.sensordata[None], data.qpos[None])
        data.ctrl[:] = io.controls(network.step(inputs))[0]
        for _ in range(layout.substeps):
            mujoco.mj_step(model, data)
            yield
        mujoco.mj_forward(model, data)


def range_excess(compiled: CompiledFrog, genome: np.ndarray, symmetric: bool = True
                 ) -> RangeExcess:
    """One network's episode (neuron genomes (H, L)) on one MjData, as the
    evaluator runs it, every physics step's joint angles against the ranges
    (in `compiled.layout.joint_names` order)."""
    model, layout = compiled.model, compiled.layout
    io = ControlIO.of(layout, symmetric)
    genome = np.asarray(genome, dtype=np.float64)
    network = ElmanNetworks.from_neuron_genomes(
        io.network_shape(genome.shape[0]), genome[None], io.output_kind
    )
    adr = list(layout.joint_qposadr)
    ranges = np.array([model.joint(name).range for name in layout.joint_names])
    data = initial_data(compiled)
    every_step = every_frame = beyond_range(data.qpos[adr], ranges)
    fitness = 0.0
    for _ in range(layout.episode_steps):
        data.ctrl[:] = io.controls(network.step(io.inputs(data.sensordata[None],
                                                          data.qpos[None])))[0]
        for _ in range(layout.substeps):
            mujoco.mj_step(model, data)
            every_step = np.maximum(every_step, beyond_range(data.qpos[adr], ranges))
        mujoco.mj_forward(model, data)
        every_frame = np.maximum(every_frame, beyond_range(data.qpos[adr], ranges))
        fitness += float(io.head_distance(data.sensordata[None])[0])
    return RangeExcess(every_step, every_frame, fitness)
