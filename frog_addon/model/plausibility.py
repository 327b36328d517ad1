"""Every number of a model in a physically plausible range (`RANGES`, the
settings' from their fields in model/schema.py), and every muscle's strength
against the creature's weight: the checks that keep MuJoCo away from numeric
trouble of the model's own making, each message giving the range."""

from __future__ import annotations

import math

from .problems import Problem
from .schema import bounds, settings_of
from .spec import Body, Environment, FrogSpec, HingeJoint, VirtualMuscle, WrapCylinder

# Physically plausible (low, high) of every number, in the field's unit: wide
# enough for any creature from an insect to a horse, narrow enough that MuJoCo
# neither loses precision nor overflows. One place for these facts.
RANGES = {
    "coordinate_m": (-1e3, 1e3),
    "semi_axis_m": (1e-3, 10.0),
    "direction_norm": (1e-6, 1e6),
    "physics_step_s": (1e-6, 0.1),
    # The settings' ranges are their fields' (model/schema.py).
    "angle_rad": bounds(HingeJoint, "range_rad"),
    "wrap_radius_m": bounds(WrapCylinder, "radius_m"),
    "mass_kg": bounds(Body, "mass_kg"),
    "density_kg_m3": bounds(Body, "density_kg_m3"),
    "servo_max_torque_nm": bounds(HingeJoint, "servo_max_torque_nm"),
    "joint_stiffness_nm_per_rad": bounds(HingeJoint, "stiffness_nm_per_rad"),
    "joint_damping_nms_per_rad": bounds(HingeJoint, "damping_nms_per_rad"),
    **{name: (info.low, info.high) for cls in (VirtualMuscle, Environment)
       for name, info in settings_of(cls).items() if info.low is not None},
}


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


def finite(values) -> bool:
    return all(isinstance(v, int | float) and math.isfinite(v) for v in values)


def number_text(value) -> str:
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 64:
        return f"an integer of {len(str(value)) if value.bit_length() < 10000 else 'many'} digits"
    return f"{value:.6g}" if isinstance(value, float) else repr(value)


def outside(value, key: str) -> str | None:
    """None when the finite number `value` is in RANGES[key], else what to say."""
    low, high = RANGES[key]
    if low <= value <= high:
        return None
    return f"is {number_text(value)}, outside the plausible range [{low:g}, {high:g}]"


def check_numbers(spec, report):
    """Every number in its plausible range (RANGES), the range in the message.
    Signs and emptiness have their own, more specific messages below."""

    def check(kind, element, label, value, key, unit=""):
        problem = outside(value, key)
        if problem is not None:
            report(kind, element, f"{label} {problem}{unit}")

    def check_point(kind, element, label, point):
        if not finite(point) or any(outside(c, "coordinate_m") for c in point):
            low, high = RANGES["coordinate_m"]
            report(kind, element, f"{label} {vector_text(point)} m must have finite coordinates"
                   f" between {low:g} and {high:g} m")

    def check_direction(kind, element, label, vector):
        length = norm(vector)  # zero and non-finite ones have their own message
        low, high = RANGES["direction_norm"]
        if length >= 1e-9 and not (low <= length <= high):
            report(kind, element, f"{label} {vector_text(vector)} has length"
                   f" {number_text(length)}; give one of length between {low:g} and {high:g}"
                   " (only its direction counts)")

    for body in spec.bodies:
        name = body.name
        if finite(body.semi_axes_m) and all(a > 0 for a in body.semi_axes_m):
            for axis in body.semi_axes_m:
                check("body", name, "a semi-axis", axis, "semi_axis_m", " m")
        check_point("body", name, "its position", body.position_m)
        check_direction("body", name, "its orientation quaternion", body.quaternion)
        if body.mass_kg is not None and finite([body.mass_kg]) and body.mass_kg > 0:
            check("body", name, "mass", body.mass_kg, "mass_kg", " kg")
        if finite([body.density_kg_m3]) and body.density_kg_m3 > 0:
            check("body", name, "density", body.density_kg_m3, "density_kg_m3", " kg/m^3")
            if body.mass_kg is None and finite(body.semi_axes_m):
                volume = 4.0 / 3.0 * math.pi * math.prod(body.semi_axes_m)
                mass = body.density_kg_m3 * volume
                if volume > 0 and outside(mass, "mass_kg"):
                    low, high = RANGES["mass_kg"]
                    report("body", name, f"its mass from density x volume is {mass:.3g} kg,"
                           f" outside [{low:g}, {high:g}] kg; change its size or density")
    for joint in spec.joints:
        name = joint.name
        check_point("joint", name, "its anchor", joint.anchor_m)
        if finite(joint.axis):
            check_direction("joint", name, "its axis", joint.axis)
        for value in joint.range_rad:
            if finite([value]) and outside(value, "angle_rad"):
                low, high = RANGES["angle_rad"]
                report("joint", name, f"range limit {number_text(value)} rad is beyond a full turn;"
                       f" keep the range within [{low:.4g}, {high:.4g}] rad")
        if finite([joint.stiffness_nm_per_rad]) and joint.stiffness_nm_per_rad >= 0:
            check("joint", name, "stiffness", joint.stiffness_nm_per_rad,
                  "joint_stiffness_nm_per_rad", " N m/rad")
        if finite([joint.damping_nms_per_rad]) and joint.damping_nms_per_rad >= 0:
            check("joint", name, "damping", joint.damping_nms_per_rad,
                  "joint_damping_nms_per_rad", " N m s/rad")
        torque = joint.servo_max_torque_nm
        if torque is not None and finite([torque]) and torque > 0:
            check("joint", name, "servo torque", torque, "servo_max_torque_nm", " N m")
    for muscle in spec.muscles:
        name = muscle.name
        for index, point in enumerate(muscle.path):
            if finite(point.position_m):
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
            if value is not None and finite([value]) and value > 0:
                check("muscle", name, label, value, key, unit)
        for wrap in muscle.wraps:
            if finite([wrap.radius_m]) and wrap.radius_m > 0:
                check("muscle", name, "wrap radius", wrap.radius_m, "wrap_radius_m", " m")
            if finite(wrap.side_point_m):
                check_point("muscle", name, "its wrap's side point", wrap.side_point_m)
    if spec.light is not None and finite(spec.light.position_m):
        check_point("light", "", "its position", spec.light.position_m)
    for eye in spec.eyes:
        check_point("eye", eye.name, "its position", eye.position_m)
        check_direction("eye", eye.name, "its orientation quaternion", eye.quaternion)
    env = spec.environment
    if finite([env.gravity_m_s2]) and env.gravity_m_s2 >= 0:
        check("environment", "", "gravity", env.gravity_m_s2, "gravity_m_s2", " m/s^2")
    if finite([env.friction]) and env.friction > 0:
        check("environment", "", "friction", env.friction, "friction")
    if finite([env.control_step_s]) and env.control_step_s > 0:
        check("environment", "", "the control step", env.control_step_s, "control_step_s", " s")
        if isinstance(env.substeps, int) and 1 <= env.substeps <= RANGES["substeps"][1]:
            step = env.control_step_s / env.substeps
            if outside(step, "physics_step_s"):
                low, high = RANGES["physics_step_s"]
                report("environment", "", f"the physics step (control step / substeps) is"
                       f" {step:.3g} s, outside [{low:g}, {high:g}] s; change the substeps")
    if isinstance(env.episode_steps, int) and env.episode_steps >= 1:
        check("environment", "", "steps per episode", env.episode_steps, "episode_steps")
    if isinstance(env.substeps, int) and env.substeps >= 1:
        check("environment", "", "physics substeps", env.substeps, "substeps")
    if finite([env.light_distance_m]) and env.light_distance_m > 0:
        check("environment", "", "light distance", env.light_distance_m, "light_distance_m",
              " m")


