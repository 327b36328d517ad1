"""MuJoCo MJCF from a `FrogSpec`: one self-contained file, compiled before it
is handed out.

    compiled = build_model(presets.paper_frog(), mode="muscle")
    compiled.xml        # MJCF text (no external files)
    compiled.model      # mujoco.MjModel
    compiled.layout     # ControlLayout: where a controller reads and writes
    write_mjcf(compiled, "frog.xml")

What the MJCF holds:
- one body per `Body`, nested as the joint tree (the root has a free joint),
  an ellipsoid geom each; hinge joints with their ranges; collisions only
  between the bodies and the floor (a frog's folded limbs overlap);
- `muscle` mode: each muscle a spatial tendon through its sites (wrapping
  cylinders where given) driven by a `general` actuator whose affine gain is
  derived from `muscle.unclamped_pull` (pull only: forcerange [-max, 0]);
- `skeleton` mode: a position servo on every hinge; ctrl in [-1, 1] maps
  onto the joint's range inside the actuator (gain and bias), torque capped
  by `HingeJoint.servo_max_torque_nm` or, unset, by what the muscles crossing
  the joint can exert, so both modes are equally strong: a constant cap per
  direction, or (`FrogSpec.servo_limit = "muscle-envelope"`) the muscles'
  torque-angle and torque-speed lines per direction, by two limiter
  actuators beside the servo (`_write_servos`);
- sensors for all a controller reads (the light in each eye's frame, torso
  velocity, joint angles, head position), a site at the light, and a keyframe
  `initial` with the joints at their initial angles, standing on the floor.

MuJoCo's warnings go to the Python logger `frog_addon.mujoco` (MUJOCO_LOGGER),
not to stdout and a MUJOCO_LOG.TXT in whatever folder the user is in: the
first `build_model` call routes them (route_mujoco_messages), process-wide.

Sharp edges: `build_model` validates first and raises
`validation.ModelError` for a person's mistake; a MuJoCo error after that is a
bug of this module and is raised as `MJCFBuildError` with the XML's line.
Natural lengths left unset are measured in the initial pose, so they depend
on `initial_angle_rad`.
"""

from __future__ import annotations

import logging
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, replace
from pathlib import Path

import mujoco
import numpy as np

from ..model import mjcf_names as names
from ..model import portable_math
from ..model.files import make_parent_folder, write_text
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
    CONTROL_MODES,
    FrogSpec,
    JointLimits,
    mirror_name,
    side_of_name,
)
from ..model.validation import check
from .physics_options import (
    PHYSICS,
    PhysicsSettings,
    joint_limits,
    limit_attributes,
    substeps,
)
from .physics_options import mjcf_numbers as _fmt

# A servo reaches its torque cap at this angle error (rad).
SERVO_FULL_TORQUE_ERROR_RAD = 0.2
# kp is also capped so that sqrt(kp / I) * SERVO_GAIN_STEP_S stays below this:
# the position term is integrated explicitly, the damping term implicitly
# (implicitfast, the skeleton mode's integrator).
SERVO_STABILITY_LIMIT = 0.5
# The physics step the kp cap refers to: 1/600 s, the step the servos were
# tuned at. Fixed, not the model's own step, so that a numerical setting
# (substeps) never changes a servo's gains, only how they are integrated.
SERVO_GAIN_STEP_S = 1.0 / 600.0
# Damping ratio of the servos (1 = critical, at the initial pose's inertia).
SERVO_DAMPING_RATIO = 1.0
# Rotor-like inertia added to every hinge (kg m^2): keeps the lightest
# segments (toes, hands) stable at the physics step; small next to the
# segments' own inertia about the joint.
JOINT_ARMATURE_KG_M2 = 2e-6
# Servo torque for a joint no muscle crosses, when unset (N m).
UNCROSSED_SERVO_TORQUE_NM = 0.05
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
MUJOCO_LOGGER = logging.getLogger("frog_addon.mujoco")


