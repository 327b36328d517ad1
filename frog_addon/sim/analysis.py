"""What each muscle does to each joint it crosses, over the joint's range,
computed by MuJoCo from the exported model (the checks built on it are
physics_checks.py's), and the wrapping cylinder that keeps a moment arm on
its side.

    report = analyse(presets.paper_frog())            # every hinge
    knee = report.joint("knee.L")
    knee.moment_arms_m[knee.muscles.index("knee_extensor.L")]   # over knee.angles_rad
    knee.flexing_torque_nm, knee.extending_torque_nm            # the joint's strength

Computed on `mjcf.build_probe`'s model: the exported MJCF's bodies, joints
and tendons without its actuators (the tests check the numbers against the
exported model itself), from the initial pose of the exported keyframe.

The sign, defined once (docs/model.md, "Moment arms"): a muscle's moment arm
about a hinge is r(theta) = -dl/dtheta, l its length; r > 0 means its pull
turns the joint towards larger angles (right-hand rule about the joint's
axis). MuJoCo gives dl/dtheta exactly (the tendon Jacobian `ten_J`), wraps
included. A muscle's torque about the joint is r F, with F its maximum
isometric pull: the paper's law at full activation and zero velocity,
U (1 - K (L - l)) clamped to [0, max pull] (`muscle.muscle_force`).
*Flexing* is the direction that folds a joint (shrinks the angle between
its parent's and its child's centres, seen along the axis, at the initial
angle); a joint whose centres lie on its axis has no such direction and its
muscles are reported by the sign of r only.

Each joint is swept over its range with every other joint at its initial
angle. A muscle crossing several joints is also swept over every pair of its
joints together (a grid), for the sign check only.

Sharp edges: the model must pass `validation.validate` (else
`validation.ModelError`); a muscle "crosses" the joints on the tree path
between the bodies of consecutive path points.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from ..model.geometry import dot, norm
from ..model.muscle import law_of, muscle_force
from ..model.spec import FrogSpec, HingeJoint, WrapCylinder
from .mjcf import ProbeModel, build_probe, probe_of_muscles

# progress(done, total): how far a long check is (the command line's bar)
Progress = Callable[[int, int], None]
# Angles sampled over a joint's range, its ends included.
SWEEP_SAMPLES = 61
# Angles per joint on a two-joint grid (the sign check of two-joint muscles).
GRID_SAMPLES = 21
# A moment arm smaller than this (m) counts as zero: the muscle barely moves
# the joint there, and its sign is one rounding from flipping.
MIN_MOMENT_ARM_M = 2e-4


@dataclass(frozen=True)
class JointCurves:
    """One hinge over its range: per crossing muscle (rows, in `muscles`
    order) and per angle (columns, `angles_rad`), the moment arm, length,
    maximum isometric pull and torque; and the joint's strength each way."""

    joint: str
    angles_rad: np.ndarray
    initial_angle_rad: float
    muscles: tuple[str, ...]
    moment_arms_m: np.ndarray
    lengths_m: np.ndarray
    pulls_n: np.ndarray
    flexes_towards: int
    """+1 if a larger angle folds the joint, -1 if a smaller one does, 0 if
    the joint has no fold direction (its bodies' centres on its axis)."""
    servo_torque_range_nm: tuple[float, float] | None
    """Skeleton mode: the servo's (most negative, most positive) torque."""

    @property
    def torques_nm(self) -> np.ndarray:
        """r F per muscle and angle: > 0 turns the joint towards larger angles."""
        return self.moment_arms_m * self.pulls_n

    @property
    def positive_torque_nm(self) -> np.ndarray:
        """The most torque towards larger angles, per angle: all the muscles
        that pull that way at full activation, or the servo's cap."""
        if self.servo_torque_range_nm is not None:
            return np.full(self.angles_rad.shape, self.servo_torque_range_nm[1])
        return np.clip(self.torques_nm, 0.0, None).sum(axis=0)

    @property
    def negative_torque_nm(self) -> np.ndarray:
        """The same towards smaller angles (>= 0)."""
        if self.servo_torque_range_nm is not None:
            return np.full(self.angles_rad.shape, -self.servo_torque_range_nm[0])
        return np.clip(-self.torques_nm, 0.0, None).sum(axis=0)

    @property
    def flexing_torque_nm(self) -> np.ndarray:
        return self.negative_torque_nm if self.flexes_towards < 0 else self.positive_torque_nm

    @property
    def extending_torque_nm(self) -> np.ndarray:
        return self.positive_torque_nm if self.flexes_towards < 0 else self.negative_torque_nm

    def action(self, muscle: str) -> str:
        """'flexor', 'extensor' (or '+' / '-' for a joint without a fold
        direction) by the sign of the muscle's moment arm at the initial angle."""
        row = self.muscles.index(muscle)
        arm = float(np.interp(self.initial_angle_rad, self.angles_rad, self.moment_arms_m[row]))
        if self.flexes_towards == 0:
            return "+" if arm > 0 else "-"
        return "flexor" if arm * self.flexes_towards > 0 else "extensor"

    def at(self, angle_rad: float) -> dict[str, np.ndarray]:
        """Every curve interpolated at one angle (per muscle, in `muscles` order)."""

        def value(rows):
            return np.array([np.interp(angle_rad, self.angles_rad, row) for row in rows])

        return {
            "moment_arms_m": value(self.moment_arms_m),
            "lengths_m": value(self.lengths_m),
            "pulls_n": value(self.pulls_n),
            "torques_nm": value(self.torques_nm),
        }


