"""Every problem with a model, found in one pass, each naming what to change.

    problems = validate(spec)           # [] when the model is fine
    for p in problems: print(p)         # "muscle 'hip.L': K is -1; make it >= 0"
    check(spec)                         # raises ModelError(the errors) if any

A problem is an error (the model cannot be exported or simulated as meant)
or a warning (it can, but probably not as the modeller meant: a hinge far
from its bodies); warnings never block export. The checks that need MuJoCo
(moment-arm sign flips, joint strength) are `analysis.validate_model`'s.

Nothing invalid reaches MuJoCo: `mjcf.build_model` calls `check` first, so a
person's mistake is reported in these words, never as a MuJoCo error. Every
number must be finite and inside a physically plausible range (RANGES; the
message gives the range): a model that validates exports and simulates
without numeric trouble of the model's own making (the property
tests/core/test_model.py states over extreme floats). Names must stay unique
after the MJCF writer prefixes them (`mjcf_names`).
"""

from __future__ import annotations

import math
import re
from collections import Counter
from dataclasses import dataclass

from .messages import listed, problem_lines, shortened
from .mjcf_names import name_clashes
from .schema import bounds, settings_of
from .spec import (
    CONTROL_MODES,
    SERVO_LIMITS,
    SIDES,
    Body,
    Environment,
    FrogSpec,
    HingeJoint,
    VirtualMuscle,
    mirror_name,
    side_of_name,
)

# What XML 1.0 can hold (no control characters but tab and newlines are ours to keep out too).
_XML_TEXT = re.compile("[^\x00-\x1f\x7f\ud800-\udfff\ufffe\uffff]*")
# Shorter than this, two consecutive muscle points count as the same point.
MIN_SEGMENT_M = 1e-6

# Physically plausible (low, high) of every number, in the field's unit: wide
# enough for any creature from an insect to a horse, narrow enough that MuJoCo
# neither loses precision nor overflows. One place for these facts.
RANGES = {
    "coordinate_m": (-1e3, 1e3),
    "semi_axis_m": (1e-3, 10.0),
    "direction_norm": (1e-6, 1e6),
    "angle_rad": (-2 * math.pi, 2 * math.pi),
    "natural_length_m": (1e-4, 100.0),
    "wrap_radius_m": (1e-4, 10.0),
    "physics_step_s": (1e-6, 0.1),
    # The settings' ranges are their fields' (model/schema.py).
    "mass_kg": bounds(Body, "mass_kg"),
    "density_kg_m3": bounds(Body, "density_kg_m3"),
    "servo_max_torque_nm": bounds(HingeJoint, "servo_max_torque_nm"),
    "joint_stiffness_nm_per_rad": bounds(HingeJoint, "stiffness_nm_per_rad"),
    "joint_damping_nms_per_rad": bounds(HingeJoint, "damping_nms_per_rad"),
    **{name: (info.low, info.high) for cls in (VirtualMuscle, Environment)
       for name, info in settings_of(cls).items() if info.low is not None},
}


SEVERITIES = ("error", "warning")
# A hinge outside both its bodies, farther from each one's surface than this
# many of its thicknesses (twice its smallest semi-axis), was probably placed
# by mistake (the 3D cursor left elsewhere): a warning. Every shipped hinge
# lies in or on one of its bodies.
FAR_HINGE_THICKNESSES = 0.5


@dataclass(frozen=True)
class Problem:
    """One thing to fix: `kind` and `element` name the object ('muscle',
    'hip.L'), `message` says what is wrong and what to change; `severity`
    is 'error' (blocks export) or 'warning' (does not)."""

    kind: str
    element: str
    message: str
    severity: str = "error"

    def __str__(self) -> str:
        prefix = "warning: " if self.severity == "warning" else ""
        if self.element:
            return f"{prefix}{self.kind} {self.element!r}: {self.message}"
        return f"{prefix}{self.kind}: {self.message}"


def errors(problems: list[Problem]) -> list[Problem]:
    """The problems that block export (not the warnings)."""
    return [p for p in problems if p.severity != "warning"]


class ModelError(ValueError):
    """The model has problems; `problems` lists every one."""

    def __init__(self, problems: list[Problem]):
        self.problems = list(problems)
        super().__init__(
            f"the model has {len(self.problems)} problem(s):\n{problem_lines(self.problems)}"
        )


