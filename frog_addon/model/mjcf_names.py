"""The names the MJCF writer gives MuJoCo's elements, in one place: the writer
(mjcf.py) names elements with these functions, and validation checks with
`name_clashes` that no two elements of one MuJoCo namespace share a name
(an eye "0" and a muscle "eye" would both make the site "eye/0").

    eye_site("eye.L")            # "eye/eye.L"
    name_clashes(spec)           # ["site 'eye/0' is both eye '0'... and muscle 'eye'..."]

Plain strings only (no MuJoCo), so that validation can use it.
"""

from __future__ import annotations

from collections import defaultdict

FLOOR = "floor"
LIGHT_SITE = "light"
HEAD_SITE = "head"
TORSO_SITE = "torso"
ROOT_JOINT = "root"
TORSO_VELOCITY_SENSOR = "torso_velocity"
HEAD_POSITION_SENSOR = "head_position"
WORLD_BODY = "world"
# A muscle-envelope servo's two limiters (mjcf_writer.Writer._write_servos) are
# actuators named after their joint with these suffixes.
POSITIVE_LIMIT_SUFFIX = "/positive_limit"
NEGATIVE_LIMIT_SUFFIX = "/negative_limit"


def path_site(muscle: str, index: int) -> str:
    return f"{muscle}/{index}"


def wrap_geom(muscle: str, index: int) -> str:
    return f"{muscle}/wrap{index}"


def wrap_side_site(muscle: str, index: int) -> str:
    return f"{wrap_geom(muscle, index)}/side"


def eye_site(eye: str) -> str:
    return f"eye/{eye}"


def eye_sensor(eye: str) -> str:
    return f"light_in/{eye}"


def angle_sensor(joint: str) -> str:
    return f"angle/{joint}"


def mjcf_names(spec) -> dict[str, list[tuple[str, str]]]:
    """Per MuJoCo namespace, every (name, what it is) the writer makes for
    `spec` (in either control mode; the actuators, which differ by mode, as
    one namespace per mode)."""
    names: dict[str, list[tuple[str, str]]] = defaultdict(list)
    names["body"].append((WORLD_BODY, "MuJoCo's world body"))
    names["geom"].append((FLOOR, "the floor"))
    names["joint"].append((ROOT_JOINT, "the free joint of the root body"))
    for site, what in ((LIGHT_SITE, "the light"), (HEAD_SITE, "the head's site"),
                       (TORSO_SITE, "the torso's site")):
        names["site"].append((site, what))
    for sensor, what in ((TORSO_VELOCITY_SENSOR, "the torso velocity sensor"),
                         (HEAD_POSITION_SENSOR, "the head position sensor")):
        names["sensor"].append((sensor, what))
    for body in spec.bodies:
        names["body"].append((body.name, f"body {body.name!r}"))
        names["geom"].append((body.name, f"body {body.name!r}'s ellipsoid"))
    for joint in spec.joints:
        names["joint"].append((joint.name, f"joint {joint.name!r}"))
        names["sensor"].append((angle_sensor(joint.name), f"joint {joint.name!r}'s angle sensor"))
    for muscle in spec.muscles:
        what = f"muscle {muscle.name!r}"
        names["tendon"].append((muscle.name, what))
        for index in range(len(muscle.path)):
            names["site"].append((path_site(muscle.name, index), f"{what}'s point {index + 1}"))
        for index in range(len(muscle.wraps)):
            names["geom"].append((wrap_geom(muscle.name, index), f"{what}'s wrap {index + 1}"))
            names["site"].append(
                (wrap_side_site(muscle.name, index), f"{what}'s wrap {index + 1} side point")
            )
    for eye in spec.eyes:
        names["site"].append((eye_site(eye.name), f"eye {eye.name!r}"))
        names["sensor"].append((eye_sensor(eye.name), f"eye {eye.name!r}'s light sensor"))
    for muscle in spec.muscles:
        names["actuator (muscle mode)"].append((muscle.name, f"muscle {muscle.name!r}"))
    for joint in spec.joints:
        servos = names["actuator (skeleton mode)"]
        servos.append((joint.name, f"joint {joint.name!r}'s servo"))
        if spec.servo_limit == "muscle-envelope":
            servos.append((joint.name + POSITIVE_LIMIT_SUFFIX,
                           f"joint {joint.name!r}'s positive limiter"))
            servos.append((joint.name + NEGATIVE_LIMIT_SUFFIX,
                           f"joint {joint.name!r}'s negative limiter"))
    return names


def name_clashes(spec) -> list[tuple[str, str]]:
    """(name, message) for every MJCF name that two different elements would
    share (a joint 'a/positive_limit' and joint 'a''s limiter, an eye '0' and
    muscle 'eye''s first point); two elements of one kind with one name make
    the same entry twice, which is validation's own check."""
    clashes = []
    for namespace, entries in mjcf_names(spec).items():
        owners: dict[str, set[str]] = defaultdict(set)
        for name, what in entries:
            owners[name].add(what)
        for name, whats in owners.items():
            if len(whats) > 1:
                clashes.append(
                    (name, f"MuJoCo {namespace} {name!r} would be both "
                     + " and ".join(sorted(whats)) + "; rename one of them")
                )
    return clashes
