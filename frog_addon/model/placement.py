"""Warnings of where things are: a hinge far from both its bodies, eyes off
the head, a light inside a body; and `surface_gap_m`, how far a point lies
outside a body's ellipsoid."""

from __future__ import annotations

from .messages import listed, shortened
from .plausibility import RANGES, finite, norm, outside
from .problems import Problem

# A hinge outside both its bodies, farther from each one's surface than this
# many of its thicknesses (twice its smallest semi-axis), was probably placed
# by mistake (the 3D cursor left elsewhere): a warning. Every shipped hinge
# lies in or on one of its bodies.
FAR_HINGE_THICKNESSES = 0.5


def _rotated_into(body, vector):
    """`vector` (world) in the body's frame: rotated by its quaternion's inverse."""
    w, x, y, z = (float(c) / norm(body.quaternion) for c in body.quaternion)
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
    low, high = 0.0, max(axes) * norm(p)
    for _ in range(200):
        t = 0.5 * (low + high)
        if sum((a * c / (a * a + t)) ** 2 for c, a in zip(p, axes, strict=True)) > 1.0:
            low = t
        else:
            high = t
    nearest = [a * a * c / (a * a + high) for c, a in zip(p, axes, strict=True)]
    return norm([c - q for c, q in zip(p, nearest, strict=True)])


def _measurable(body) -> bool:
    """A body whose numbers are plausible (the others are reported already)."""
    return (finite(body.position_m) and finite(body.semi_axes_m) and finite(body.quaternion)
            and all(RANGES["semi_axis_m"][0] <= a <= RANGES["semi_axis_m"][1]
                    for a in body.semi_axes_m)
            and not any(outside(c, "coordinate_m") for c in body.position_m)
            and norm(body.quaternion) >= 1e-9)


def check_hinge_placement(spec, problems):
    """A warning for a hinge outside both of its bodies, farther from each
    one's surface than half that body's thickness (its smallest semi-axis)."""
    bodies = {b.name: b for b in spec.bodies}
    for joint in spec.joints:
        pair = [bodies.get(joint.parent), bodies.get(joint.child)]
        if (None in pair or not all(_measurable(b) for b in pair) or not finite(joint.anchor_m)
                or any(outside(c, "coordinate_m") for c in joint.anchor_m)):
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


def check_senses(spec, problems):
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
    if spec.light is None or not finite(spec.light.position_m) or any(
            outside(c, "coordinate_m") for c in spec.light.position_m):
        return
    for body in spec.bodies:
        if _measurable(body) and surface_gap_m(spec.light.position_m, body) == 0.0:
            warn("light", "", f"it is inside body {body.name!r}: the frog starts at its target;"
                 " move it ahead of the frog (Add Light puts it the light distance ahead)")
