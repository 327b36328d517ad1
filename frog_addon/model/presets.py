"""The paper's frog (Fig. 1) as data: `paper_frog()`, and the named presets.

A prolate torso with the head fused to it, and on each side a fore limb
(shoulder, elbow, wrist) and a hind limb (hip, knee, ankle,
tarsometatarsal): 7 hinges and 11 virtual muscles a side, 22 muscles in all.
The frog sits in the reference pose (every joint angle 0) with its hind limbs
folded in a Z, as a frog sits before it jumps. docs/model.md gives the
proportions, masses and muscle strengths and the reasoning behind them.

    spec = paper_frog()                       # muscle mode, symmetric I/O
    spec = paper_frog(control_mode="skeleton")

`paper_frog` is the frog the project ships ("paper"): `paper_frog_v1` (the
first model, "paper-v1", kept so that earlier figures can be regenerated)
with a 2 cm knee-extensor lever and servos limited by the muscles' torque-
angle and torque-speed lines (docs/model.md, "The paper frog, version 2").
The presets by name ("paper", "paper-v1") are `sim.variants.PRESETS`.

How the muscles keep their moment arm's sign (the paper's via points): a
muscle crossing a hinge passes through a via point on the parent segment's
line, a distance `VIA_DISTANCE_M` from the joint, and inserts on the child's
line: in front of the joint for a flexor (it shortens when the joint folds),
behind it on a short lever, like a heel, for an extensor. Seen along the
hinge axis, the via point and the insertion are then separated by the
joint's inner angle (flexor) or by 180 degrees minus it (extensor); a joint's
range keeps its inner angle inside (0, 180) degrees, so that separation never
reaches 0 or 180 degrees and d(length)/d(angle) never changes sign.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from .geometry import canonical_quat, dot, norm, normalized, quat_from_axis_angle, rotate
from .mirror import mirror_body, mirror_eye, mirror_joint, mirror_muscle
from .spec import (
    AttachmentPoint,
    Body,
    Environment,
    Eye,
    FrogSpec,
    HingeJoint,
    LightSource,
    VirtualMuscle,
)

# Where the via point sits on the parent segment, from the joint (m).
VIA_DISTANCE_M = 0.02
# A flexor's insertion on the child, in front of the joint (m).
FLEXOR_INSERTION_M = 0.015
# An extensor's lever behind the joint on the child, like a heel (m).
EXTENSOR_LEVER_M = 0.010
# Muscle constants relative to the muscle's own length l0 in the initial
# pose: K = K_PER_LENGTH / l0 (a muscle shortened to 40 % of its length
# exerts no force), B = 1 / (V_MAX_LENGTHS_PER_S * l0) (no force when it
# shortens at 10 of its lengths per second, about a frog muscle's top speed).
K_PER_LENGTH = 1.0 / 0.6
V_MAX_LENGTHS_PER_S = 10.0
# Hind legs stand in these planes, fore legs in these (y, m).
HIND_LEG_Y_M = 0.05
FORE_LEG_Y_M = 0.04


@dataclass(frozen=True)
class _Segment:
    """A limb segment in the sagittal plane: from `start`, at `angle_deg`
    from +x towards +z (side view), `length_m` long."""

    name: str
    start: np.ndarray
    angle_deg: float
    length_m: float
    radius_m: float

    @property
    def direction(self) -> np.ndarray:
        a = math.radians(self.angle_deg)
        return np.array([math.cos(a), 0.0, math.sin(a)])

    @property
    def end(self) -> np.ndarray:
        return self.start + self.length_m * self.direction

    def body(self) -> Body:
        centre = self.start + 0.5 * self.length_m * self.direction
        # local x along the segment: a turn of -angle about y takes x there
        quat = quat_from_axis_angle((0.0, 1.0, 0.0), -math.radians(self.angle_deg))
        return Body(
            name=self.name,
            semi_axes_m=(0.5 * self.length_m, self.radius_m, self.radius_m),
            position_m=_vec(centre),
            quaternion=_quat(quat),
        )


def _vec(v) -> tuple[float, float, float]:
    return tuple(round(float(x), 12) for x in v)


def _quat(q) -> tuple[float, float, float, float]:
    return tuple(round(x, 12) for x in canonical_quat(q))


def _chain(prefix_start: np.ndarray, parts: list[tuple[str, float, float, float]]):
    segments, start = [], prefix_start
    for name, angle, length, radius in parts:
        segment = _Segment(name, start, angle, length, radius)
        segments.append(segment)
        start = segment.end
    return segments


def _inner_angle(towards_parent: np.ndarray, towards_child: np.ndarray) -> float:
    cosine = float(dot(normalized(towards_parent), normalized(towards_child)))
    return math.degrees(math.acos(max(-1.0, min(1.0, cosine))))


def _range_for_inner_angle(
    towards_parent, towards_child, axis, inner_min_deg, inner_max_deg
) -> tuple[float, float]:
    """The hinge range (rad) that keeps the joint's inner angle within
    [inner_min, inner_max] degrees."""
    inner0 = _inner_angle(towards_parent, towards_child)
    turned = rotate(quat_from_axis_angle(axis, 1e-4), towards_child)
    slope = (_inner_angle(towards_parent, turned) - inner0) / math.degrees(1e-4)
    bounds = sorted(
        math.radians((inner - inner0) / slope) for inner in (inner_min_deg, inner_max_deg)
    )
    return (round(bounds[0], 9), round(bounds[1], 9))


@dataclass(frozen=True)
class _JointGeometry:
    joint: HingeJoint
    towards_parent: np.ndarray  # unit, from the anchor along the parent segment
    towards_child: np.ndarray  # unit, from the anchor along the child segment


def paper_frog(control_mode: str = "muscle", symmetric: bool = True) -> FrogSpec:
    """The frog the project ships: `paper_frog_v1` with the knee extensor
    inserted 2 cm behind the knee (was 1 cm) and each servo limited by the
    muscles' torque-angle and torque-speed lines in each direction."""
    spec = with_longer_knee_lever(paper_frog_v1(control_mode, symmetric))
    spec.name = "paper_frog_v2"
    spec.servo_limit = "muscle-envelope"
    return spec