@dataclass(frozen=True)
class SignFlip:
    """Where a muscle's moment arm about `joint` changes sign or comes within
    MIN_MOMENT_ARM_M of zero: at `angle_rad`, with `other` (joint, angle) held
    there on a two-joint sweep."""

    muscle: str
    joint: str
    angle_rad: float
    smallest_arm_m: float
    changes_sign: bool
    other: tuple[str, float] | None = None


@dataclass(frozen=True)
class Analysis:
    spec_name: str
    mode: str
    joints: tuple[JointCurves, ...]
    flips: tuple[SignFlip, ...]

    def joint(self, name: str) -> JointCurves:
        for curves in self.joints:
            if curves.joint == name:
                return curves
        raise KeyError(f"no joint named {name!r}")


def crossed_joints(spec: FrogSpec, muscle) -> list[str]:
    """The hinges a muscle crosses: those on the tree path between the bodies
    of each two consecutive points, in path order."""
    parent_of = {j.child: (j.parent, j.name) for j in spec.joints}
    parent_of.update({b.name: (b.welded_to, None) for b in spec.bodies if b.welded_to})

    def up(body):
        chain = [(body, None)]
        while body in parent_of:
            body, joint = parent_of[body]
            chain[-1] = (chain[-1][0], joint)
            chain.append((body, None))
        return chain

    crossed: list[str] = []
    for a, b in zip(muscle.path, muscle.path[1:], strict=False):
        chain_a, chain_b = up(a.body), up(b.body)
        bodies_b = [body for body, _ in chain_b]
        common = next((body for body, _ in chain_a if body in bodies_b), None)
        if common is None:
            continue  # a point on no body of the tree: validation names it
        for chain in (chain_a, chain_b):
            for body, joint in chain:
                if body == common:
                    break
                if joint is not None and joint not in crossed:
                    crossed.append(joint)
    return crossed


def flexing_direction(spec: FrogSpec, joint: HingeJoint) -> int:
    """+1 if a larger angle folds the joint, -1 if a smaller one does, 0 if
    either body's centre lies on the axis (no fold to speak of)."""
    axis = np.asarray(joint.axis, float) / norm(joint.axis)
    anchor = np.asarray(joint.anchor_m, float)

    def across(vector):
        vector = vector - dot(vector, axis) * axis
        length = norm(vector)
        return vector / length if length > 1e-9 else None

    towards_parent = across(np.asarray(spec.body(joint.parent).position_m) - anchor)
    towards_child = across(np.asarray(spec.body(joint.child).position_m) - anchor)
    if towards_parent is None or towards_child is None:
        return 0
    # signed angle from the parent's direction to the child's about the axis;
    # turning the joint by +theta adds theta to it
    signed = math.atan2(
        float(dot(np.cross(towards_parent, towards_child), axis)),
        float(dot(towards_parent, towards_child)),
    )
    signed = math.remainder(signed + joint.initial_angle_rad, math.tau)
    return -1 if signed > 0 else 1