class MJCFBuildError(RuntimeError):
    """MuJoCo refused an MJCF this module wrote (a bug here, not the user's)."""


@dataclass(frozen=True)
class ControlLayout:
    """Where a controller reads and writes in the compiled model (indices into
    it). See docs/core_api.md."""

    mode: str
    control_step_s: float
    substeps: int
    episode_steps: int
    actuator_names: tuple[str, ...]
    actuator_sources: tuple[str, ...]
    """The muscle (muscle mode) or joint (skeleton mode) each actuator belongs to."""
    actuator_sides: tuple[str, ...]
    actuator_partner: tuple[int, ...]
    ctrl_range: np.ndarray
    joint_names: tuple[str, ...]
    joint_sides: tuple[str, ...]
    joint_qposadr: tuple[int, ...]
    eye_sensor_adr: tuple[int, int]
    velocity_sensor_adr: int
    head_sensor_adr: int
    joint_sensor_adr: tuple[int, ...]
    light_position_m: np.ndarray
    initial_key: int
    foot_geom_ids: tuple[int, ...]
    floor_geom_id: int
    body_names: tuple[str, ...]
    body_ids: tuple[int, ...]
    head_body_id: int
    root_body_id: int

    def output_actuators(self, symmetric: bool) -> tuple[tuple[int, ...], ...]:
        """One entry per network output: the actuator ids it drives, all of
        one muscle or joint (a servo and its limiters share its command).
        Symmetric: a left muscle's or joint's with its right partner's (left
        first), a centre one's alone; otherwise each one's alone."""
        by_source: dict[str, list[int]] = {}
        for index, source in enumerate(self.actuator_sources):
            by_source.setdefault(source, []).append(index)
        if not symmetric:
            return tuple(tuple(actuators) for actuators in by_source.values())
        groups = []
        for actuators in by_source.values():
            side = self.actuator_sides[actuators[0]]
            if side == "left":
                groups.append((*actuators, *(self.actuator_partner[i] for i in actuators)))
            elif side == "centre":
                groups.append(tuple(actuators))
        return tuple(groups)

    def input_joint_qposadr(self, symmetric: bool) -> tuple[int, ...]:
        """qpos addresses of the joint angles a network reads: one side's
        (left and centre) when symmetric, every hinge otherwise."""
        if not symmetric:
            return self.joint_qposadr
        return tuple(
            adr for adr, side in zip(self.joint_qposadr, self.joint_sides, strict=True)
            if side != "right"
        )


@dataclass(frozen=True)
class CompiledFrog:
    xml: str
    model: mujoco.MjModel
    layout: ControlLayout
    natural_lengths_m: dict[str, float]
    servo_max_torques_nm: dict[str, float]


def light_angles(position_in_eye_frame) -> np.ndarray:
    """(..., 3) light positions in an eye frame -> (..., 2): horizontal angle
    atan2(y, x) and vertical angle atan2(z, hypot(x, y)), radians, with the same
    bits on every CPU (portable_math; hypot as sqrt(x^2 + y^2))."""
    p = np.asarray(position_in_eye_frame, dtype=float)
    x, y, z = p[..., 0], p[..., 1], p[..., 2]
    # one atan2 call for both angles: its cost is mostly per call
    opposite = np.stack([y, z], axis=-1)
    return portable_math.atan2(opposite, np.stack([x, np.sqrt(x * x + y * y)], axis=-1))


def _log_mujoco_warning(text: str) -> None:
    # called from MuJoCo's own threads too: logging is thread-safe
    MUJOCO_LOGGER.warning("MuJoCo: %s", text.strip())


def route_mujoco_messages() -> None:
    """Send MuJoCo's warnings to MUJOCO_LOGGER and let MuJoCo write no log file."""
    mujoco.set_mju_user_warning(_log_mujoco_warning)
    config = mujoco.MjLogConfig.get()
    if config.logto_file or config.logto_console:
        config.logto_file = config.logto_console = False
        config.set()