def check(spec: FrogSpec) -> None:
    """Raise ModelError listing the model's errors, if it has any."""
    found = errors(validate(spec))
    if found:
        raise ModelError(found)


def validate(spec: FrogSpec) -> list[Problem]:
    problems: list[Problem] = []

    def report(kind: str, element: str, message: str) -> None:
        problems.append(Problem(kind, element, message))

    _check_names(spec, report)
    _check_numbers(spec, report)
    body_names = {b.name for b in spec.bodies}
    _check_bodies(spec, report)
    _check_joints(spec, body_names, report)
    _check_tree(spec, body_names, report)
    _check_muscles(spec, body_names, report)
    _check_world(spec, body_names, report)
    if spec.symmetric:
        _check_symmetry(spec, report)
    _check_hinge_placement(spec, problems)
    _check_senses(spec, problems)
    _check_strength(spec, problems)
    return problems


# A muscle's largest force (U, or its maximum pull) against the creature's
# weight: animal muscles reach roughly tens of body weights at most (the
# paper frog's strongest: 8.4), so beyond 100 a warning; beyond 1000 an error:
# one muscle of the paper frog that strong made every probe simulation
# diverge (docs/model.md, "Plausible strength").
MAX_MUSCLE_BODY_WEIGHTS = 100.0
UNSTABLE_MUSCLE_BODY_WEIGHTS = 1000.0
# The creature's weight, the scale of its muscles' strength, is its mass on
# Earth whatever gravity the model simulates (muscle strength grows with mass).
STANDARD_GRAVITY_M_S2 = 9.80665


def _body_mass_kg(body) -> float:
    """The body's mass (kg), given or density x volume; NaN where not a number."""
    if body.mass_kg is not None:
        return float(body.mass_kg)
    return float(body.density_kg_m3) * 4.0 / 3.0 * math.pi * math.prod(body.semi_axes_m)


def creature_weight_n(spec: FrogSpec) -> float:
    """The creature's weight on Earth (N): its bodies' masses times standard
    gravity; NaN or 0 where a mass is no positive number (reported elsewhere)."""
    try:
        return math.fsum(_body_mass_kg(b) for b in spec.bodies) * STANDARD_GRAVITY_M_S2
    except (TypeError, OverflowError):
        return math.nan


def _finite(values) -> bool:
    return all(isinstance(v, int | float) and math.isfinite(v) for v in values)


def _number(value) -> str:
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 64:
        return f"an integer of {len(str(value)) if value.bit_length() < 10000 else 'many'} digits"
    return f"{value:.6g}" if isinstance(value, float) else repr(value)


def _outside(value, key: str) -> str | None:
    """None when the finite number `value` is in RANGES[key], else what to say."""
    low, high = RANGES[key]
    if low <= value <= high:
        return None
    return f"is {_number(value)}, outside the plausible range [{low:g}, {high:g}]"


