"""The MJCF text of a `FrogSpec`: one self-contained file, the bodies nested as
the joint tree, the muscles' tendons and actuators or the servos, the sensors,
the light and the initial keyframe (what it holds: `mjcf`'s docstring).

    xml = Writer(spec, physics, substeps, limits).write("probe")       # no actuators
    xml = Writer(spec, physics, substeps, limits).write(mode, measured)

`Measured` is what the probe measured in the initial pose (natural lengths,
the servos' torque lines and gains, the keyframe); `mjcf.build_model` measures
it and compiles what this writes.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

from ..model import mjcf_names as names
from ..model.geometry import (
    matvec,
    normalized,
    quat_between_frames,
    quat_to_matrix,
    to_local,
    to_local_each,
)
from ..model.muscle import (
    actuator_force_range,
    affine_gain,
    law_of,
)
from ..model.spec import (
    FrogSpec,
    JointLimits,
)
from .physics_options import (
    PhysicsSettings,
    limit_attributes,
)
from .physics_options import mjcf_numbers as _fmt

# Rotor-like inertia added to every hinge (kg m^2): keeps the lightest
# segments (toes, hands) stable at the physics step; small next to the
# segments' own inertia about the joint.
JOINT_ARMATURE_KG_M2 = 2e-6
# A muscle-envelope limiter's one-sided force range (N m): far beyond any
# servo demand, so that only its sign bound ever acts.
LIMITER_RANGE_NM = 1e3
POSITIVE_LIMIT_SUFFIX = names.POSITIVE_LIMIT_SUFFIX
NEGATIVE_LIMIT_SUFFIX = names.NEGATIVE_LIMIT_SUFFIX
# Contact softness (MuJoCo solref: time constant s, damping ratio) of every
# floor contact. MuJoCo's default 0.02 s let a 5 g foot pushed by a servo or a
# muscle sink 4-8 cm into the floor and spring back out (docs/model.md,
# "Contacts"); 0.005 s is 16 times stiffer and still 3 physics steps long
# (MuJoCo needs at least 2).
CONTACT_SOLREF = (0.005, 1.0)
FLOOR_NAME = names.FLOOR


@dataclass(frozen=True)
class ServoLine:
    """A servo's torque limit in one direction, as the muscles that pull that
    way give it in the initial pose: torque_nm at rest, falling by
    per_rad_s_nms for each rad/s turned that way (force-velocity); slope 0: a
    constant cap. (The muscles' torque-angle dependence is left out: their
    moment arms change over a joint's range, and the line through the initial
    pose was further from it than a constant; lab/bench_servo_limits.py.)"""

    torque_nm: float
    per_rad_s_nms: float = 0.0


@dataclass
class Measured:
    natural_lengths_m: dict[str, float]
    servo_torques_nm: dict[str, float]
    """Per joint, the larger of the two directions' caps (what kp is scaled to)."""
    servo_lines: dict[str, tuple[ServoLine, ServoLine]]
    """Per joint, (towards increasing, towards decreasing angle) limits."""
    servo_kp: dict[str, float]
    servo_kv: dict[str, float]
    key_qpos: np.ndarray