def norm(vector) -> float:
    if not finite(vector):
        return math.nan
    scale = max(abs(float(v)) for v in vector)
    if scale == 0.0:
        return 0.0
    return scale * math.sqrt(sum((float(v) / scale) ** 2 for v in vector))


def vector_text(values) -> str:
    return "(" + ", ".join(number_text(v) if isinstance(v, int | float) else repr(v)
                           for v in values) + ")"


def at_most_text(limit: float) -> str:
    """`limit` rounded down to 3 significant digits: a value typed back from
    the message is within the limit (rounding to nearest could exceed it)."""
    unit = 10.0 ** (math.floor(math.log10(limit)) - 2)
    return f"{math.floor(limit / unit) * unit:.3g}"


def check_strength(spec, problems):
    """Forces against the creature's weight (m g, `creature_weight_n`): a
    warning for a muscle stronger than any animal's (MAX_MUSCLE_BODY_WEIGHTS),
    an error where the simulation cannot stay stable (UNSTABLE_MUSCLE_BODY_WEIGHTS,
    measured: docs/model.md, "Plausible strength"). A force equal to a limit is
    within it (compared as forces, not as a rounded ratio)."""
    weight = creature_weight_n(spec)
    if not (math.isfinite(weight) and weight > 0):
        return
    plausible = MAX_MUSCLE_BODY_WEIGHTS * weight
    for muscle in spec.muscles:
        for value, label in ((muscle.max_force_n, "U (maximum force)"),
                             (muscle.max_pull_n, "its maximum pull")):
            if value is None or not (finite([value]) and value > 0):
                continue
            ratio = value / weight
            if value > UNSTABLE_MUSCLE_BODY_WEIGHTS * weight:
                problems.append(Problem(
                    "muscle", muscle.name,
                    f"{label} {number_text(value)} N is {ratio:.3g} times the creature's weight"
                    f" ({weight:.3g} N), outside the range the simulation stays stable in"
                    f" (at most {UNSTABLE_MUSCLE_BODY_WEIGHTS:g} times); make it at most"
                    f" {at_most_text(plausible)} N"))
            elif value > plausible:
                problems.append(Problem(
                    "muscle", muscle.name,
                    f"{label} {number_text(value)} N is {ratio:.3g} times the creature's weight"
                    f" ({weight:.3g} N), outside what any animal's muscle reaches"
                    f" (at most {MAX_MUSCLE_BODY_WEIGHTS:g} times); make it at most"
                    f" {at_most_text(plausible)} N", severity="warning"))
