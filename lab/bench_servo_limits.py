"""Which servo is as strong as the muscles: the two constructions of the servo envelope.

  .venv-bpy45/bin/python -m lab.bench_servo_limits

The skeleton frog's servo should have, in each direction, the strength
envelope of the muscles that would drive its joint: the torque they give at
full activation at each angle and speed. Both candidates are built on the
shipped frog's muscles (the 2 cm knee lever):

- damping: constant caps per direction (paper-v1's servo) and a joint damping
  of the sum of U B r^2 over all muscles crossing the joint (lab/ablations.py's
  servo-speed variant);
- envelope: `servo_limit = "muscle-envelope"`, the servo and two one-sided
  limiter actuators per joint (mjcf_writer.Writer._write_servos): per direction the muscles'
  torque-angle and torque-speed lines.

For every hinge of the left side, over a grid of angles (the middle 80 % of
its range, the other joints at their initial angles) and speeds (-30..30
rad/s), it compares:
1. full demand (ctrl at +-1, the servo saturated) against the muscles' own
   torque at full activation (muscle mode, only the muscles pulling that way
   on), as a relative RMS error (divided by the muscles' torque at rest);
2. the torque a servo adds to what it is asked for when it is not saturated
   (demand under half its limit): an idle or cruising servo should add none;
3. the cost: control steps per second of one MjData with random controls,
   both models side by side (one thread), and the ratio.
"""

from __future__ import annotations

import sys
import time

import mujoco
import numpy as np

from frog_addon.model import presets
from frog_addon.sim import mjcf
from frog_addon.sim.evaluation import ControlIO
from lab.variants import with_muscle_damping

SPEEDS = np.linspace(-20.0, 20.0, 9)
ANGLE_POINTS = 9


def models():
    envelope = presets.paper_frog("skeleton")
    damping = with_muscle_damping(presets.paper_frog("skeleton"))
    damping.servo_limit = "constant"
    muscles = presets.paper_frog("muscle")
    return {
        "damping": mjcf.build_model(damping),
        "envelope": mjcf.build_model(envelope),
    }, mjcf.build_model(muscles), {j.name: j.damping_nms_per_rad for j in envelope.joints}


def _state(compiled, joint_name, angle, speed):
    data = mjcf.initial_data(compiled)
    joint = compiled.model.joint(joint_name)
    data.qpos[joint.qposadr[0]] = angle
    data.qvel[joint.dofadr[0]] = speed
    return data, joint


def servo_torque(compiled, joint_name, angle, speed, extra_damping, target=None, direction=1):
    """The servo's torque on its joint (actuators and the damping added to
    the model's own), at full demand in `direction` or towards `target`."""
    model = compiled.model
    data, joint = _state(compiled, joint_name, angle, speed)
    acts = [i for i in range(model.nu) if model.actuator_trnid[i, 0] == joint.id]
    low, high = model.jnt_range[joint.id]
    ctrl = direction if target is None else (target - 0.5 * (low + high)) / (0.5 * (high - low))
    data.ctrl[acts] = ctrl
    mujoco.mj_forward(model, data)
    return float(data.qfrc_actuator[joint.dofadr[0]]) - extra_damping * speed


def muscles_torque(compiled, joint_name, angle, speed, direction):
    """The torque of the muscles pulling `direction`, at full activation."""
    model = compiled.model
    data, joint = _state(compiled, joint_name, angle, 0.0)
    dof = joint.dofadr[0]
    mujoco.mj_forward(model, data)
    arms = mjcf.tendon_jacobian(model, data)[:, dof]
    data.qvel[dof] = speed
    data.ctrl[:] = (-np.sign(arms) == direction).astype(float)  # a pull F: torque -F arm
    mujoco.mj_forward(model, data)
    return float(data.qfrc_actuator[dof])


def slope(values) -> float:
    return float(np.polyfit(SPEEDS, values, 1)[0])


