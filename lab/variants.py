"""The hypothesis tests of docs/results.md as models: the paper-v1 frog with
one physically motivated change each, which `lab/ablations.py` evolves:

- servo-speed: each hinge damped by the muscles' torque-speed slope
  (hypothesis 1; the moment arms are MuJoCo's);
- knee-lever: the knee extensors inserted 2 cm behind the knee
  (hypothesis 2);
- knee-lever-servo-speed: both.

    spec = variant("servo-speed", "skeleton")     # any name in VARIANTS
"""

from __future__ import annotations

import dataclasses

from frog_addon.model.presets import paper_frog_v1, with_longer_knee_lever
from frog_addon.model.spec import FrogSpec
from frog_addon.sim import mjcf


def muscle_torque_speed_slopes(spec: FrogSpec) -> dict[str, float]:
    """Per hinge, the sum over all muscles of U B r^2 (N m s/rad), r the
    moment arm in the initial pose: the muscles' torque-speed slope."""
    compiled = mjcf.build_model(spec, "muscle")
    model = compiled.model
    data = mjcf.initial_data(compiled)
    arms = mjcf.tendon_jacobian(model, data)
    return {
        joint.name: sum(
            muscle.max_force_n
            * muscle.viscous_b_s_per_m
            * float(arms[model.tendon(muscle.name).id, model.joint(joint.name).dofadr[0]]) ** 2
            for muscle in spec.muscles
        )
        for joint in spec.joints
    }


def with_muscle_damping(spec: FrogSpec) -> FrogSpec:
    """`spec` with each hinge's damping raised by the muscles' torque-speed
    slope (hypothesis 1 of docs/results.md, the servo-speed test): a servo at
    full torque then slows as the muscles would, but an idle one is braked
    too. Changes `spec` and returns it."""
    slopes = muscle_torque_speed_slopes(spec)
    spec.joints = [
        dataclasses.replace(
            joint, damping_nms_per_rad=joint.damping_nms_per_rad + slopes[joint.name]
        )
        for joint in spec.joints
    ]
    return spec


def _knee_lever(control_mode="muscle", symmetric=True):
    return with_longer_knee_lever(paper_frog_v1(control_mode, symmetric))


def _servo_speed(control_mode="muscle", symmetric=True):
    return with_muscle_damping(paper_frog_v1(control_mode, symmetric))


def _knee_lever_servo_speed(control_mode="muscle", symmetric=True):
    return with_muscle_damping(_knee_lever(control_mode, symmetric))


# name -> builder(control_mode, symmetric)
VARIANTS = {
    "servo-speed": _servo_speed,
    "knee-lever": _knee_lever,
    "knee-lever-servo-speed": _knee_lever_servo_speed,
}


def variant(name: str, control_mode: str = "muscle", symmetric: bool = True) -> FrogSpec:
    """The paper-v1 frog changed as the variant `name` (a key of VARIANTS) says."""
    if name not in VARIANTS:
        raise ValueError(f"unknown variant {name!r}; choose one of {', '.join(VARIANTS)}")
    return VARIANTS[name](control_mode, symmetric)
