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
  actuators beside the servo (`mjcf_writer.Writer._write_servos`);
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
from ..model.spec import (
    CONTROL_MODES,
    FrogSpec,
    mirror_name,
    side_of_name,
)
from ..model.validation import check
from .mjcf_writer import FLOOR_NAME, Measured, ServoLine, Writer
from .physics_options import (
    PHYSICS,
    PhysicsSettings,
    joint_limits,
    substeps,
)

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
# Servo torque for a joint no muscle crosses, when unset (N m).
UNCROSSED_SERVO_TORQUE_NM = 0.05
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
    writer = Writer(spec, PHYSICS[mode] if physics is None else physics, substeps(spec, mode),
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
    probe = _compile(Writer(spec, PHYSICS["muscle"], substeps(spec, "muscle"),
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
    return _compile(Writer(subset, PHYSICS["muscle"], substeps(subset, "muscle"),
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


def _compile(xml: str) -> mujoco.MjModel:
    try:
        return mujoco.MjModel.from_xml_string(xml)
    except ValueError as error:
        raise MJCFBuildError(f"MuJoCo rejected the generated MJCF: {error}") from error


def _measure(spec: FrogSpec, probe: mujoco.MjModel) -> Measured:
    data = mujoco.MjData(probe)
    qpos = probe.qpos0.copy()
    for joint in spec.joints:
        qpos[probe.joint(joint.name).qposadr[0]] = joint.initial_angle_rad
    data.qpos[:] = qpos
    mujoco.mj_forward(probe, data)
    if spec.environment.place_on_ground:
        lowest = lowest_point_z(probe, data)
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
    return Measured(natural, torques, lines, kps, kvs, qpos)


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


def lowest_point_z(model: mujoco.MjModel, data: mujoco.MjData) -> float:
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
