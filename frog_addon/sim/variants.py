"""The named presets: what `--preset NAME` and Blender's *Create Paper Frog*
build. "paper" is the frog the project ships, "paper-v1" the first model
(kept so that earlier figures can be regenerated), and "paper-v1-..." the
hypothesis tests of docs/results.md that `lab/ablations.py` evolves:

- paper-v1-servo-speed: each hinge damped by the muscles' torque-speed slope
  (hypothesis 1; the moment arms are MuJoCo's, hence this module is in sim);
- paper-v1-knee-lever: the knee extensors inserted 2 cm behind the knee
  (hypothesis 2);
- paper-v1-knee-lever-servo-speed: both.

    spec = preset("paper-v1", "skeleton")     # any name in PRESETS
"""

from __future__ import annotations

import dataclasses

from ..model.presets import paper_frog, paper_frog_v1, with_longer_knee_lever
from ..model.spec import FrogSpec


def muscle_torque_speed_slopes(spec: FrogSpec) -> dict[str, float]:
    """Per hinge, the sum over all muscles of U B r^2 (N m s/rad), r the
    moment arm in the initial pose: the muscles' torque-speed slope."""
    from . import mjcf  # here: the Blender add-on lists the presets without MuJoCo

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


def _v1_knee_lever(control_mode="muscle", symmetric=True):
    return with_longer_knee_lever(paper_frog_v1(control_mode, symmetric))


def _v1_servo_speed(control_mode="muscle", symmetric=True):
    return with_muscle_damping(paper_frog_v1(control_mode, symmetric))


def _v1_knee_lever_servo_speed(control_mode="muscle", symmetric=True):
    return with_muscle_damping(_v1_knee_lever(control_mode, symmetric))


# name -> builder(control_mode, symmetric); "paper" is the default everywhere
PRESETS = {
    "paper": paper_frog,
    "paper-v1": paper_frog_v1,
    "paper-v1-servo-speed": _v1_servo_speed,
    "paper-v1-knee-lever": _v1_knee_lever,
    "paper-v1-knee-lever-servo-speed": _v1_knee_lever_servo_speed,
}
DEFAULT_PRESET = "paper"


def preset(name: str, control_mode: str = "muscle", symmetric: bool = True) -> FrogSpec:
    """The preset `name` (a key of PRESETS) in `control_mode`."""
    if name not in PRESETS:
        raise ValueError(f"unknown preset {name!r}; choose one of {', '.join(PRESETS)}")
    return PRESETS[name](control_mode, symmetric)