def _check_numbers(spec, report):
    """Every number in its plausible range (RANGES), the range in the message.
    Signs and emptiness have their own, more specific messages below."""

    def check(kind, element, label, value, key, unit=""):
        problem = _outside(value, key)
        if problem is not None:
            report(kind, element, f"{label} {problem}{unit}")

    def check_point(kind, element, label, point):
        if not _finite(point) or any(_outside(c, "coordinate_m") for c in point):
            low, high = RANGES["coordinate_m"]
            report(kind, element, f"{label} {_vector(point)} m must have finite coordinates"
                   f" between {low:g} and {high:g} m")

    def check_direction(kind, element, label, vector):
        norm = _norm(vector)  # zero and non-finite ones have their own message
        low, high = RANGES["direction_norm"]
        if norm >= 1e-9 and not (low <= norm <= high):
            report(kind, element, f"{label} {_vector(vector)} has length {_number(norm)}; give"
                   f" one of length between {low:g} and {high:g} (only its direction counts)")

    for body in spec.bodies:
        name = body.name
        if _finite(body.semi_axes_m) and all(a > 0 for a in body.semi_axes_m):
            for axis in body.semi_axes_m:
                check("body", name, "a semi-axis", axis, "semi_axis_m", " m")
        check_point("body", name, "its position", body.position_m)
        check_direction("body", name, "its orientation quaternion", body.quaternion)
        if body.mass_kg is not None and _finite([body.mass_kg]) and body.mass_kg > 0:
            check("body", name, "mass", body.mass_kg, "mass_kg", " kg")
        if _finite([body.density_kg_m3]) and body.density_kg_m3 > 0:
            check("body", name, "density", body.density_kg_m3, "density_kg_m3", " kg/m^3")
            if body.mass_kg is None and _finite(body.semi_axes_m):
                volume = 4.0 / 3.0 * math.pi * math.prod(body.semi_axes_m)
                mass = body.density_kg_m3 * volume
                if volume > 0 and _outside(mass, "mass_kg"):
                    low, high = RANGES["mass_kg"]
                    report("body", name, f"its mass from density x volume is {mass:.3g} kg,"
                           f" outside [{low:g}, {high:g}] kg; change its size or density")
    for joint in spec.joints:
        name = joint.name
        check_point("joint", name, "its anchor", joint.anchor_m)
        if _finite(joint.axis):
            check_direction("joint", name, "its axis", joint.axis)
        for value in joint.range_rad:
            if _finite([value]) and _outside(value, "angle_rad"):
                low, high = RANGES["angle_rad"]
                report("joint", name, f"range limit {_number(value)} rad is beyond a full turn;"
                       f" keep the range within [{low:.4g}, {high:.4g}] rad")
        if _finite([joint.stiffness_nm_per_rad]) and joint.stiffness_nm_per_rad >= 0:
            check("joint", name, "stiffness", joint.stiffness_nm_per_rad,
                  "joint_stiffness_nm_per_rad", " N m/rad")
        if _finite([joint.damping_nms_per_rad]) and joint.damping_nms_per_rad >= 0:
            check("joint", name, "damping", joint.damping_nms_per_rad,
                  "joint_damping_nms_per_rad", " N m s/rad")
        torque = joint.servo_max_torque_nm
        if torque is not None and _finite([torque]) and torque > 0:
            check("joint", name, "servo torque", torque, "servo_max_torque_nm", " N m")
    for muscle in spec.muscles:
        name = muscle.name
        for index, point in enumerate(muscle.path):
            if _finite(point.position_m):
                check_point("muscle", name, f"point {index + 1}", point.position_m)
        for value, label, key, unit in (
            (muscle.elastic_k_per_m, "K (elastic)", "elastic_k_per_m", " 1/m"),
            (muscle.viscous_b_s_per_m, "B (viscous)", "viscous_b_s_per_m", " s/m"),
            (muscle.max_force_n, "U (maximum force)", "max_force_n", " N"),
            (muscle.tendon_stiffness_n_per_m, "tendon stiffness", "tendon_stiffness_n_per_m",
             " N/m"),
            (muscle.tendon_damping_ns_per_m, "tendon damping", "tendon_damping_ns_per_m",
             " N s/m"),
            (muscle.natural_length_m, "L (natural length)", "natural_length_m", " m"),
            (muscle.max_pull_n, "maximum pull", "max_pull_n", " N"),
        ):
            if value is not None and _finite([value]) and value > 0:
                check("muscle", name, label, value, key, unit)
        for wrap in muscle.wraps:
            if _finite([wrap.radius_m]) and wrap.radius_m > 0:
                check("muscle", name, "wrap radius", wrap.radius_m, "wrap_radius_m", " m")
            if _finite(wrap.side_point_m):
                check_point("muscle", name, "its wrap's side point", wrap.side_point_m)
    if spec.light is not None and _finite(spec.light.position_m):
        check_point("light", "", "its position", spec.light.position_m)
    for eye in spec.eyes:
        check_point("eye", eye.name, "its position", eye.position_m)
        check_direction("eye", eye.name, "its orientation quaternion", eye.quaternion)
    env = spec.environment
    if _finite([env.gravity_m_s2]) and env.gravity_m_s2 >= 0:
        check("environment", "", "gravity", env.gravity_m_s2, "gravity_m_s2", " m/s^2")
    if _finite([env.friction]) and env.friction > 0:
        check("environment", "", "friction", env.friction, "friction")
    if _finite([env.control_step_s]) and env.control_step_s > 0:
        check("environment", "", "the control step", env.control_step_s, "control_step_s", " s")
        if isinstance(env.substeps, int) and 1 <= env.substeps <= RANGES["substeps"][1]:
            step = env.control_step_s / env.substeps
            if _outside(step, "physics_step_s"):
                low, high = RANGES["physics_step_s"]
                report("environment", "", f"the physics step (control step / substeps) is"
                       f" {step:.3g} s, outside [{low:g}, {high:g}] s; change the substeps")
    if isinstance(env.episode_steps, int) and env.episode_steps >= 1:
        check("environment", "", "steps per episode", env.episode_steps, "episode_steps")
    if isinstance(env.substeps, int) and env.substeps >= 1:
        check("environment", "", "physics substeps", env.substeps, "substeps")
    if _finite([env.light_distance_m]) and env.light_distance_m > 0:
        check("environment", "", "light distance", env.light_distance_m, "light_distance_m",
              " m")


