"""MuJoCo's numerical settings for a frog, per control mode: the integrator and
solver (`PhysicsSettings`, the MJCF `<option>`), the physics substeps per
control step and how hard the joints' ranges stop them (`JointLimits`), each
the spec's where it sets them, else the mode's default.

    physics = PHYSICS[mode]                   # PhysicsSettings
    steps = substeps(spec, mode)              # physics steps per control step
    limits = joint_limits(spec, mode)         # JointLimits
    limit_attributes(limits)                  # a hinge's MJCF limit attributes

How the physics is integrated, not what it is: the MJCF writer (`mjcf`) puts
these into the model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model.spec import FrogSpec, JointLimits


@dataclass(frozen=True)
class PhysicsSettings:
    """MuJoCo's numerical settings (the MJCF `<option>`): how the physics is
    integrated, not what it is. The step is the spec's (`Environment`:
    control step / substeps). Names, values and defaults as in MJCF."""

    integrator: str = "Euler"
    solver: str = "Newton"
    iterations: int = 100
    tolerance: float = 1e-8
    ls_iterations: int = 50
    cone: str = "pyramidal"
    noslip_iterations: int = 0
    refsafe: bool = True
    """MuJoCo's floor under a contact's time constant: 2 physics steps (a
    shorter solref is lengthened to it)."""

    def option_attributes(self) -> dict[str, str]:
        return {
            "integrator": self.integrator,
            "solver": self.solver,
            "iterations": str(self.iterations),
            "tolerance": f"{self.tolerance:.17g}",
            "ls_iterations": str(self.ls_iterations),
            "cone": self.cone,
            "noslip_iterations": str(self.noslip_iterations),
        }


# The settings each control mode gets, chosen by lab/physics_study.py
# (docs/model.md, "Physics settings"): per mode the cheapest inside the
# bounds of lab/guards.py and the gait bound. Muscles: MuJoCo's defaults (Euler:
# the muscles' velocity term explicit, joint damping implicit) at 10 substeps,
# the closest setting to the converged reference on paper-scale evolved
# controllers; at 7 a jumping gait that the reference keeps fell from 8
# jumps to 3. Servos: implicitfast (with Euler
# their explicit damping makes a free-floating frog's limbs jitter), and 10
# substeps (at fewer, implicitfast's feet sink more than 1 mm deeper than the
# reference's).
PHYSICS = {"muscle": PhysicsSettings(), "skeleton": PhysicsSettings(integrator="implicitfast")}
# Physics substeps per control step where the spec leaves them unset: both
# modes step at 1/600 s.
DEFAULT_SUBSTEPS = {"muscle": 10, "skeleton": 10}
# MuJoCo's own joint limits (its defaults): every model up to the joint-limit
# study had them. The writer leaves them out of the MJCF, as it always did.
MUJOCO_JOINT_LIMITS = JointLimits(solref=(0.02, 1.0), solimp=(0.9, 0.95, 0.001, 0.5, 2.0))
# The limits every hinge gets where the spec leaves them unset, chosen by
# lab/joint_limit_study.py (docs/model.md, "Joint limits"): a time constant
# of two physics steps of 1/600 s (MuJoCo's floor) with damping ratio 0.5,
# which makes the limit's spring-damper deadbeat at that step (b = 1/h,
# k = 1/h^2: a violation is undone in one step); and a margin of 3 degrees,
# so that the limit starts acting before the range's end and the step's
# overshoot (entry speed times the step) is taken inside the range. With
# MuJoCo's defaults evolved gaits ran 14-21 degrees past their ranges.
LIMIT_TIME_CONSTANT_S = 2.0 / 600.0
LIMIT_MARGIN_RAD = math.radians(3.0)
_DEADBEAT_LIMITS = JointLimits(
    solref=(LIMIT_TIME_CONSTANT_S, 0.5), solimp=MUJOCO_JOINT_LIMITS.solimp,
    margin_rad=LIMIT_MARGIN_RAD,
)
DEFAULT_JOINT_LIMITS = {"muscle": _DEADBEAT_LIMITS, "skeleton": _DEADBEAT_LIMITS}


def substeps(spec: FrogSpec, mode: str) -> int:
    """Physics steps per control step: the spec's, or the mode's default."""
    given = spec.environment.substeps
    return DEFAULT_SUBSTEPS[mode] if given is None else given


def joint_limits(spec: FrogSpec, mode: str) -> JointLimits:
    """How hard the joints' ranges stop them: the spec's, or the mode's default."""
    given = spec.environment.joint_limits
    return DEFAULT_JOINT_LIMITS[mode] if given is None else given


def mjcf_numbers(values) -> str:
    """Numbers as the writer writes them: 12 significant digits, spaced."""
    return " ".join(f"{float(v):.12g}" for v in np.atleast_1d(values))


def describe_joint_limits(limits: JointLimits) -> str:
    """E.g. "solref 0.02 1, solimp 0.9 0.95 0.001 0.5 2, margin 0 deg"."""
    return (f"solref {mjcf_numbers(limits.solref)}, solimp {mjcf_numbers(limits.solimp)}, margin "
            f"{math.degrees(limits.margin_rad):.3g} deg")


def same_joint_limits(first: JointLimits, second: JointLimits) -> bool:
    """Whether the two write the same MJCF (numbers to the writer's 12 digits)."""
    return limit_attributes(first) == limit_attributes(second)


def limit_attributes(limits: JointLimits) -> dict[str, str]:
    """A hinge's limit attributes: only those that differ from MuJoCo's
    defaults, so that a model of MuJoCo's limits is the MJCF it always was
    (a run folder's model.xml of then compares equal)."""
    written = {}
    for key, value, default in (
        ("solreflimit", limits.solref, MUJOCO_JOINT_LIMITS.solref),
        ("solimplimit", limits.solimp, MUJOCO_JOINT_LIMITS.solimp),
        ("margin", limits.margin_rad, MUJOCO_JOINT_LIMITS.margin_rad),
    ):
        if mjcf_numbers(value) != mjcf_numbers(default):
            written[key] = mjcf_numbers(value)
    return written