class Writer:
    def __init__(self, spec: FrogSpec, physics: PhysicsSettings, substeps: int,
                 limits: JointLimits):
        self.spec = spec
        self.physics = physics
        self.substeps = substeps
        self.limit_attributes = limit_attributes(limits)
        self.bodies = {b.name: b for b in spec.bodies}
        self.children: dict[str, list[str]] = {b.name: [] for b in spec.bodies}
        self.joint_of_child = {j.child: j for j in spec.joints}
        for joint in spec.joints:
            self.children[joint.parent].append(joint.child)
        for body in spec.bodies:
            if body.welded_to is not None:
                self.children[body.welded_to].append(body.name)
        parented = set(self.joint_of_child) | {b.name for b in spec.bodies if b.welded_to}
        (self.root,) = [b.name for b in spec.bodies if b.name not in parented]
        self.sites_by_body: dict[str, list[tuple[str, np.ndarray]]] = {
            b.name: [] for b in spec.bodies
        }
        for muscle in spec.muscles:
            for index, point in enumerate(muscle.path):
                self.sites_by_body[point.body].append(
                    (names.path_site(muscle.name, index), np.asarray(point.position_m, float))
                )
        self.wraps_by_body: dict[str, list[tuple[str, str, object]]] = {
            b.name: [] for b in spec.bodies
        }
        for muscle in spec.muscles:
            for index, wrap in enumerate(muscle.wraps):
                parent = spec.joint(wrap.joint).parent
                self.wraps_by_body[parent].append(
                    (names.wrap_geom(muscle.name, index), names.wrap_side_site(muscle.name, index),
                     wrap)
                )

    def write(self, mode: str, measured: Measured | None = None) -> str:
        spec, env = self.spec, self.spec.environment
        root = ET.Element("mujoco", model=spec.name or "frog")
        ET.SubElement(root, "compiler", angle="radian", autolimits="true")
        option = ET.SubElement(
            root,
            "option",
            timestep=f"{env.control_step_s / self.substeps:.17g}",
            gravity=_fmt((0, 0, -env.gravity_m_s2)),
            **self.physics.option_attributes(),
        )
        if not self.physics.refsafe:
            ET.SubElement(option, "flag", refsafe="disable")
        visual = ET.SubElement(root, "visual")
        ET.SubElement(visual, "headlight", ambient="0.4 0.4 0.4", diffuse="0.6 0.6 0.6")
        asset = ET.SubElement(root, "asset")
        ET.SubElement(
            asset, "texture", name="grid", type="2d", builtin="checker", width="256",
            height="256", rgb1="0.85 0.85 0.8", rgb2="0.7 0.75 0.7",
        )
        ET.SubElement(asset, "material", name="floor", texture="grid", texrepeat="8 8")
        world = ET.SubElement(root, "worldbody")
        ET.SubElement(
            world, "geom", name=FLOOR_NAME, type="plane", size="0 0 0.05", material="floor",
            contype="0", conaffinity="1", condim="3", friction=_fmt((env.friction, 0.005, 0.0001)),
            solref=_fmt(CONTACT_SOLREF),
        )
        light = spec.light.position_m
        ET.SubElement(
            world, "site", name=names.LIGHT_SITE, pos=_fmt(light), size="0.03", rgba="1 0.9 0.2 1",
        )
        ET.SubElement(world, "light", name="sun", pos="0 0 4", dir="0 0 -1", directional="true")
        self._write_body(world, self.root, None, mode)
        if mode in ("probe", "muscle"):
            self._write_tendons(root, measured)
        if mode == "muscle":
            self._write_muscle_actuators(root, measured)
        elif mode == "skeleton":
            self._write_servos(root, measured)
        self._write_sensors(root)
        if measured is not None:
            keyframe = ET.SubElement(root, "keyframe")
            ET.SubElement(keyframe, "key", name="initial", qpos=_fmt(measured.key_qpos))
        ET.indent(root)
        return ET.tostring(root, encoding="unicode") + "\n"

    def _write_body(self, parent_element, name, parent_name, mode):
        body = self.bodies[name]
        position = np.asarray(body.position_m, float)
        quat = normalized(body.quaternion)
        if parent_name is None:
            local_pos, local_quat = position, quat
        else:
            parent = self.bodies[parent_name]
            local_pos = to_local(np.asarray(parent.position_m, float), parent.quaternion, position)
            local_quat = quat_between_frames(parent.quaternion, quat)
        element = ET.SubElement(
            parent_element, "body", name=name, pos=_fmt(local_pos), quat=_fmt(local_quat)
        )
        if parent_name is None:
            ET.SubElement(element, "freejoint", name=names.ROOT_JOINT)
        elif name in self.joint_of_child:
            joint = self.joint_of_child[name]
            ET.SubElement(
                element,
                "joint",
                name=joint.name,
                type="hinge",
                pos=_fmt(to_local(position, quat, joint.anchor_m)),
                axis=_fmt(normalized(matvec(quat_to_matrix(quat).T, normalized(joint.axis)))),
                range=_fmt(joint.range_rad),
                stiffness=_fmt(joint.stiffness_nm_per_rad),
                damping=_fmt(joint.damping_nms_per_rad),
                armature=_fmt(JOINT_ARMATURE_KG_M2),
                **self.limit_attributes,
            )
        geom = {
            "name": name,
            "type": "ellipsoid",
            "size": _fmt(body.semi_axes_m),
            "contype": "1",
            "conaffinity": "0",
            "condim": "3",
            "friction": _fmt((self.spec.environment.friction, 0.005, 0.0001)),
            "solref": _fmt(CONTACT_SOLREF),
            "rgba": "0.45 0.65 0.3 1",
        }
        if body.mass_kg is not None:
            geom["mass"] = _fmt(body.mass_kg)
        else:
            geom["density"] = _fmt(body.density_kg_m3)
        ET.SubElement(element, "geom", **geom)
        if name == self.spec.head_body:
            ET.SubElement(element, "site", name=names.HEAD_SITE, size="0.004", rgba="1 1 1 1")
        if name == self.root:
            ET.SubElement(element, "site", name=names.TORSO_SITE, size="0.004", rgba="1 1 1 0.5")
        for eye in self.spec.eyes:
            if eye.body == name:
                ET.SubElement(
                    element,
                    "site",
                    name=names.eye_site(eye.name),
                    pos=_fmt(to_local(position, quat, eye.position_m)),
                    quat=_fmt(quat_between_frames(quat, eye.quaternion)),
                    size="0.005",
                    rgba="0.1 0.1 0.1 1",
                )
        sites = self.sites_by_body[name]
        local_points = to_local_each(position, quat, [point for _, point in sites])
        for (site_name, _), local_point in zip(sites, local_points, strict=True):
            ET.SubElement(
                element, "site", name=site_name, pos=_fmt(local_point),
                size="0.002", rgba="0.8 0.2 0.2 1", group="4",
            )
        for wrap_name, side_name, wrap in self.wraps_by_body[name]:
            joint = self.spec.joint(wrap.joint)
            axis_local = matvec(quat_to_matrix(quat).T, normalized(joint.axis))
            ET.SubElement(
                element, "geom", name=wrap_name, type="cylinder",
                size=_fmt((wrap.radius_m, wrap.radius_m)),
                pos=_fmt(to_local(position, quat, joint.anchor_m)),
                zaxis=_fmt(axis_local), contype="0", conaffinity="0", group="3", mass="0",
                rgba="0.5 0.5 0.9 0.3",
            )
            ET.SubElement(
                element, "site", name=side_name,
                pos=_fmt(to_local(position, quat, wrap.side_point_m)), size="0.002", group="4",
            )
        for child in self.children[name]:
            self._write_body(element, child, name, mode)

    def _write_tendons(self, root, measured):
        if not self.spec.muscles:
            return
        tendon = ET.SubElement(root, "tendon")
        for muscle in self.spec.muscles:
            attributes = {"name": muscle.name, "width": "0.0015", "rgba": "0.8 0.15 0.15 1"}
            if measured is not None and muscle.tendon_stiffness_n_per_m > 0:
                length = measured.natural_lengths_m[muscle.name]
                # passive tendon: resists stretch beyond L only (a dead band 0..L)
                attributes["springlength"] = _fmt((0.0, length))
                attributes["stiffness"] = _fmt(muscle.tendon_stiffness_n_per_m)
            if muscle.tendon_damping_ns_per_m > 0:
                attributes["damping"] = _fmt(muscle.tendon_damping_ns_per_m)
            spatial = ET.SubElement(tendon, "spatial", **attributes)
            wraps_after = self._wraps_after_point(muscle)
            for index in range(len(muscle.path)):
                ET.SubElement(spatial, "site", site=names.path_site(muscle.name, index))
                for wrap_index in wraps_after.get(index, []):
                    ET.SubElement(
                        spatial, "geom", geom=names.wrap_geom(muscle.name, wrap_index),
                        sidesite=names.wrap_side_site(muscle.name, wrap_index),
                    )

    def _wraps_after_point(self, muscle) -> dict[int, list[int]]:
        """For each wrap: the path point after which the tendon passes it (the
        first segment joining the joint's parent and child)."""
        placement: dict[int, list[int]] = {}
        for wrap_index, wrap in enumerate(muscle.wraps):
            joint = self.spec.joint(wrap.joint)
            pair = {joint.parent, joint.child}
            for index in range(len(muscle.path) - 1):
                if {muscle.path[index].body, muscle.path[index + 1].body} == pair:
                    placement.setdefault(index, []).append(wrap_index)
                    break
        return placement

    def _write_muscle_actuators(self, root, measured):
        actuator = ET.SubElement(root, "actuator")
        for muscle in self.spec.muscles:
            law = law_of(muscle, measured.natural_lengths_m[muscle.name])
            ET.SubElement(
                actuator, "general", name=muscle.name, tendon=muscle.name,
                gaintype="affine", gainprm=_fmt(affine_gain(law)), biastype="none",
                ctrlrange="0 1", forcerange=_fmt(actuator_force_range(law)),
            )

    def _write_servos(self, root, measured):
        """A position servo per hinge: demand P = kp (target - q) - kv qdot,
        target = mid + ctrl * half-range. "constant": P clamped to the two
        directions' caps. "muscle-envelope": P unclamped, and two limiters on
        the same joint and command, each an affine function of (ctrl, q, qdot)
        clamped to one sign: min(E+ - P, 0) and max(-E- - P, 0), where
        E+ = T+ - c+ qdot and E- = T- + c- qdot are the two directions'
        `ServoLine`s. Their sum with P is exactly
        P clamped to [-E-, E+] while both lines are positive; an idle servo
        (P = 0) gets no torque from them, unlike a joint damping."""
        actuator = ET.SubElement(root, "actuator")
        envelope = self.spec.servo_limit == "muscle-envelope"
        for joint in self.spec.joints:
            low, high = joint.range_rad
            kp, kv = measured.servo_kp[joint.name], measured.servo_kv[joint.name]
            positive, negative = measured.servo_lines[joint.name]
            gain, mid = kp * 0.5 * (high - low), 0.5 * (low + high)
            servo = {
                "name": joint.name, "joint": joint.name, "gaintype": "fixed",
                "gainprm": _fmt(gain), "biastype": "affine",
                "biasprm": _fmt((kp * mid, -kp, -kv)), "ctrlrange": "-1 1",
            }
            if not envelope:
                servo["forcerange"] = _fmt((-negative.torque_nm, positive.torque_nm))
                ET.SubElement(actuator, "general", **servo)
                continue
            ET.SubElement(actuator, "general", **servo)
            # E+ - P = T+ - kp mid - kp half ctrl + kp q + (kv - c+) qdot
            ET.SubElement(
                actuator, "general", name=joint.name + POSITIVE_LIMIT_SUFFIX, joint=joint.name,
                gaintype="fixed", gainprm=_fmt(-gain), biastype="affine",
                biasprm=_fmt((positive.torque_nm - kp * mid, kp, kv - positive.per_rad_s_nms)),
                ctrlrange="-1 1", forcerange=_fmt((-LIMITER_RANGE_NM, 0.0)),
            )
            # -E- - P = -T- - kp mid - kp half ctrl + kp q + (kv - c-) qdot
            ET.SubElement(
                actuator, "general", name=joint.name + NEGATIVE_LIMIT_SUFFIX, joint=joint.name,
                gaintype="fixed", gainprm=_fmt(-gain), biastype="affine",
                biasprm=_fmt((-negative.torque_nm - kp * mid, kp, kv - negative.per_rad_s_nms)),
                ctrlrange="-1 1", forcerange=_fmt((0.0, LIMITER_RANGE_NM)),
            )

    def _write_sensors(self, root):
        sensor = ET.SubElement(root, "sensor")
        for eye in self.spec.eyes:
            ET.SubElement(
                sensor, "framepos", name=names.eye_sensor(eye.name), objtype="site",
                objname=names.LIGHT_SITE, reftype="site", refname=names.eye_site(eye.name),
            )
        ET.SubElement(
            sensor, "velocimeter", name=names.TORSO_VELOCITY_SENSOR, site=names.TORSO_SITE
        )
        ET.SubElement(
            sensor, "framepos", name=names.HEAD_POSITION_SENSOR, objtype="site",
            objname=names.HEAD_SITE,
        )
        for joint in self.spec.joints:
            ET.SubElement(sensor, "jointpos", name=names.angle_sensor(joint.name), joint=joint.name)