def build_model(
    spec: FrogSpec, mode: str | None = None, physics: PhysicsSettings | None = None
) -> CompiledFrog:
    """Validate, write and compile the MJCF of `spec` in `mode` (default: the
    spec's control mode) with MuJoCo's numerical settings `physics` (default:
    the mode's, PHYSICS)."""
    route_mujoco_messages()
    check(spec)
    mode = spec.control_mode if mode is None else mode
    if mode not in CONTROL_MODES:
        raise ValueError(f"control mode {mode!r}; use {' or '.join(map(repr, CONTROL_MODES))}")
    writer = _Writer(spec, PHYSICS[mode] if physics is None else physics, substeps(spec, mode),
                     joint_limits(spec, mode))
    # First pass: the skeleton with every muscle's tendon but no actuator, to
    # measure natural lengths, moment arms, inertia and the floor clearance
    # in the initial pose.
    probe = _compile(writer.write(mode="probe"))
    measured = _measure(spec, probe)
    xml = writer.write(mode=mode, measured=measured)
    model = _compile(xml)
    layout = _layout(spec, model, mode)
    return CompiledFrog(
        xml=xml,
        model=model,
        layout=layout,
        natural_lengths_m=measured.natural_lengths_m,
        servo_max_torques_nm=measured.servo_torques_nm,
    )


@dataclass(frozen=True)
class ProbeModel:
    """The exported model's skeleton and tendons without its actuators,
    sensors' keyframe or servos (the first pass of `build_model`), and what
    `build_model` measures on it in the initial pose: what a kinematic study
    of the muscles needs, at half the cost of `build_model`."""

    model: mujoco.MjModel
    initial_qpos: np.ndarray
    natural_lengths_m: dict[str, float]
    servo_torque_ranges_nm: dict[str, tuple[float, float]]
    """Per joint, the skeleton servo's (most negative, most positive) torque
    at rest (a muscle-envelope servo's falls with speed: `ServoLine`)."""


def build_probe(spec: FrogSpec) -> ProbeModel:
    """Validate, write and compile the probe of `spec` (see ProbeModel)."""
    check(spec)
    probe = _compile(_Writer(spec, PHYSICS["muscle"], substeps(spec, "muscle"),
                             joint_limits(spec, "muscle")).write(mode="probe"))
    measured = _measure(spec, probe)
    ranges = {
        name: (-negative.torque_nm, positive.torque_nm)
        for name, (positive, negative) in measured.servo_lines.items()
    }
    return ProbeModel(probe, measured.key_qpos, measured.natural_lengths_m, ranges)


def probe_of_muscles(spec: FrogSpec, muscles) -> mujoco.MjModel:
    """The probe's model (build_probe) with only these muscles' tendons: the
    same bodies, joints and qpos layout, so the same tendon lengths and moment
    arms for them, at a cost that grows with them alone. `spec` must pass
    `check` (not repeated here)."""
    wanted = set(muscles)
    subset = replace(spec, muscles=[m for m in spec.muscles if m.name in wanted])
    return _compile(_Writer(subset, PHYSICS["muscle"], substeps(subset, "muscle"),
                            joint_limits(subset, "muscle")).write("probe"))


def write_mjcf(compiled: CompiledFrog, path) -> Path:
    """Write the compiled MJCF atomically (an existing file is replaced only
    by a complete new one)."""
    path = Path(path)
    make_parent_folder(path)
    return write_text(path, compiled.xml)


# Numbers of two MJCFs this close count as equal in mjcf_differences: the
# measured values (natural lengths, the floor clearance) are written to 12
# digits, and their last bits may differ between machines (docs/engine.md).
_SAME_NUMBER_REL = 1e-9
_SAME_NUMBER_ABS = 1e-12


