"""The physics checks of a model that pass or fail it beyond its structure:
each muscle's moment arm keeps its sign over its joints' ranges, each joint
is not far stronger one way than the other, and each joint's stiffness is
one the physics step holds; `validate_model` is `validation.validate` and
these.

    problems = validate_model(spec)    # every problem, errors and warnings
    warnings = check_model(spec)       # ModelError on an error

The moment arms and strengths come from `analysis.analyse`; the stiffness
from the mass matrix of `mjcf.build_probe`'s model in the initial pose.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from ..model.problems import ModelError, Problem, errors
from ..model.spec import FrogSpec
from ..model.validation import validate
from .analysis import Analysis, JointCurves, Progress, SignFlip, analyse
from .mjcf import ProbeModel, build_probe
from .physics_options import substeps

# A joint whose stronger direction is more than this many times its weaker
# one gets a warning (the paper frog's knee before its longer extensor lever).
MAX_STRENGTH_RATIO = 5.0



def physics_problems(
    spec: FrogSpec, analysis: Analysis | None = None, progress: Progress | None = None
) -> list[Problem]:
    """Errors for every muscle whose moment arm flips or nears zero, warnings
    for every joint much stronger one way than the other. `spec` must pass
    `validate`."""
    probe = None
    if analysis is None:
        probe = build_probe(spec)  # one probe for both checks: it is most of their cost
        analysis = analyse(spec, progress=progress, probe=probe)
    problems = [_flip_problem(flip) for flip in analysis.flips]
    for curves in analysis.joints:
        problem = _strength_problem(curves)
        if problem is not None:
            problems.append(problem)
    return problems + stiffness_problems(spec, probe)


# A joint's passive stiffness k against what the physics step dt can hold for
# the inertia I it turns (the mass matrix's diagonal in the initial pose): the
# step's explicit spring is stable while dt^2 k / I stays below about 4.
# lab/stiffness_probe.py measured the paper frog's knee, tmt and wrist
# diverging from 4, 3 and 6, stable at 2 (docs/model.md, "Plausible
# strength"): beyond 6 an error, beyond 2 a warning.
STIFFNESS_WARNING = 2.0
STIFFNESS_UNSTABLE = 6.0


def stiffness_ratios(
    spec: FrogSpec, probe: ProbeModel | None = None
) -> dict[str, tuple[float, float]]:
    """Per joint with a stiffness: (dt^2 k / I, the k at which it reaches 1).
    `probe`: `build_probe(spec)` when the caller has it already."""
    stiff = [j for j in spec.joints if j.stiffness_nm_per_rad > 0]
    if not stiff:
        return {}
    probe = build_probe(spec) if probe is None else probe
    model = probe.model
    data = mujoco.MjData(model)
    data.qpos[:] = probe.initial_qpos
    mujoco.mj_forward(model, data)
    inertia = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, inertia)
    step = spec.environment.control_step_s / substeps(spec, spec.control_mode)
    ratios = {}
    for joint in stiff:
        index = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint.name)
        if index < 0:
            continue
        diagonal = float(inertia[model.jnt_dofadr[index], model.jnt_dofadr[index]])
        unit = diagonal / step**2
        ratios[joint.name] = (joint.stiffness_nm_per_rad / unit, unit)
    return ratios


def stiffness_problems(spec: FrogSpec, probe: ProbeModel | None = None) -> list[Problem]:
    """An error for a joint too stiff for the physics step to stay stable, a
    warning for one near it (STIFFNESS_UNSTABLE, STIFFNESS_WARNING)."""
    problems = []
    for name, (ratio, unit) in stiffness_ratios(spec, probe).items():
        if ratio <= STIFFNESS_WARNING:
            continue
        stiffness = spec.joint(name).stiffness_nm_per_rad
        unstable = ratio > STIFFNESS_UNSTABLE
        problems.append(Problem(
            "joint", name,
            f"stiffness {stiffness:.3g} N m/rad is too stiff for the physics step and the"
            f" inertia it turns (dt^2 k / I = {ratio:.3g}; "
            + ("the simulation diverges beyond" if unstable else "it nears instability beyond")
            + f" {STIFFNESS_UNSTABLE if unstable else STIFFNESS_WARNING:g}); make it at most"
            f" {STIFFNESS_WARNING * unit:.3g} N m/rad, or raise the physics substeps",
            severity="error" if unstable else "warning"))
    return problems


def _flip_problem(flip: SignFlip) -> Problem:
    where = f"{math.degrees(flip.angle_rad):.1f} deg"
    if flip.other is not None:
        where += f" (with {flip.other[0]} at {math.degrees(flip.other[1]):.1f} deg)"
    what = (
        "changes sign" if flip.changes_sign
        else f"comes within {flip.smallest_arm_m * 1000:.2f} mm of zero"
    )
    return Problem(
        "muscle",
        flip.muscle,
        f"its moment arm about joint {flip.joint!r} {what} at {where}, so there it turns the"
        " joint the other way or not at all; add a via point on the joint's parent body that"
        " keeps the muscle off the joint's axis, or a wrapping cylinder on the joint"
        " (Add Wrap Cylinder)",
    )


def _strength_problem(curves: JointCurves) -> Problem | None:
    """A warning when one direction is more than MAX_STRENGTH_RATIO times the
    other at the initial angle; a joint pulled one way only is left alone
    (its passive stiffness brings it back, as the paper frog's tmt)."""
    at = curves.initial_angle_rad
    strong_way = float(np.interp(at, curves.angles_rad, curves.flexing_torque_nm))
    weak_way = float(np.interp(at, curves.angles_rad, curves.extending_torque_nm))
    names = ("flexing", "extending") if curves.flexes_towards else ("+angle", "-angle")
    if weak_way > strong_way:
        strong_way, weak_way = weak_way, strong_way
        names = names[::-1]
    if weak_way <= 0 or strong_way <= MAX_STRENGTH_RATIO * weak_way:
        return None
    return Problem(
        "joint",
        curves.joint,
        f"its {names[0]} torque ({strong_way:.3f} N m) is {strong_way / weak_way:.1f} times its"
        f" {names[1]} torque ({weak_way:.3f} N m) at the initial angle; give the weaker"
        " muscles a longer lever (insertion farther from the joint) or more force U",
        severity="warning",
    )


def validate_model(spec: FrogSpec, progress: Progress | None = None) -> list[Problem]:
    """Every problem: `validation.validate`'s, and when it finds no error,
    the physics checks'. Warnings do not block export; errors do."""
    problems = validate(spec)
    if errors(problems):
        return problems
    return problems + physics_problems(spec, progress=progress)


def check_model(spec: FrogSpec, progress: Progress | None = None) -> list[Problem]:
    """Raise ModelError if the model has an error; else return its warnings."""
    problems = validate_model(spec, progress)
    if errors(problems):
        raise ModelError(errors(problems))
    return problems