def _norm(vector) -> float:
    if not _finite(vector):
        return math.nan
    scale = max(abs(float(v)) for v in vector)
    if scale == 0.0:
        return 0.0
    return scale * math.sqrt(sum((float(v) / scale) ** 2 for v in vector))


def _vector(values) -> str:
    return "(" + ", ".join(_number(v) if isinstance(v, int | float) else repr(v)
                           for v in values) + ")"


def _check_names(spec, report):
    for kind, items in (
        ("body", spec.bodies),
        ("joint", spec.joints),
        ("muscle", spec.muscles),
        ("eye", spec.eyes),
    ):
        for index, item in enumerate(items):
            if not item.name or not item.name.strip():
                report(kind, f"#{index + 1}", "has no name; give it one")
        counts = Counter(item.name for item in items if item.name)
        for name, count in counts.items():
            if count > 1:
                report(kind, name, f"{count} {kind} elements have this name; rename all but one")
        for item in items:
            if item.name and not _XML_TEXT.fullmatch(item.name):
                report(kind, shortened(item.name, 40), "its name has control characters; rename it")
    for _name, message in name_clashes(spec):
        report("model", "", message)


def _check_bodies(spec, report):
    for body in spec.bodies:
        if not _finite(body.semi_axes_m) or any(a <= 0 for a in body.semi_axes_m):
            report(
                "body",
                body.name,
                f"semi-axes ({', '.join(f'{a:.4g}' for a in body.semi_axes_m)}) m; every"
                " semi-axis must be > 0"
                " (a zero-size or negatively scaled object?)",
            )
        if not _finite(body.position_m):
            report("body", body.name, "its position is not a finite number")
        if not _finite(body.quaternion) or _norm(body.quaternion) < 1e-9:
            report("body", body.name, "its orientation quaternion is zero or not finite")
        if body.mass_kg is not None and not (math.isfinite(body.mass_kg) and body.mass_kg > 0):
            report("body", body.name, f"mass {body.mass_kg} kg; make it > 0 or leave it unset")
        if not (math.isfinite(body.density_kg_m3) and body.density_kg_m3 > 0):
            report("body", body.name, f"density {body.density_kg_m3} kg/m^3; make it > 0")


def _check_joints(spec, body_names, report):
    for joint in spec.joints:
        for role in ("parent", "child"):
            name = getattr(joint, role)
            if name not in body_names:
                report("joint", joint.name, f"its {role} {name!r} is not a body; pick a body")
        if joint.parent == joint.child:
            report("joint", joint.name, f"its child {joint.child!r} is also its parent")
        if not _finite(joint.axis) or _norm(joint.axis) < 1e-9:
            report("joint", joint.name, f"axis {tuple(joint.axis)} has no direction")
        if not _finite(joint.anchor_m):
            report("joint", joint.name, "its anchor is not a finite number")
        low, high = joint.range_rad
        if not _finite((low, high)) or not low < high:
            report(
                "joint",
                joint.name,
                f"range [{math.degrees(low):.1f}, {math.degrees(high):.1f}] deg is empty;"
                " make the minimum smaller than the maximum",
            )
        elif not low <= joint.initial_angle_rad <= high:
            report(
                "joint",
                joint.name,
                f"initial angle {math.degrees(joint.initial_angle_rad):.1f} deg is outside its"
                f" range [{math.degrees(low):.1f}, {math.degrees(high):.1f}] deg",
            )
        for attribute, label in (
            ("stiffness_nm_per_rad", "stiffness"),
            ("damping_nms_per_rad", "damping"),
        ):
            value = getattr(joint, attribute)
            if not (math.isfinite(value) and value >= 0):
                report("joint", joint.name, f"{label} {value}; make it >= 0")
        torque = joint.servo_max_torque_nm
        if torque is not None and not (math.isfinite(torque) and torque > 0):
            report("joint", joint.name, f"servo torque {torque} N m; make it > 0 or leave it unset")