def paper_frog_v1(control_mode: str = "muscle", symmetric: bool = True) -> FrogSpec:
    """The paper's frog as first modelled, sitting, about 0.55 kg, 15 cm
    snout to vent."""
    skeleton = _sitting_skeleton()
    joints = _left_joints(skeleton)
    muscles = _left_muscles(joints)
    eye_left = _left_eye(skeleton.head_centre)
    environment = Environment()
    light = LightSource(
        _vec(
            np.array([skeleton.head_centre[0] + environment.light_distance_m, 0.0,
                      skeleton.head_centre[2]])
        )
    )
    torso = Body("torso", (0.07, 0.035, 0.035), _vec(skeleton.torso_centre))
    head = Body("head", (0.025, 0.035, 0.022), _vec(skeleton.head_centre), welded_to="torso")
    left_bodies = [s.body() for s in skeleton.hind + skeleton.fore]
    bodies = [torso, head] + left_bodies + [mirror_body(b) for b in left_bodies]
    left_joints = [g.joint for g in joints.values()]
    all_joints = left_joints + [mirror_joint(j) for j in left_joints]
    all_muscles = muscles + [mirror_muscle(m) for m in muscles]
    return FrogSpec(
        name="paper_frog",
        bodies=bodies,
        joints=all_joints,
        muscles=all_muscles,
        light=light,
        eyes=[eye_left, mirror_eye(eye_left)],
        head_body="head",
        control_mode=control_mode,
        symmetric=symmetric,
        environment=environment,
    )


@dataclass(frozen=True)
class _Skeleton:
    """Where the left side's parts sit, the floor at z = 0."""

    torso_centre: np.ndarray
    head_centre: np.ndarray
    hind: list[_Segment]  # thigh, shank, tarsus, foot
    fore: list[_Segment]  # upper arm, forearm, hand


def _sitting_skeleton() -> _Skeleton:
    """The torso (a prolate ellipsoid 14 cm long; hips at its rear, shoulders
    under its front), the head, and the left limbs' segments: hind limb parts
    about a bullfrog's (thigh and shank each about half the torso, foot longer
    than tarsus), the fore limb's elbow bent so that the hand rests on the
    floor as the foot does (the foot's underside defines the floor)."""
    torso_centre = np.array([0.0, 0.0, 0.0])
    head_centre = torso_centre + np.array([0.075, 0.0, 0.012])
    hip = torso_centre + np.array([-0.06, HIND_LEG_Y_M, -0.01])
    hind = _chain(
        hip,
        [
            ("thigh.L", -15.0, 0.070, 0.013),
            ("shank.L", 190.0, 0.070, 0.009),
            ("tarsus.L", -35.0, 0.040, 0.006),
            ("foot.L", 0.0, 0.050, 0.007),
        ],
    )
    shoulder = torso_centre + np.array([0.045, FORE_LEG_Y_M, -0.025])
    upper_arm_angle, upper_arm_length, forearm_length = -100.0, 0.035, 0.045
    hand_radius, foot_radius = 0.006, 0.007
    floor_z = hind[-1].start[2] - foot_radius
    elbow_z = shoulder[2] + upper_arm_length * math.sin(math.radians(upper_arm_angle))
    forearm_angle = math.degrees(math.asin((floor_z + hand_radius - elbow_z) / forearm_length))
    fore = _chain(
        shoulder,
        [
            ("upper_arm.L", upper_arm_angle, upper_arm_length, 0.007),
            ("forearm.L", forearm_angle, forearm_length, 0.006),
            ("hand.L", 0.0, 0.025, hand_radius),
        ],
    )
    # Shift everything so that the floor is z = 0.
    lift = np.array([0.0, 0.0, -floor_z])
    return _Skeleton(
        torso_centre=torso_centre + lift,
        head_centre=head_centre + lift,
        hind=[_lifted(s, lift) for s in hind],
        fore=[_lifted(s, lift) for s in fore],
    )