class _Sweeper:
    """Moves the probe model's joints and reads tendon lengths and moment
    arms (kinematics, com and tendons only: no dynamics)."""

    def __init__(self, probe: ProbeModel):
        self.model = probe.model
        self.data = mujoco.MjData(probe.model)
        self.initial_qpos = probe.initial_qpos.copy()
        model = self.model
        self.qposadr = {model.joint(j).name: int(model.joint(j).qposadr[0])
                        for j in range(model.njnt)}
        self.dofadr = {model.joint(j).name: int(model.joint(j).dofadr[0])
                       for j in range(model.njnt)}

    def reset(self):
        self.data.qpos[:] = self.initial_qpos

    def set_angle(self, joint: str, angle_rad: float):
        self.data.qpos[self.qposadr[joint]] = angle_rad

    def probe(self, tendons, joint: str) -> _Probe:
        """What `measure` reads for these tendons about this joint: where
        d(length)/d(angle) sits in MuJoCo's sparse ten_J (its pattern is fixed
        by the model), if it is there at all."""
        model, dof = self.model, self.dofadr[joint]
        where, found = [], []
        for tendon in tendons:
            start = model.ten_J_rowadr[tendon]
            columns = model.ten_J_colind[start : start + model.ten_J_rownnz[tendon]]
            hit = np.flatnonzero(columns == dof)
            where.append(start + hit[0] if hit.size else 0)
            found.append(bool(hit.size))
        return _Probe(np.asarray(tendons, dtype=int), np.array(where, dtype=int),
                      np.array(found, dtype=bool))

    def measure(self, probe: _Probe) -> tuple[np.ndarray, np.ndarray]:
        """(lengths, moment arms r = -dl/dtheta) of the probe's tendons at the
        current joint angles."""
        model, data = self.model, self.data
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        mujoco.mj_tendon(model, data)
        arms = np.where(probe.found, -data.ten_J[probe.where], 0.0)
        return data.ten_length[probe.tendons], arms


@dataclass(frozen=True)
class _Probe:
    tendons: np.ndarray
    where: np.ndarray
    found: np.ndarray


def analyse(
    spec: FrogSpec, joints: list[str] | None = None, two_joint_grids: bool = True,
    progress: Progress | None = None, probe: ProbeModel | None = None,
) -> Analysis:
    """The curves of `joints` (default: every hinge) and every sign flip of
    the muscles crossing them; without `two_joint_grids`, only the flips on
    the one-joint sweeps (the live panel's quicker look). Raises
    validation.ModelError for a model `validate` rejects. `progress(done,
    total)` is called after each joint's sweep and each joint pair's grid.
    `probe`: `build_probe(spec)` when the caller has it already."""
    probe = build_probe(spec) if probe is None else probe
    sweeper = _Sweeper(probe)
    wanted = [j.name for j in spec.joints] if joints is None else list(joints)
    for name in wanted:
        spec.joint(name)  # KeyError names an unknown joint
    crossings = {m.name: crossed_joints(spec, m) for m in spec.muscles}
    laws = {
        m.name: law_of(m, probe.natural_lengths_m[m.name]) for m in spec.muscles
    }
    tendon_of = {m.name: probe.model.tendon(m.name).id for m in spec.muscles}
    servo = spec.control_mode == "skeleton"
    pairs_of = _joint_pairs(spec, crossings, wanted) if two_joint_grids else {}
    sharing: dict[tuple[str, str], list[str]] = {}
    for muscle, pairs in pairs_of.items():
        for pair in pairs:
            sharing.setdefault(pair, []).append(muscle)
    steps = len(wanted) + len(sharing)
    curves, flips = [], []
    for name in wanted:
        joint = spec.joint(name)
        muscles = tuple(m.name for m in spec.muscles if name in crossings[m.name])
        angles = np.linspace(*joint.range_rad, SWEEP_SAMPLES)
        lengths, arms = _sweep(sweeper, joint, angles, [tendon_of[m] for m in muscles])
        pulls = np.array(
            [muscle_force(1.0, lengths[row], 0.0, laws[m]) for row, m in enumerate(muscles)]
        ).reshape(lengths.shape)
        curves.append(
            JointCurves(
                joint=name,
                angles_rad=angles,
                initial_angle_rad=joint.initial_angle_rad,
                muscles=muscles,
                moment_arms_m=arms,
                lengths_m=lengths,
                pulls_n=pulls,
                flexes_towards=flexing_direction(spec, joint),
                servo_torque_range_nm=(
                    probe.servo_torque_ranges_nm[name] if servo else None
                ),
            )
        )
        for row, muscle in enumerate(muscles):
            flip = _first_flip(muscle, name, angles, arms[row])
            if flip is not None:
                flips.append(flip)
        if progress is not None:
            progress(len(curves), steps)
    if two_joint_grids:
        flips += _two_joint_flips(sweeper, spec, pairs_of, sharing, flips,
                                  lambda done: progress and progress(len(wanted) + done, steps))
    return Analysis(spec.name, spec.control_mode, tuple(curves), tuple(flips))