def _check_tree(spec, body_names, report):
    parents: dict[str, list[str]] = {name: [] for name in body_names}
    for joint in spec.joints:
        if joint.child in parents and joint.parent in body_names and joint.parent != joint.child:
            parents[joint.child].append(joint.parent)
    for body in spec.bodies:
        if body.welded_to is not None:
            if body.welded_to not in body_names:
                report("body", body.name, f"it is welded to {body.welded_to!r}, which is no body")
            elif body.welded_to == body.name:
                report("body", body.name, "it is welded to itself")
            else:
                parents[body.name].append(body.welded_to)
    for name, its_parents in parents.items():
        if len(its_parents) > 1:
            report(
                "body",
                name,
                f"it has {len(its_parents)} parents ({listed(sorted(its_parents))});"
                " a body hangs from one joint or weld only",
            )
    roots = sorted(name for name, its_parents in parents.items() if not its_parents)
    if not spec.bodies:
        report("model", "", "it has no bodies; add at least one (frog.make_body)")
        return
    if len(roots) > 1:
        connected = {j.parent for j in spec.joints} | {j.child for j in spec.joints}
        loners = [r for r in roots if r not in connected]
        detail = (
            f"; not joined to anything: {listed(loners)} (add a joint to it)" if loners else ""
        )
        report(
            "model",
            "",
            f"it has {len(roots)} roots ({listed(roots)}); the bodies must form one tree"
            f" with one free root (the torso){detail}",
        )
    # Cycles: walk up from every body; a body met twice is on a loop.
    for start in sorted(parents):
        seen = [start]
        current = start
        while parents[current]:
            current = parents[current][0]
            if current in seen:
                loop = seen[seen.index(current) :]
                if start == min(loop):
                    report(
                        "model",
                        "",
                        f"joints form a loop through {' -> '.join(loop[:8] + [current])}"
                        + (" (shortened)" if len(loop) > 8 else "") + ";"
                        " remove one of them",
                    )
                break
            seen.append(current)
    if spec.head_body not in body_names:
        report("model", "", f"the head body {spec.head_body!r} is not a body; pick the head")


