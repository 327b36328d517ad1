"""The description of a musculoskeletal creature and its world, as plain data.

A `FrogSpec` holds bodies (prolate ellipsoids), hinge joints that join them into
one tree, virtual muscles that run through attachment points fixed in bodies,
the light source, the eyes and the environment. It is what the Blender scene is
read into, what the MJCF writer translates, and what a JSON file stores:

    spec = presets.paper_frog()
    text = spec_to_json(spec)
    assert spec_from_json(text) == spec
    problems = validation.validate(spec)      # every problem, not just the first

Conventions (one place for them):
- metres, kilograms, seconds, newtons and radians; degrees only in the UI;
- world frame: x forward (towards the light), y left, z up, floor at z = 0;
- every position and axis is given in world coordinates in the *reference
  pose*, the pose in which every joint angle is 0 (the pose the creature was
  modelled in); `HingeJoint.initial_angle_rad` is where an episode starts;
- quaternions are (w, x, y, z);
- left/right partners are named with Blender's suffixes (`hip.L` / `hip.R`).

Sharp edges: JSON loading checks every field's type and reports the field's
path (`muscles[3].path[0].body`); it does not check that the model makes sense,
which is `validation.validate`'s job. The decoder is `json_records`', which
reads the other settings the core saves as JSON too.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import re
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from .files import NotRegularFileError, make_parent_folder, read_text_file, write_text
from .json_records import decode, encode
from .messages import problem_lines
from .schema import setting

SCHEMA_NAME = "frog_addon.spec"
SCHEMA_VERSION = 1

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]
ControlMode = Literal["muscle", "skeleton"]
ServoLimit = Literal["constant", "muscle-envelope"]
Side = Literal["left", "right", "centre"]
CONTROL_MODES: tuple[str, ...] = typing.get_args(ControlMode)
SERVO_LIMITS: tuple[str, ...] = typing.get_args(ServoLimit)
SIDES: tuple[str, ...] = typing.get_args(Side)

IDENTITY_QUAT: Quat = (1.0, 0.0, 0.0, 0.0)
# A joint angle stays within a full turn either way.
FULL_TURN_RAD = 2 * math.pi

# The settings' choices: (identifier, label, help), the identifiers the Literals'.
CONTROL_MODE_CHOICES = (
    ("muscle", "Muscle", "The controller sets the activation of each virtual muscle"),
    ("skeleton", "Skeleton", "The controller sets each joint's target angle directly"),
)
SERVO_LIMIT_CHOICES = (
    ("constant", "Constant", "Each direction capped at the muscles' torque in the initial pose,"
     " at any angle and speed"),
    ("muscle-envelope", "Muscle Envelope", "Each direction limited as the muscles that pull"
     " that way are: less torque the further they have shortened and the faster they shorten"),
)


@dataclass
class Body:
    """A rigid body: one ellipsoid centred at `position_m`, its local axes
    rotated by `quaternion` (wxyz) from the world's, with semi-axes along them.

    The mass is `mass_kg` if given, else the ellipsoid's volume times
    `density_kg_m3`. A body is joined to its parent by a hinge joint, or rigidly
    when `welded_to` names the parent (a head fused to the torso, say).
    `mesh` names the display mesh in Blender; the simulation ignores it.
    """

    name: str
    semi_axes_m: Vec3
    position_m: Vec3
    quaternion: Quat = IDENTITY_QUAT
    mass_kg: float | None = setting(None, "Mass", "The body's mass", "kg", low=1e-5, high=1e4,
                                    start=0.1)
    density_kg_m3: float = setting(
        1000.0, "Density", "Density used when no mass is set; water is 1000", "kg/m^3",
        low=1.0, high=1e5)
    welded_to: str | None = None
    mesh: str | None = None


@dataclass
class HingeJoint:
    """A 1-DOF hinge between `parent` and `child` at `anchor_m` about `axis`
    (world, reference pose; the child turns by +angle about the axis).

    `range_rad` bounds the angle; the episode starts at `initial_angle_rad`.
    `stiffness_nm_per_rad` pulls the joint towards angle 0 (passive tissue),
    `damping_nms_per_rad` resists its speed. `servo_max_torque_nm` caps the
    position servo of skeleton mode; None derives it from the muscles that
    cross the joint, so both control modes get the same strength.
    """

    name: str
    parent: str
    child: str
    anchor_m: Vec3
    axis: Vec3
    range_rad: tuple[float, float] = setting(
        dataclasses.MISSING, "Range", "The joint's smallest and largest angle, from the modelled"
        " pose", "rad", low=-FULL_TURN_RAD, high=FULL_TURN_RAD, start=(-1.0, 1.0))
    initial_angle_rad: float = setting(
        0.0, "Initial Angle", "Joint angle at the start of an episode", "rad",
        low=-FULL_TURN_RAD, high=FULL_TURN_RAD)
    stiffness_nm_per_rad: float = setting(
        0.0, "Stiffness", "Passive stiffness pulling the joint back to the modelled pose",
        "N m/rad", low=0.0, high=1e4)
    damping_nms_per_rad: float = setting(
        0.0, "Damping", "Passive damping of the joint's speed", "N m s/rad", low=0.0, high=1e3)
    servo_max_torque_nm: float | None = setting(
        None, "Servo Torque", "Torque cap of the skeleton-mode servo", "N m", low=1e-6, high=1e5)


@dataclass
class AttachmentPoint:
    """A point fixed in `body`, at `position_m` (world, reference pose)."""

    body: str
    position_m: Vec3


@dataclass
class WrapCylinder:
    """A cylinder on `joint`'s axis that the muscle wraps around, on the side of
    `side_point_m` (world, reference pose), so that its moment arm about the
    joint keeps its sign. It is fixed in the joint's parent body.
    """

    joint: str
    radius_m: float = setting(dataclasses.MISSING, "Radius", "The wrapping cylinder's radius", "m",
                              low=1e-4, high=10.0, start=0.005)
    side_point_m: Vec3


@dataclass
class VirtualMuscle:
    """A contractile muscle along `path` (origin, via points..., insertion).

    Its pull, equations (1)-(3) of the paper (see `muscle.muscle_force`):
        F = U z (1 - K x - B dx/dt),  x = L - l,  z in [0, 1],
    with K = `elastic_k_per_m`, B = `viscous_b_s_per_m`, U = `max_force_n` and
    L = `natural_length_m` (None: the path's length in the initial pose). The
    pull is clamped to [0, `max_pull_n`] (None: 2 U); a muscle never pushes.
    `tendon_stiffness_n_per_m` / `tendon_damping_ns_per_m` add a passive
    tendon that resists stretching beyond L.
    """

    name: str
    side: Side
    path: list[AttachmentPoint]
    # K, B and U have no default (a muscle states them); the records still
    # give their label, help, range and what a new muscle starts with
    elastic_k_per_m: float = setting(
        dataclasses.MISSING, "K", "Elastic coefficient K of F = Uz(1 - Kx - B dx/dt)", "1/m",
        low=0.0, high=1e4, start=20.0)
    viscous_b_s_per_m: float = setting(
        dataclasses.MISSING, "B", "Viscous coefficient B of F = Uz(1 - Kx - B dx/dt)", "s/m",
        low=0.0, high=1e4, start=1.0)
    max_force_n: float = setting(
        dataclasses.MISSING, "U", "Maximum contraction force U", "N", low=1e-6, high=1e5,
        start=20.0)
    natural_length_m: float | None = setting(
        None, "L", "Natural length L of F = Uz(1 - Kx - B dx/dt)", "m", low=1e-4, high=100.0)
    max_pull_n: float | None = setting(
        None, "Maximum Pull", "Largest pull when stretched", "N", low=1e-6, high=1e6)
    tendon_stiffness_n_per_m: float = setting(
        0.0, "Tendon Stiffness", "Passive tendon resisting stretch beyond L", "N/m",
        low=0.0, high=1e7)
    tendon_damping_ns_per_m: float = setting(
        0.0, "Tendon Damping", "Passive tendon damping", "N s/m", low=0.0, high=1e5)
    wraps: list[WrapCylinder] = field(default_factory=list)


@dataclass
class LightSource:
    """The light the frog is drawn to (world position)."""

    position_m: Vec3


@dataclass
class Eye:
    """A light sensor fixed in `body` at `position_m` (world, reference pose).

    Its frame is rotated by `quaternion` from the world's: x is where the eye
    looks, y its left, z its up. It measures the light's horizontal and
    vertical angle in that frame.
    """

    name: str
    side: Side
    body: str
    position_m: Vec3
    quaternion: Quat = IDENTITY_QUAT


@dataclass(frozen=True)
class JointLimits:
    """How hard every hinge's range stops it: MuJoCo's constraint parameters
    of a joint limit (MJCF `solreflimit`, `solimplimit`, `margin`; their
    meaning is MuJoCo's, docs/model.md "Joint limits")."""

    solref: tuple[float, float]
    """(time constant s, damping ratio) of the limit's reference acceleration."""
    solimp: tuple[float, float, float, float, float]
    """(d0, d_width, width rad, midpoint, power): the impedance."""
    margin_rad: float = 0.0
    """The limit acts this far inside the range's end."""


@dataclass
class Environment:
    """The world: the paper's figures by default.

    MuJoCo has one sliding friction coefficient per contact, so `friction` is
    the paper's static coefficient 0.8: it is what limits the grip of a foot
    pushing off, which is what a jump needs (docs/model.md says more).
    The physics step is `control_step_s / substeps`; `substeps` None takes
    the control mode's own (`physics_options.DEFAULT_SUBSTEPS`, docs/model.md
    "Physics settings"). `joint_limits` None likewise takes the mode's own
    (`physics_options.DEFAULT_JOINT_LIMITS`, docs/model.md "Joint limits").
    """

    gravity_m_s2: float = setting(
        9.8, "Gravity", "Downward acceleration of gravity", "m/s^2", low=0.0, high=100.0)
    friction: float = setting(
        0.8, "Friction", "Sliding friction coefficient of every contact (MuJoCo has one; the"
        " paper's static coefficient is 0.8)", low=1e-3, high=10.0)
    control_step_s: float = setting(
        1.0 / 60.0, "Control Step", "Time between controller updates", "s", low=1e-4, high=1.0)
    episode_steps: int = setting(
        200, "Episode Steps", "Control steps per episode", low=1, high=100_000)
    substeps: int | None = setting(
        None, "Physics Substeps", "Physics steps per control step", low=1, high=1000)
    light_distance_m: float = setting(
        5.0, "Light Distance", "How far ahead of the head Add Light puts the light", "m",
        low=1e-3, high=1e3)
    place_on_ground: bool = setting(
        True, "Place on Ground", "Start each episode with the frog's lowest point on the floor")
    joint_limits: JointLimits | None = None


@dataclass
class FrogSpec:
    """The whole creature and its world. See the module docstring.

    `servo_limit` bounds skeleton mode's servos: "constant", per direction
    the muscles' torque in the initial pose at any angle and speed;
    "muscle-envelope", the muscles' torque-angle and torque-speed lines per
    direction (docs/model.md, "Servos").
    """

    name: str = setting(dataclasses.MISSING, "Name", "The model's name in exports", start="frog")
    bodies: list[Body]
    joints: list[HingeJoint]
    muscles: list[VirtualMuscle]
    light: LightSource | None
    eyes: list[Eye]
    head_body: str
    control_mode: ControlMode = setting(
        "muscle", "Control", "How the evolved controller drives the frog",
        choices=CONTROL_MODE_CHOICES, option="--mode")
    symmetric: bool = setting(
        True, "Symmetric", "One network output drives a left/right pair (the paper); off: each"
        " side on its own", option="--asymmetric")
    environment: Environment = field(default_factory=Environment)
    servo_limit: ServoLimit = setting(
        "constant", "Servo Limit", "What bounds the skeleton mode's servos",
        choices=SERVO_LIMIT_CHOICES)

    def body(self, name: str) -> Body:
        return _by_name(self.bodies, name, "body")

    def joint(self, name: str) -> HingeJoint:
        return _by_name(self.joints, name, "joint")

    def muscle(self, name: str) -> VirtualMuscle:
        return _by_name(self.muscles, name, "muscle")


def _by_name(items, name, kind):
    for item in items:
        if item.name == name:
            return item
    raise KeyError(f"no {kind} named {name!r}")


# --- left/right names ------------------------------------------------------

_SIDE_SUFFIX = re.compile(r"^(?P<stem>.*?)(?P<sep>[._\- ])(?P<side>[LRlr])$")


def side_of_name(name: str) -> Side:
    """'left' for `hip.L` (also `_L`, `-L`, ` L`, lower case), 'right' for
    `hip.R`, else 'centre'."""
    match = _SIDE_SUFFIX.match(name)
    if not match:
        return "centre"
    return "left" if match["side"] in "Ll" else "right"


def mirror_name(name: str) -> str:
    """`hip.L` <-> `hip.R` (keeping separator and case); a centre name is its
    own mirror."""
    match = _SIDE_SUFFIX.match(name)
    if not match:
        return name
    flipped = {"L": "R", "R": "L", "l": "r", "r": "l"}[match["side"]]
    return f"{match['stem']}{match['sep']}{flipped}"


# --- JSON -------------------------------------------------------------------


class SpecFormatError(ValueError):
    """A JSON model file that cannot be read: each problem names the field's
    path and what was expected."""

    def __init__(self, problems: list[str], source: str = "model JSON"):
        self.problems = list(problems)
        self.source = source
        super().__init__(
            f"{source} cannot be read ({len(self.problems)} problem(s)):\n"
            + problem_lines(self.problems)
        )


def spec_to_dict(spec: FrogSpec) -> dict:
    return {
        "schema": SCHEMA_NAME,
        "schema_version": SCHEMA_VERSION,
        "spec": encode(spec),
    }


def spec_to_json(spec: FrogSpec) -> str:
    return json.dumps(spec_to_dict(spec), indent=1, allow_nan=False)


def spec_from_json(text: str, source: str = "model JSON") -> FrogSpec:
    try:
        document = json.loads(text)
    except json.JSONDecodeError as error:
        raise SpecFormatError(
            [f"not valid JSON: {error.msg} at line {error.lineno}, column {error.colno}"],
            source,
        ) from None
    except RecursionError:
        raise SpecFormatError(["JSON nested too deeply for a model"], source) from None
    except ValueError as error:  # an integer of more digits than Python reads
        raise SpecFormatError([f"not readable JSON: {error}"], source) from None
    return spec_from_dict(document, source)


def spec_from_dict(document: object, source: str = "model JSON") -> FrogSpec:
    if not isinstance(document, dict):
        raise SpecFormatError(["the top level must be a JSON object"], source)
    schema = document.get("schema")
    if schema != SCHEMA_NAME:
        raise SpecFormatError(
            [f"'schema' is {schema!r}, expected {SCHEMA_NAME!r}: this is not a frog model file"],
            source,
        )
    version = document.get("schema_version")
    if version != SCHEMA_VERSION:
        raise SpecFormatError(
            [
                f"'schema_version' is {version!r}; this add-on reads version {SCHEMA_VERSION}"
                " (a newer add-on may have written it)"
            ],
            source,
        )
    if "spec" not in document:
        raise SpecFormatError(["missing field 'spec'"], source)
    problems: list[str] = []
    spec = decode(FrogSpec, document["spec"], "spec", problems)
    if problems:
        raise SpecFormatError(problems, source)
    return spec


def save_spec(spec: FrogSpec, path: str | os.PathLike) -> None:
    """Write the spec as JSON atomically (files.write_text), making its folder
    if needed: an existing file is replaced only once the new one is complete."""
    make_parent_folder(path)
    write_text(path, spec_to_json(spec) + "\n")


def load_spec(path: str | os.PathLike) -> FrogSpec:
    path = Path(path)
    try:
        text = read_text_file(path)
    except NotRegularFileError as error:
        raise SpecFormatError([str(error).removeprefix(f"{path}: ")], str(path)) from None
    except OSError as error:
        raise SpecFormatError([f"cannot read the file: {error.strerror}"], str(path)) from None
    except UnicodeDecodeError:
        raise SpecFormatError(["the file is not UTF-8 text"], str(path)) from None
    return spec_from_json(text, str(path))


def relabelled(spec: FrogSpec, prefix: str, offset_m: Vec3) -> FrogSpec:
    """A copy of `spec` with every element's name prefixed and everything
    moved by `offset_m`: two frogs side by side in one scene, say."""

    def moved(point):
        return tuple(float(p + o) for p, o in zip(point, offset_m, strict=True))

    def named(name):
        return f"{prefix}{name}" if name else name

    copy = dataclasses.replace
    return copy(
        spec,
        name=named(spec.name),
        bodies=[
            copy(b, name=named(b.name), position_m=moved(b.position_m),
                 welded_to=named(b.welded_to) if b.welded_to else None)
            for b in spec.bodies
        ],
        joints=[
            copy(j, name=named(j.name), parent=named(j.parent), child=named(j.child),
                 anchor_m=moved(j.anchor_m))
            for j in spec.joints
        ],
        muscles=[
            copy(m, name=named(m.name),
                 path=[AttachmentPoint(named(p.body), moved(p.position_m)) for p in m.path],
                 wraps=[copy(w, joint=named(w.joint), side_point_m=moved(w.side_point_m))
                        for w in m.wraps])
            for m in spec.muscles
        ],
        light=LightSource(moved(spec.light.position_m)) if spec.light else None,
        eyes=[copy(e, name=named(e.name), body=named(e.body), position_m=moved(e.position_m))
              for e in spec.eyes],
        head_body=named(spec.head_body),
    )