def _sweep(sweeper: _Sweeper, joint: HingeJoint, angles, tendons):
    probe = sweeper.probe(tendons, joint.name)
    lengths = np.zeros((len(tendons), len(angles)))
    arms = np.zeros((len(tendons), len(angles)))
    sweeper.reset()
    for column, angle in enumerate(angles):
        sweeper.set_angle(joint.name, angle)
        lengths[:, column], arms[:, column] = sweeper.measure(probe)
    sweeper.reset()
    return lengths, arms


def _first_flip(muscle, joint, angles, arms, other=None) -> SignFlip | None:
    """The first angle where the arm changes sign (interpolated) or is below
    MIN_MOMENT_ARM_M; None if it keeps clear of zero over the whole sweep."""
    small = np.abs(arms) < MIN_MOMENT_ARM_M
    signs = np.sign(arms)
    changes = np.flatnonzero(signs[1:] * signs[:-1] < 0)
    if not small.any() and changes.size == 0:
        return None
    if changes.size:
        i = int(changes[0])
        angle = angles[i] + (angles[i + 1] - angles[i]) * arms[i] / (arms[i] - arms[i + 1])
    else:
        angle = angles[int(np.argmax(small))]
    return SignFlip(
        muscle=muscle,
        joint=joint,
        angle_rad=float(angle),
        smallest_arm_m=float(np.abs(arms).min()),
        changes_sign=bool(changes.size),
        other=other,
    )


def _joint_pairs(spec, crossings, wanted) -> dict[str, list[tuple[str, str]]]:
    """Each muscle's pairs of the `wanted` joints it crosses, in the order of
    its crossings."""
    return {m.name: list(itertools.combinations([j for j in crossings[m.name] if j in wanted], 2))
            for m in spec.muscles}


def _two_joint_flips(sweeper, spec, pairs_of, sharing, flips, tick) -> list[SignFlip]:
    """Each muscle's flips about two of its joints swept together: muscle by
    muscle, joint pair by joint pair, each joint swept with the other held at
    each of its grid angles, up to the first held angle where the arm flips;
    a joint about which the muscle already flips is skipped. Each joint pair
    is swept once for all the muscles crossing both, on a probe that holds
    only their tendons (one measurement computes every tendon of its model):
    the cost grows with the muscles, not with their square."""
    found: dict[tuple[str, str, str], SignFlip | None] = {}
    for done, ((first, second), muscles) in enumerate(sharing.items(), 1):
        model = probe_of_muscles(spec, muscles)
        pair_sweeper = _Sweeper(ProbeModel(model, sweeper.initial_qpos, {}, {}))
        tendons = {m: model.tendon(m).id for m in muscles}
        for joint, held in ((first, second), (second, first)):
            found.update(_grid_flips(pair_sweeper, spec, muscles, tendons, joint, held))
        tick(done)
    already = {(f.muscle, f.joint) for f in flips}
    two_joint = []
    for muscle in spec.muscles:
        for first, second in pairs_of[muscle.name]:
            for joint, held in ((first, second), (second, first)):
                if (muscle.name, joint) in already:
                    continue
                flip = found[muscle.name, joint, held]
                if flip is not None:
                    two_joint.append(flip)
                    already.add((muscle.name, joint))
    return two_joint