def _lifted(segment: _Segment, lift: np.ndarray) -> _Segment:
    return dataclasses.replace(segment, start=segment.start + lift)


HINGE_AXIS = np.array([0.0, 1.0, 0.0])  # every hinge of the sitting frog's sagittal plane


def _hinge(name, parent, child_segment, towards_parent, inner_range, stiffness, damping):
    """A hinge at the start of `child_segment` about HINGE_AXIS, its range
    keeping the inner angle between `towards_parent` and the child segment
    within `inner_range` (degrees)."""
    axis = HINGE_AXIS
    towards_child = child_segment.direction
    # only the part of the parent direction across the axis turns the inner angle
    towards_parent = towards_parent - dot(towards_parent, axis) * axis
    joint = HingeJoint(
        name=name,
        parent=parent,
        child=child_segment.name,
        anchor_m=_vec(child_segment.start),
        axis=_vec(axis),
        range_rad=_range_for_inner_angle(towards_parent, towards_child, axis, *inner_range),
        stiffness_nm_per_rad=stiffness,
        damping_nms_per_rad=damping,
    )
    return _JointGeometry(joint, normalized(towards_parent), towards_child)


def _left_joints(skeleton: _Skeleton) -> dict[str, _JointGeometry]:
    """The left side's 7 hinges; inner-angle limits (degrees) from a frog's
    sitting fold to near-straight."""
    thigh, shank, tarsus, foot = skeleton.hind
    upper_arm, forearm, hand = skeleton.fore
    torso_centre = skeleton.torso_centre
    joints = [
        _hinge("hip.L", "torso", thigh, torso_centre - thigh.start, (12, 175), 0.05, 0.003),
        _hinge("knee.L", "thigh.L", shank, -thigh.direction, (12, 175), 0.05, 0.003),
        _hinge("ankle.L", "shank.L", tarsus, -shank.direction, (15, 175), 0.03, 0.002),
        _hinge("tmt.L", "tarsus.L", foot, -tarsus.direction, (40, 178), 0.01, 0.001),
        _hinge("shoulder.L", "torso", upper_arm, torso_centre - upper_arm.start, (50, 170),
               0.06, 0.003),
        _hinge("elbow.L", "upper_arm.L", forearm, -upper_arm.direction, (30, 175), 0.04, 0.002),
        _hinge("wrist.L", "forearm.L", hand, -forearm.direction, (60, 178), 0.01, 0.001),
    ]
    return {geometry.joint.name: geometry for geometry in joints}


def _crossing(geometry: _JointGeometry, kind: str) -> tuple[AttachmentPoint, AttachmentPoint]:
    """The via point (on the parent) and the insertion (on the child) of a
    muscle crossing the joint as a 'flexor' or an 'extensor'."""
    anchor = np.asarray(geometry.joint.anchor_m)
    via = anchor + VIA_DISTANCE_M * geometry.towards_parent
    if kind == "flexor":
        insertion = anchor + FLEXOR_INSERTION_M * geometry.towards_child
    else:
        insertion = anchor - EXTENSOR_LEVER_M * geometry.towards_child
    return (
        AttachmentPoint(geometry.joint.parent, _vec(via)),
        AttachmentPoint(geometry.joint.child, _vec(insertion)),
    )


def _origin(geometry: _JointGeometry, distance_m: float) -> AttachmentPoint:
    """A muscle's origin on the parent segment, `distance_m` from the joint."""
    point = np.asarray(geometry.joint.anchor_m) + distance_m * geometry.towards_parent
    return AttachmentPoint(geometry.joint.parent, _vec(point))