def _check_muscles(spec, body_names, report):
    joint_names = {j.name for j in spec.joints}
    for muscle in spec.muscles:
        name = muscle.name
        if len(muscle.path) < 2:
            report(
                "muscle",
                name,
                f"it has {len(muscle.path)} point(s); a muscle needs an origin and an insertion",
            )
        for index, point in enumerate(muscle.path):
            if point.body not in body_names:
                what = "" if point.body else " (hook the point to a body)"
                report(
                    "muscle",
                    name,
                    f"point {index + 1} is on {point.body!r}, which is no body{what}",
                )
            if not _finite(point.position_m):
                report("muscle", name, f"point {index + 1}'s position is not a finite number")
        if len(muscle.path) >= 2 and len({p.body for p in muscle.path}) == 1:
            report(
                "muscle",
                name,
                f"all its points are on {muscle.path[0].body!r}; a muscle must span a joint",
            )
        for index in range(len(muscle.path) - 1):
            a = muscle.path[index].position_m
            b = muscle.path[index + 1].position_m
            if _finite(a) and _finite(b):
                if _norm([q - p for p, q in zip(a, b, strict=True)]) < MIN_SEGMENT_M:
                    report(
                        "muscle",
                        name,
                        f"points {index + 1} and {index + 2} are at the same place;"
                        " move one or remove it",
                    )
        if muscle.side not in SIDES:
            report("muscle", name, f"side {muscle.side!r}; use one of {', '.join(SIDES)}")
        for value, label, strict in (
            (muscle.elastic_k_per_m, "K (elastic, 1/m)", False),
            (muscle.viscous_b_s_per_m, "B (viscous, s/m)", False),
            (muscle.max_force_n, "U (maximum force, N)", True),
            (muscle.tendon_stiffness_n_per_m, "tendon stiffness (N/m)", False),
            (muscle.tendon_damping_ns_per_m, "tendon damping (N s/m)", False),
        ):
            if not math.isfinite(value) or value < 0 or (strict and value == 0):
                report("muscle", name, f"{label} is {value}; make it {'>' if strict else '>='} 0")
        length = muscle.natural_length_m
        if length is not None and not (math.isfinite(length) and length > 0):
            report("muscle", name, f"L (natural length) is {length} m; make it > 0 or unset")
        pull = muscle.max_pull_n
        if pull is not None and not (math.isfinite(pull) and pull > 0):
            report("muscle", name, f"maximum pull {pull} N; make it > 0 or leave it unset")
        for wrap in muscle.wraps:
            if wrap.joint not in joint_names:
                report("muscle", name, f"it wraps around joint {wrap.joint!r}, which is no joint")
                continue
            joint = spec.joint(wrap.joint)
            pairs = [{a.body, b.body} for a, b in zip(muscle.path, muscle.path[1:], strict=False)]
            if {joint.parent, joint.child} not in pairs:
                report(
                    "muscle",
                    name,
                    f"it wraps around joint {wrap.joint!r} but no two consecutive points lie on"
                    f" {joint.parent!r} and {joint.child!r}; put a point on each side of the joint",
                )
            if not _finite(wrap.side_point_m):
                report("muscle", name, "its wrap's side point is not a finite number")
            if not (math.isfinite(wrap.radius_m) and wrap.radius_m > 0):
                report("muscle", name, f"wrap radius {wrap.radius_m} m; make it > 0")
        wrapped = [wrap.joint for wrap in muscle.wraps]
        for joint_name in sorted({j for j in wrapped if wrapped.count(j) > 1}):
            # MuJoCo's tendon takes one wrap between two points
            report(
                "muscle",
                name,
                f"it has {wrapped.count(joint_name)} wraps around joint {joint_name!r}, and a"
                " muscle passes one wrap a joint; delete all but one",
            )


def _check_world(spec, body_names, report):
    if spec.light is None:
        report("model", "", "it has no light source; add one (frog.add_light)")
    elif not _finite(spec.light.position_m):
        report("light", "", "its position is not a finite number")
    sides = Counter(eye.side for eye in spec.eyes)
    if not spec.eyes:
        report("model", "", "it has no eyes; add a left and a right eye (frog.add_eyes)")
    else:
        for side in ("left", "right"):
            if sides[side] != 1:
                report(
                    "model",
                    "",
                    f"it has {sides[side]} {side} eye(s); the light sensor needs exactly one"
                    " left and one right eye",
                )
    for eye in spec.eyes:
        if eye.body not in body_names:
            report("eye", eye.name, f"it is on {eye.body!r}, which is no body")
        if eye.side not in SIDES:
            report("eye", eye.name, f"side {eye.side!r}; use left or right")
        if not _finite(eye.quaternion) or _norm(eye.quaternion) < 1e-9:
            report("eye", eye.name, "its orientation quaternion is zero or not finite")
    if spec.control_mode not in CONTROL_MODES:
        report(
            "model",
            "",
            f"control mode {spec.control_mode!r}; use one of {', '.join(CONTROL_MODES)}",
        )
    if spec.servo_limit not in SERVO_LIMITS:
        report(
            "model",
            "",
            f"servo limit {spec.servo_limit!r}; use one of {', '.join(SERVO_LIMITS)}",
        )
    env = spec.environment
    if not (math.isfinite(env.gravity_m_s2) and env.gravity_m_s2 >= 0):
        report("environment", "", f"gravity {env.gravity_m_s2} m/s^2; make it >= 0")
    if not (math.isfinite(env.friction) and env.friction > 0):
        report("environment", "", f"friction {env.friction}; make it > 0")
    if not (math.isfinite(env.control_step_s) and env.control_step_s > 0):
        report("environment", "", f"control step {env.control_step_s} s; make it > 0")
    if env.episode_steps < 1:
        report("environment", "", f"{env.episode_steps} steps per episode; make it >= 1")
    if env.substeps is not None and env.substeps < 1:
        report("environment", "", f"{env.substeps} physics substeps; make it >= 1")
    if not (math.isfinite(env.light_distance_m) and env.light_distance_m > 0):
        report("environment", "", f"light distance {env.light_distance_m} m; make it > 0")
    if env.joint_limits is not None:
        _check_joint_limits(env.joint_limits, report)