def mjcf_differences(recorded: str, built: str, limit: int = 4) -> list[str]:
    """How the MJCF `built` differs from the MJCF `recorded` (a run folder's
    model.xml), one line per attribute, at most `limit` lines: e.g.
    "<option> integrator: 'implicitfast' in the run, 'Euler' now". Empty when
    they are the same model (numbers compared to ~9 digits, see above)."""
    try:
        old = list(ET.fromstring(recorded).iter())
    except ET.ParseError as error:
        return [f"the recorded MJCF is not readable XML ({error})"]
    new = list(ET.fromstring(built).iter())
    found = []
    for before, now in zip(old, new, strict=False):
        if (before.tag, before.get("name")) != (now.tag, now.get("name")):
            found.append(
                f"the run's model has {_element_label(before)} where this version's has "
                f"{_element_label(now)}"
            )
            break
        for key in sorted(set(before.attrib) | set(now.attrib)):
            if not _same_value(before.get(key), now.get(key)):
                found.append(
                    f"{_element_label(now)} {key}: {before.get(key)!r} in the run, "
                    f"{now.get(key)!r} now"
                )
    else:
        if len(old) != len(new):
            found.append(
                f"the run's model has {len(old)} elements, this version's {len(new)}"
            )
    if len(found) > limit:
        found = found[:limit] + [f"and {len(found) - limit} more"]
    return found


def _element_label(element) -> str:
    name = element.get("name")
    return f"<{element.tag}>" if name is None else f"<{element.tag} name={name!r}>"


def _same_value(before: str | None, now: str | None) -> bool:
    if before == now:
        return True
    if before is None or now is None:
        return False
    try:
        old_numbers = [float(v) for v in before.split()]
        new_numbers = [float(v) for v in now.split()]
    except ValueError:
        return False
    return len(old_numbers) == len(new_numbers) and all(
        math.isclose(a, b, rel_tol=_SAME_NUMBER_REL, abs_tol=_SAME_NUMBER_ABS)
        for a, b in zip(old_numbers, new_numbers, strict=True)
    )


def initial_data(compiled: CompiledFrog) -> mujoco.MjData:
    """An MjData reset to the initial keyframe, forward dynamics computed."""
    data = mujoco.MjData(compiled.model)
    mujoco.mj_resetDataKeyframe(compiled.model, data, compiled.layout.initial_key)
    mujoco.mj_forward(compiled.model, data)
    return data


# --- implementation ---------------------------------------------------------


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
class _Measured:
    natural_lengths_m: dict[str, float]
    servo_torques_nm: dict[str, float]
    """Per joint, the larger of the two directions' caps (what kp is scaled to)."""
    servo_lines: dict[str, tuple[ServoLine, ServoLine]]
    """Per joint, (towards increasing, towards decreasing angle) limits."""
    servo_kp: dict[str, float]
    servo_kv: dict[str, float]
    key_qpos: np.ndarray


def _compile(xml: str) -> mujoco.MjModel:
    try:
        return mujoco.MjModel.from_xml_string(xml)
    except ValueError as error:
        raise MJCFBuildError(f"MuJoCo rejected the generated MJCF: {error}") from error


class _Writer:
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

    def write(self, mode: str, measured: _Measured | None = None) -> str:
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