def main() -> int:
    servos, muscles, base_damping = models()
    joints = [name for name in base_damping if name.endswith(".L")]
    print("Torque-speed slope at full demand, per direction (N m s/rad; muscles at the initial "
          "angle, servos saturated at mid-range):")
    print("hinge      | direction | muscles | damping | envelope | torque added to a cruising "
          "servo (N m, mean |.|): damping, envelope")
    added_all = {name: [] for name in servos}
    for joint_name in joints:
        model = muscles.model
        joint = model.joint(joint_name)
        low, high = model.jnt_range[joint.id]
        initial = float(mjcf.initial_data(muscles).qpos[joint.qposadr[0]])
        mid = 0.5 * (low + high)
        extra = {
            name: c.model.dof_damping[c.model.joint(joint_name).dofadr[0]]
            - base_damping[joint_name]
            for name, c in servos.items()
        }
        added = {}
        for name, compiled in servos.items():
            kp = -compiled.model.actuator_biasprm[compiled.model.actuator(joint_name).id, 1]
            kv = -compiled.model.actuator_biasprm[compiled.model.actuator(joint_name).id, 2]
            # asked for 0.05 N m along the motion, far inside every limit
            added[name] = float(np.mean([
                abs(servo_torque(compiled, joint_name, mid, speed, extra[name],
                                 target=mid + (0.05 * np.sign(speed) + kv * speed) / kp)
                    - 0.05 * np.sign(speed))
                for speed in SPEEDS if speed != 0.0
            ]))
            added_all[name].append(added[name])
        for direction in (1, -1):
            wanted = slope([muscles_torque(muscles, joint_name, initial, v, direction)
                            for v in SPEEDS])
            got = {
                name: slope([servo_torque(c, joint_name, mid, v, extra[name], direction=direction)
                             for v in SPEEDS])
                for name, c in servos.items()
            }
            tail = (f" | {added['damping']:.4f}, {added['envelope']:.4f}" if direction == 1
                    else " |")
            print(f"{joint_name:10} | {direction:+d}        | {wanted:+.4f} | "
                  f"{got['damping']:+.4f} | {got['envelope']:+.4f}{tail}")
    print("mean torque added to a cruising servo (N m): "
          + ", ".join(f"{n} {float(np.mean(v)):.4f}" for n, v in added_all.items()))

    print("Torque at full demand over the middle 80 % of each range and -20..20 rad/s against "
          "the muscles' (relative RMS error, by the muscles' torque at rest): neither "
          "construction follows the moment arms' change with angle")
    for name, compiled in servos.items():
        errors = []
        for joint_name in joints:
            joint = muscles.model.joint(joint_name)
            low, high = muscles.model.jnt_range[joint.id]
            initial = float(mjcf.initial_data(muscles).qpos[joint.qposadr[0]])
            extra = (compiled.model.dof_damping[compiled.model.joint(joint_name).dofadr[0]]
                     - base_damping[joint_name])
            for direction in (1, -1):
                rest = muscles_torque(muscles, joint_name, initial, 0.0, direction)
                if abs(rest) < 1e-6:
                    continue
                for angle in np.linspace(low + 0.1 * (high - low), high - 0.1 * (high - low),
                                         ANGLE_POINTS):
                    for speed in SPEEDS:
                        servo = servo_torque(compiled, joint_name, angle, speed, extra,
                                             direction=direction)
                        wanted = muscles_torque(muscles, joint_name, angle, speed, direction)
                        errors.append((servo - wanted) / abs(rest))
        print(f"  {name}: {float(np.sqrt(np.mean(np.square(errors)))):.3f}")

    rates = {name: [] for name in servos}
    rng = np.random.default_rng(1)
    for _ in range(5):
        for name, compiled in servos.items():
            model, data = compiled.model, mjcf.initial_data(compiled)
            io = ControlIO.of(compiled.layout, symmetric=False)  # a servo and its limiters alike
            controls = io.controls(rng.uniform(-1, 1, (200, io.n_outputs)))
            start = time.perf_counter()
            for step in range(200):
                data.ctrl[:] = controls[step]
                mujoco.mj_step(model, data, nstep=compiled.layout.substeps)
            rates[name].append(200 / (time.perf_counter() - start))
    medians = {name: float(np.median(r)) for name, r in rates.items()}
    print("control steps/s (one MjData, random controls, median of 5): "
          + ", ".join(f"{n} {v:.0f}" for n, v in medians.items())
          + f"; envelope / damping {medians['envelope'] / medians['damping']:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
