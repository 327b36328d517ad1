"""Every problem with a model, found in one pass, each naming what to change.

    problems = validate(spec)           # [] when the model is fine
    for p in problems: print(p)         # "muscle 'hip.L': K is -1; make it >= 0"
    check(spec)                         # raises ModelError(the errors) if any

A problem is an error (the model cannot be exported or simulated as meant)
or a warning (it can, but probably not as the modeller meant: a hinge far
from its bodies); warnings never block export. The checks that need MuJoCo
(moment-arm sign flips, joint strength) are `physics_checks.validate_model`'s.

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

from .messages import listed, shortened
from .mjcf_names import name_clashes
from .placement import check_hinge_placement, check_senses
from .plausibility import check_numbers, check_strength, finite, norm
from .problems import ModelError, Problem, errors
from .spec import (
    CONTROL_MODES,
    SERVO_LIMITS,
    SIDES,
    FrogSpec,
    mirror_name,
    side_of_name,
)

# What XML 1.0 can hold (no control characters but tab and newlines are ours to keep out too).
_XML_TEXT = re.compile("[^\x00-\x1f\x7f\ud800-\udfff\ufffe\uffff]*")
# Shorter than this, two consecutive muscle points count as the same point.
MIN_SEGMENT_M = 1e-6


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
    check_numbers(spec, report)
    body_names = {b.name for b in spec.bodies}
    _check_bodies(spec, report)
    _check_joints(spec, body_names, report)
    _check_tree(spec, body_names, report)
    _check_muscles(spec, body_names, report)
    _check_world(spec, body_names, report)
    if spec.symmetric:
        _check_symmetry(spec, report)
    check_hinge_placement(spec, problems)
    check_senses(spec, problems)
    check_strength(spec, problems)
    return problems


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
        if not finite(body.semi_axes_m) or any(a <= 0 for a in body.semi_axes_m):
            report(
                "body",
                body.name,
                f"semi-axes ({', '.join(f'{a:.4g}' for a in body.semi_axes_m)}) m; every"
                " semi-axis must be > 0"
                " (a zero-size or negatively scaled object?)",
            )
        if not finite(body.position_m):
            report("body", body.name, "its position is not a finite number")
        if not finite(body.quaternion) or norm(body.quaternion) < 1e-9:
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
        if not finite(joint.axis) or norm(joint.axis) < 1e-9:
            report("joint", joint.name, f"axis {tuple(joint.axis)} has no direction")
        if not finite(joint.anchor_m):
            report("joint", joint.name, "its anchor is not a finite number")
        low, high = joint.range_rad
        if not finite((low, high)) or not low < high:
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
            if not finite(point.position_m):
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
            if finite(a) and finite(b):
                if norm([q - p for p, q in zip(a, b, strict=True)]) < MIN_SEGMENT_M:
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
            if not finite(wrap.side_point_m):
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
    elif not finite(spec.light.position_m):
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
        if not finite(eye.quaternion) or norm(eye.quaternion) < 1e-9:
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
    if not (finite(solref) and all(v > 0 for v in solref)):
        report("environment", "", f"joint limit solref {list(solref)}; make both the time "
               "constant (s) and the damping ratio > 0")
    if not (finite(solimp) and all(0 < v < 1 for v in solimp[:2]) and solimp[2] > 0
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