def _grid_flips(sweeper, spec, muscles, tendon_of, joint, held):
    """{(muscle, joint, held): its first flip about `joint` with `held` held at
    each of its grid angles in turn, or None} for these muscles."""
    probe = sweeper.probe([tendon_of[m] for m in muscles], joint)
    angles = np.linspace(*spec.joint(joint).range_rad, GRID_SAMPLES)
    found = dict.fromkeys(((m, joint, held) for m in muscles), None)
    open_rows = list(range(len(muscles)))
    for held_angle in np.linspace(*spec.joint(held).range_rad, GRID_SAMPLES):
        arms = np.zeros((len(muscles), len(angles)))
        sweeper.reset()
        sweeper.set_angle(held, held_angle)
        for column, angle in enumerate(angles):
            sweeper.set_angle(joint, angle)
            arms[:, column] = sweeper.measure(probe)[1]
        still_open = []
        for row in open_rows:
            flip = _first_flip(muscles[row], joint, angles, arms[row],
                               other=(held, float(held_angle)))
            if flip is None:
                still_open.append(row)
            else:
                found[muscles[row], joint, held] = flip
        open_rows = still_open
        if not open_rows:
            break
    sweeper.reset()
    return found


# --- a fix -------------------------------------------------------------------


def suggested_wrap(spec: FrogSpec, muscle_name: str, joint_name: str | None = None):
    """A wrapping cylinder that keeps `muscle_name`'s moment arm about the
    joint on its present side: on the joint's axis, its radius half the
    distance from the axis to the muscle's segment across the joint (in the
    reference pose), its side point twice that far out towards the segment.
    The joint defaults to the first crossed one whose moment arm flips, else
    the first crossed one. Raises ValueError, saying why, if none fits."""
    muscle = spec.muscle(muscle_name)
    crossed = crossed_joints(spec, muscle)
    if not crossed:
        raise ValueError(f"muscle {muscle_name!r} crosses no joint")
    if joint_name is None:
        flipping = [f.joint for f in analyse(spec, crossed).flips if f.muscle == muscle_name]
        joint_name = flipping[0] if flipping else crossed[0]
    elif joint_name not in crossed:
        raise ValueError(
            f"muscle {muscle_name!r} does not cross joint {joint_name!r}"
            f" (it crosses {', '.join(crossed)})"
        )
    joint = spec.joint(joint_name)
    pair = {joint.parent, joint.child}
    segment = next(
        (
            (np.asarray(a.position_m, float), np.asarray(b.position_m, float))
            for a, b in zip(muscle.path, muscle.path[1:], strict=False)
            if {a.body, b.body} == pair
        ),
        None,
    )
    if segment is None:
        raise ValueError(
            f"no two consecutive points of {muscle_name!r} lie on {joint.parent!r} and"
            f" {joint.child!r}; add a point on each side of joint {joint_name!r} first"
        )
    axis = np.asarray(joint.axis, float) / norm(joint.axis)
    anchor = np.asarray(joint.anchor_m, float)
    offset = _nearest_offset_from_axis(segment, anchor, axis)
    distance = float(norm(offset))
    if distance < MIN_MOMENT_ARM_M:
        raise ValueError(
            f"muscle {muscle_name!r} runs through joint {joint_name!r}'s axis; move one of its"
            " points off the axis first, to the side it should pass"
        )
    radius = 0.5 * distance
    side = anchor + 2.0 * radius * offset / distance
    return WrapCylinder(joint_name, radius, tuple(float(x) for x in side))


def _nearest_offset_from_axis(segment, anchor, axis) -> np.ndarray:
    """From the axis line to the segment's point nearest to it, across the
    axis: the segment projected onto the plane across the axis, its point
    nearest to the axis there."""

    def across(point):
        offset = point - anchor
        return offset - dot(offset, axis) * axis

    start, end = (across(p) for p in segment)
    direction = end - start
    span = float(dot(direction, direction))
    t = 0.0 if span == 0.0 else min(1.0, max(0.0, -float(dot(start, direction)) / span))
    return start + t * direction