def _check_joint_limits(limits, report):
    """MuJoCo's own conditions on a limit's solref, solimp and margin."""
    solref, solimp, margin = limits.solref, limits.solimp, limits.margin_rad
    if not (_finite(solref) and all(v > 0 for v in solref)):
        report("environment", "", f"joint limit solref {list(solref)}; make both the time "
               "constant (s) and the damping ratio > 0")
    if not (_finite(solimp) and all(0 < v < 1 for v in solimp[:2]) and solimp[2] > 0
            and 0 < solimp[3] < 1 and solimp[4] >= 1):
        report("environment", "", f"joint limit solimp {list(solimp)}; make d0 and d_width "
               "in (0, 1), the width > 0, the midpoint in (0, 1) and the power >= 1")
    if not (math.isfinite(margin) and margin >= 0):
        report("environment", "", f"joint limit margin {margin} rad; make it >= 0")


def _check_symmetry(spec, report):
    for kind, items in (("joint", spec.joints), ("muscle", spec.muscles)):
        names = {item.name for item in items}
        for item in items:
            side = side_of_name(item.name)
            if side == "centre":
                continue
            partner = mirror_name(item.name)
            if partner not in names:
                report(
                    kind,
                    item.name,
                    f"it has no mirror partner {partner!r}; add it (frog.mirror) or turn"
                    " symmetric control off",
                )
            if kind == "muscle" and item.side != side:
                report(
                    "muscle",
                    item.name,
                    f"its name says {side} but its side is {item.side}; make them agree",
                )


def _rotated_into(body, vector):
    """`vector` (world) in the body's frame: rotated by its quaternion's inverse."""
    w, x, y, z = (float(c) / _norm(body.quaternion) for c in body.quaternion)
    x, y, z = -x, -y, -z
    vx, vy, vz = (float(c) for c in vector)
    tx, ty, tz = 2 * (y * vz - z * vy), 2 * (z * vx - x * vz), 2 * (x * vy - y * vx)
    return (vx + w * tx + y * tz - z * ty, vy + w * ty + z * tx - x * tz,
            vz + w * tz + x * ty - y * tx)


def surface_gap_m(point, body) -> float:
    """How far `point` (world, m) lies outside the body's ellipsoid: 0 inside
    or on it, else the distance to its nearest surface point. The nearest
    point of x^2/a^2 + ... = 1 to p is a^2 p / (a^2 + t) for the t > 0 that
    puts it on the surface (a monotone equation, solved by bisection)."""
    p = _rotated_into(body, [a - b for a, b in zip(point, body.position_m, strict=True)])
    axes = [float(a) for a in body.semi_axes_m]
    if sum((c / a) ** 2 for c, a in zip(p, axes, strict=True)) <= 1.0:
        return 0.0
    low, high = 0.0, max(axes) * _norm(p)
    for _ in range(200):
        t = 0.5 * (low + high)
        if sum((a * c / (a * a + t)) ** 2 for c, a in zip(p, axes, strict=True)) > 1.0:
            low = t
        else:
            high = t
    nearest = [a * a * c / (a * a + high) for c, a in zip(p, axes, strict=True)]
    return _norm([c - q for c, q in zip(p, nearest, strict=True)])


def _measurable(body) -> bool:
    """A body whose numbers are plausible (the others are reported already)."""
    return (_finite(body.position_m) and _finite(body.semi_axes_m) and _finite(body.quaternion)
            and all(RANGES["semi_axis_m"][0] <= a <= RANGES["semi_axis_m"][1]
                    for a in body.semi_axes_m)
            and not any(_outside(c, "coordinate_m") for c in body.position_m)
            and _norm(body.quaternion) >= 1e-9)