def _measure(spec: FrogSpec, probe: mujoco.MjModel) -> _Measured:
    data = mujoco.MjData(probe)
    qpos = probe.qpos0.copy()
    for joint in spec.joints:
        qpos[probe.joint(joint.name).qposadr[0]] = joint.initial_angle_rad
    data.qpos[:] = qpos
    mujoco.mj_forward(probe, data)
    if spec.environment.place_on_ground:
        lowest = _lowest_point_z(probe, data)
        root_adr = probe.joint(names.ROOT_JOINT).qposadr[0]
        qpos[root_adr + 2] -= lowest
        data.qpos[:] = qpos
        mujoco.mj_forward(probe, data)
    natural = {}
    for muscle in spec.muscles:
        measured_length = float(data.ten_length[probe.tendon(muscle.name).id])
        natural[muscle.name] = (
            muscle.natural_length_m if muscle.natural_length_m is not None else measured_length
        )
    mass_matrix = np.zeros((probe.nv, probe.nv))
    mujoco.mj_fullM(probe, data, mass_matrix)
    torques, lines, kps, kvs = {}, {}, {}, {}
    envelope = spec.servo_limit == "muscle-envelope"
    for joint in spec.joints:
        dof = probe.joint(joint.name).dofadr[0]
        if joint.servo_max_torque_nm is not None:
            torque = joint.servo_max_torque_nm
            lines[joint.name] = (ServoLine(torque), ServoLine(torque))
        else:
            positive, negative = _muscle_lines_about(spec, probe, data, dof, natural, envelope)
            torque = max(positive.torque_nm, negative.torque_nm, 0.0) \
                or UNCROSSED_SERVO_TORQUE_NM
            # (a muscle's arm about a joint it does not cross is rounding noise)
            if min(positive.torque_nm, negative.torque_nm) > 1e-6 * torque:
                # each direction as strong as the muscles that pull that way
                # (a frog's flexors are a quarter of its extensors): a servo
                # must not flex with the extensors' strength
                lines[joint.name] = (positive, negative)
            else:
                # pulled one way only (tmt, shoulder, elbow) or not at all
                # (wrist): the stronger one's line both ways, else the servo
                # could not move the joint back at all
                stronger = positive if positive.torque_nm >= negative.torque_nm else negative
                if stronger.torque_nm <= 1e-6 * torque:
                    stronger = ServoLine(torque)
                lines[joint.name] = (stronger, stronger)
        inertia = mass_matrix[dof, dof]
        kp = torque / SERVO_FULL_TORQUE_ERROR_RAD
        kp = min(kp, inertia * (SERVO_STABILITY_LIMIT / SERVO_GAIN_STEP_S) ** 2)
        torques[joint.name] = torque
        kps[joint.name] = kp
        kvs[joint.name] = 2.0 * SERVO_DAMPING_RATIO * math.sqrt(kp * inertia)
    return _Measured(natural, torques, lines, kps, kvs, qpos)