def _left_muscle(joints, name, crossings, origin_distance_m, max_force_n) -> VirtualMuscle:
    """A left-side muscle from its origin, `origin_distance_m` up the first
    crossed joint's parent, through the via point and insertion of each joint
    it crosses (`crossings`: (joint, "flexor" or "extensor")), K and B scaled
    by its rest length."""
    path = [_origin(joints[crossings[0][0]], origin_distance_m)]
    for joint_name, kind in crossings:
        path.extend(_crossing(joints[joint_name], kind))
    elastic_k, viscous_b = muscle_coefficients(path)
    return VirtualMuscle(
        name=name,
        side="left",
        path=path,
        elastic_k_per_m=elastic_k,
        viscous_b_s_per_m=viscous_b,
        max_force_n=max_force_n,
        tendon_stiffness_n_per_m=0.0,
    )


# name, joints crossed (as flexor/extensor), origin distance (m), U (N).
# Extensors unfold the limb (the jump); the strongest are the hip, knee and
# ankle extensors, as in frogs, where they make up most of the leg.
_LEFT_MUSCLES = (
    ("hip_extensor.L", [("hip.L", "extensor")], 0.05, 45.0),
    ("hip_flexor.L", [("hip.L", "flexor")], 0.05, 12.0),
    ("knee_extensor.L", [("knee.L", "extensor")], 0.05, 45.0),
    ("knee_flexor.L", [("knee.L", "flexor")], 0.05, 12.0),
    ("ankle_extensor.L", [("ankle.L", "extensor")], 0.05, 35.0),
    ("ankle_flexor.L", [("ankle.L", "flexor")], 0.05, 10.0),
    ("tmt_extensor.L", [("tmt.L", "extensor")], 0.03, 12.0),
    ("semimembranosus.L", [("hip.L", "extensor"), ("knee.L", "flexor")], 0.05, 20.0),
    ("plantaris.L", [("knee.L", "flexor"), ("ankle.L", "extensor")], 0.05, 30.0),
    ("shoulder_extensor.L", [("shoulder.L", "extensor")], 0.04, 10.0),
    ("elbow_extensor.L", [("elbow.L", "extensor")], 0.025, 10.0),
)


def _left_muscles(joints: dict[str, _JointGeometry]) -> list[VirtualMuscle]:
    return [_left_muscle(joints, *row) for row in _LEFT_MUSCLES]


def _left_eye(head_centre: np.ndarray) -> Eye:
    """On top of the head's front, looking 30 degrees outwards."""
    return Eye(
        "eye.L",
        "left",
        "head",
        _vec(head_centre + np.array([0.012, 0.018, 0.016])),
        _quat(quat_from_axis_angle((0.0, 0.0, 1.0), math.radians(30.0))),
    )


def path_length_m(path) -> float:
    """Length of a muscle path through its attachment points (reference pose)."""
    return sum(
        float(norm(np.subtract(b.position_m, a.position_m)))
        for a, b in zip(path, path[1:], strict=False)
    )


def muscle_coefficients(path) -> tuple[float, float]:
    """The preset's K (1/m) and B (s/m) for a muscle on `path`, scaled by its
    rest length l0: K = K_PER_LENGTH / l0, B = 1 / (V_MAX_LENGTHS_PER_S l0)."""
    rest_length = path_length_m(path)
    return (
        round(K_PER_LENGTH / rest_length, 9),
        round(1.0 / (V_MAX_LENGTHS_PER_S * rest_length), 9),
    )



# --- the knee-lever change (hypothesis 2 of docs/results.md, part of v2) ----

KNEE_EXTENSORS = ("knee_extensor.L", "knee_extensor.R")
KNEE_LEVER_FACTOR = 2.0


def with_longer_knee_lever(spec: FrogSpec, factor: float = KNEE_LEVER_FACTOR) -> FrogSpec:
    """`spec` with each knee extensor's insertion `factor` times as far
    behind the knee (a bigger "kneecap"); K and B follow the new rest length
    as in the preset. Changes `spec` and returns it."""
    joints = {joint.name: joint for joint in spec.joints}
    for index, muscle in enumerate(spec.muscles):
        if muscle.name not in KNEE_EXTENSORS:
            continue
        anchor = np.asarray(joints["knee" + muscle.name[-2:]].anchor_m)
        insertion = muscle.path[-1]
        moved = anchor + factor * (np.asarray(insertion.position_m) - anchor)
        path = [*muscle.path[:-1], AttachmentPoint(insertion.body, tuple(float(v) for v in moved))]
        elastic_k, viscous_b = muscle_coefficients(path)
        spec.muscles[index] = dataclasses.replace(
            muscle, path=path, elastic_k_per_m=elastic_k, viscous_b_s_per_m=viscous_b
        )
    return spec