def _check_hinge_placement(spec, problems):
    """A warning for a hinge outside both of its bodies, farther from each
    one's surface than half that body's thickness (its smallest semi-axis)."""
    bodies = {b.name: b for b in spec.bodies}
    for joint in spec.joints:
        pair = [bodies.get(joint.parent), bodies.get(joint.child)]
        if (None in pair or not all(_measurable(b) for b in pair) or not _finite(joint.anchor_m)
                or any(_outside(c, "coordinate_m") for c in joint.anchor_m)):
            continue
        gaps = []
        for body in pair:
            gap = surface_gap_m(joint.anchor_m, body)
            thickness = 2.0 * min(body.semi_axes_m)
            if not gap > FAR_HINGE_THICKNESSES * thickness:
                break
            gaps.append(
                f"{gap * 1000:.4g} mm outside {shortened(repr(body.name), 40)}"
                f" ({thickness * 1000:.4g} mm thick)"
            )
        else:
            problems.append(
                Problem(
                    "joint",
                    joint.name,
                    f"its hinge is {' and '.join(gaps)}: farther from both its bodies than"
                    " half their thickness (the 3D cursor left elsewhere?); move it to where"
                    f" {joint.parent!r} and {joint.child!r} meet",
                    severity="warning",
                )
            )


def _check_senses(spec, problems):
    """Warnings for eyes and a light the sensor cannot use as meant: eyes on a
    body other than the head, or on two bodies (the two eyes then turn apart,
    and the light's angles in them stop describing where it is), and a light
    inside a body (the frog starts at its target)."""

    def warn(kind, element, message):
        problems.append(Problem(kind, element, message, severity="warning"))

    bodies = {b.name: b for b in spec.bodies}
    eye_bodies = sorted({e.body for e in spec.eyes if e.body in bodies})
    if len(eye_bodies) > 1:
        warn("model", "", f"the eyes are on {len(eye_bodies)} bodies ({listed(eye_bodies)});"
             f" put both on the head ({spec.head_body!r})")
    for eye in spec.eyes:
        if eye.body in bodies and spec.head_body in bodies and eye.body != spec.head_body:
            warn("eye", eye.name, f"it is on {eye.body!r}, not on the head"
                 f" ({spec.head_body!r}); fix it in the head (set its Body to the head)")
    if spec.light is None or not _finite(spec.light.position_m) or any(
            _outside(c, "coordinate_m") for c in spec.light.position_m):
        return
    for body in spec.bodies:
        if _measurable(body) and surface_gap_m(spec.light.position_m, body) == 0.0:
            warn("light", "", f"it is inside body {body.name!r}: the frog starts at its target;"
                 " move it ahead of the frog (Add Light puts it the light distance ahead)")


def _check_strength(spec, problems):
    """Forces against the creature's weight (m g, `creature_weight_n`): a
    warning for a muscle stronger than any animal's (MAX_MUSCLE_BODY_WEIGHTS),
    an error where the simulation cannot stay stable (UNSTABLE_MUSCLE_BODY_WEIGHTS,
    measured: docs/model.md, "Plausible strength")."""
    weight = creature_weight_n(spec)
    if not (math.isfinite(weight) and weight > 0):
        return
    for muscle in spec.muscles:
        for value, label in ((muscle.max_force_n, "U (maximum force)"),
                             (muscle.max_pull_n, "its maximum pull")):
            if value is None or not (_finite([value]) and value > 0):
                continue
            ratio = value / weight
            if ratio > UNSTABLE_MUSCLE_BODY_WEIGHTS:
                problems.append(Problem(
                    "muscle", muscle.name,
                    f"{label} {_number(value)} N is {ratio:.3g} times the creature's weight"
                    f" ({weight:.3g} N), outside the range the simulation stays stable in"
                    f" (at most {UNSTABLE_MUSCLE_BODY_WEIGHTS:g} times); make it at most"
                    f" {MAX_MUSCLE_BODY_WEIGHTS * weight:.3g} N"))
            elif ratio > MAX_MUSCLE_BODY_WEIGHTS:
                problems.append(Problem(
                    "muscle", muscle.name,
                    f"{label} {_number(value)} N is {ratio:.3g} times the creature's weight"
                    f" ({weight:.3g} N), outside what any animal's muscle reaches"
                    f" (at most {MAX_MUSCLE_BODY_WEIGHTS:g} times); make it at most"
                    f" {MAX_MUSCLE_BODY_WEIGHTS * weight:.3g} N", severity="warning"))