def tendon_jacobian(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """Dense (ntendon, nv) d(tendon length)/d(qvel) from MuJoCo's sparse
    ten_J: for a hinge, a tendon's moment arm about it (m per rad)."""
    dense = np.zeros((model.ntendon, model.nv))
    for tendon in range(model.ntendon):
        start = model.ten_J_rowadr[tendon]
        stop = start + model.ten_J_rownnz[tendon]
        dense[tendon, model.ten_J_colind[start:stop]] = data.ten_J[start:stop]
    return dense


def _muscle_lines_about(spec, probe, data, dof, natural, envelope) -> tuple[ServoLine, ServoLine]:
    """(positive, negative): what all the muscles crossing a hinge can exert
    at full activation towards increasing / decreasing angle, r their moment
    arms in the initial pose. Constant: U |r| summed. Envelope: U (1 - K (L -
    l)) |r| summed (U |r| at the natural length), falling by U B r^2 per rad/s
    turned that way (each muscle shortens at |r| m/s per rad/s)."""
    sums = {True: [0.0, 0.0], False: [0.0, 0.0]}
    jacobian = tendon_jacobian(probe, data)
    for muscle in spec.muscles:
        tendon = probe.tendon(muscle.name).id
        # d(length)/dq: a pull of F gives the torque -F * arm
        arm = float(jacobian[tendon, dof])
        if arm == 0.0:
            continue
        line = sums[arm < 0]
        if not envelope:
            line[0] += muscle.max_force_n * abs(arm)
            continue
        shortening = natural[muscle.name] - float(data.ten_length[tendon])
        line[0] += muscle.max_force_n * (1.0 - muscle.elastic_k_per_m * shortening) * abs(arm)
        line[1] += muscle.max_force_n * muscle.viscous_b_s_per_m * arm**2
    return ServoLine(*sums[True]), ServoLine(*sums[False])


def _lowest_point_z(model: mujoco.MjModel, data: mujoco.MjData) -> float:
    """The lowest point of all body geoms (ellipsoids) in world z."""
    lowest = math.inf
    for geom in range(model.ngeom):
        if model.geom_type[geom] != mujoco.mjtGeom.mjGEOM_ELLIPSOID:
            continue
        rotation = data.geom_xmat[geom].reshape(3, 3)
        extent = np.sqrt(np.sum((rotation[2, :] * model.geom_size[geom]) ** 2))
        lowest = min(lowest, data.geom_xpos[geom, 2] - extent)
    return float(lowest)


def _layout(spec: FrogSpec, model: mujoco.MjModel, mode: str) -> ControlLayout:
    if mode == "muscle":
        side_of_source = {m.name: m.side for m in spec.muscles}
        source_of = [model.tendon(model.actuator_trnid[i, 0]).name for i in range(model.nu)]
    else:
        side_of_source = {j.name: side_of_name(j.name) for j in spec.joints}
        source_of = [model.joint(model.actuator_trnid[i, 0]).name for i in range(model.nu)]
    actuator_names = tuple(model.actuator(i).name for i in range(model.nu))
    sides = tuple(side_of_source[source] for source in source_of)
    partner = []
    index_by_name = {name: i for i, name in enumerate(actuator_names)}
    for name, source in zip(actuator_names, source_of, strict=True):
        # a limiter's name is its joint's and a suffix
        mirrored = mirror_name(source) + name[len(source):]
        partner.append(index_by_name.get(mirrored, index_by_name[name]))
    children = {j.parent for j in spec.joints} | {b.welded_to for b in spec.bodies if b.welded_to}
    leaves = [b.name for b in spec.bodies if b.name not in children]
    left_eye = next(e for e in spec.eyes if e.side == "left")
    right_eye = next(e for e in spec.eyes if e.side == "right")
    body_ids = tuple(model.body(b.name).id for b in spec.bodies)
    root_id = int(model.joint(names.ROOT_JOINT).bodyid[0])
    return ControlLayout(
        mode=mode,
        control_step_s=spec.environment.control_step_s,
        substeps=substeps(spec, mode),
        episode_steps=spec.environment.episode_steps,
        actuator_names=actuator_names,
        actuator_sources=tuple(source_of),
        actuator_sides=sides,
        actuator_partner=tuple(partner),
        ctrl_range=model.actuator_ctrlrange.copy(),
        joint_names=tuple(j.name for j in spec.joints),
        joint_sides=tuple(side_of_name(j.name) for j in spec.joints),
        joint_qposadr=tuple(int(model.joint(j.name).qposadr[0]) for j in spec.joints),
        eye_sensor_adr=(
            int(model.sensor(names.eye_sensor(left_eye.name)).adr[0]),
            int(model.sensor(names.eye_sensor(right_eye.name)).adr[0]),
        ),
        velocity_sensor_adr=int(model.sensor(names.TORSO_VELOCITY_SENSOR).adr[0]),
        head_sensor_adr=int(model.sensor(names.HEAD_POSITION_SENSOR).adr[0]),
        joint_sensor_adr=tuple(
            int(model.sensor(names.angle_sensor(j.name)).adr[0]) for j in spec.joints
        ),
        light_position_m=np.asarray(spec.light.position_m, float),
        initial_key=int(model.key("initial").id),
        foot_geom_ids=tuple(int(model.geom(name).id) for name in leaves),
        floor_geom_id=int(model.geom(FLOOR_NAME).id),
        body_names=tuple(b.name for b in spec.bodies),
        body_ids=body_ids,
        head_body_id=int(model.body(spec.head_body).id),
        root_body_id=root_id,
    )
