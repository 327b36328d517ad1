"""A `FrogSpec` from an MJCF file: the inverse of `mjcf.build_model`, for the
add-on's own files and for any other MuJoCo model.

    spec, report = import_mjcf("hopper.xml")
    print(report.message())          # what was changed and what was left out
    import_mjcf("hopper.xml", strict=True)   # MJCFImportError if anything is left out

MuJoCo reads the file (`mujoco.MjSpec.from_file`, then compiled), so includes,
defaults, classes, frames and replicates resolve as MuJoCo resolves them; the
importer reads the compiled model in its reference pose (qpos0). What it makes:

- one `Body` per moving body, in the body tree under the creature's root.
  A body whose only geom is an ellipsoid that carries its mass keeps that
  ellipsoid as it is. Any other body (spheres, capsules, cylinders, boxes,
  meshes, several geoms, an explicit inertial) becomes its *equivalent-inertia
  ellipsoid*: the uniform ellipsoid of the body's mass, centre of mass and
  inertia (semi-axes^2 = 5/(2m) (I2 + I3 - I1), ...), so that the dynamics are
  MuJoCo's to rounding while the shape the floor touches changes; each such
  body is named in the report. A massless body without a joint is merged into
  its parent.
- hinge joints (world anchor and axis, range, stiffness, damping; the angle
  counted from the hinge's `ref`); a body without a joint is welded to its
  parent. The creature's root always gets the add-on's free joint: a planar
  root (slide x, slide z, hinge y) or a root fixed to the world is replaced,
  and said so.
- spatial tendons through sites as muscles, wrapping cylinders that lie on a
  hinge's axis as the muscle's `WrapCylinder`; the add-on's own muscle
  actuators (`general`, affine gain) give back K, B and U exactly (L taken as
  the tendon's length in the initial pose, which gives the same affine law).
- actuators: the add-on's muscles and servos, a `motor` or `position` actuator
  on a hinge as the hinge's servo cap (`servo_max_torque_nm`, its peak torque).
- the floor's friction, gravity and the physics step; MJCF lights and cameras
  are listed in `ImportReport.lights` / `.cameras` (the scene's, not the
  model's: Blender builds them).
- an add-on file's light site, eyes and head site; a foreign model gets a
  light 5 m ahead of its head and two eyes on its head (the controller reads
  them), and the report says so.

A skeleton-mode file of the add-on holds servos, not muscle strengths: the
muscles come back with their paths (their sites) and the strengths U (and B
for a muscle-envelope servo) that give every servo the same torque lines,
solved from the muscles' moment arms; K is the presets' rule.

What the add-on cannot hold is listed in `ImportReport.unsupported`, each item
named (free, slide and ball joints below the root, joints past a body's first
hinge, equality constraints, actuators other than those above, fixed tendons
and wraps that are no hinge's cylinder, flexes, bodies fixed to the world,
a second creature); `ImportReport.changed` lists what was kept in another
form. MuJoCo 4 reads no `<composite>`: a file with one is refused, the
composite named.
Bad input raises `MJCFImportError` with one line per problem (a missing file,
not MJCF, MuJoCo's own parse or compile message).
"""

from __future__ import annotations

import dataclasses
import graphlib
import math
import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from ..model import mjcf_names as names
from ..model.geometry import quat_from_axis_angle, quat_multiply
from ..model.messages import listed, problem_lines
from ..model.muscle import DEFAULT_MAX_PULL_PER_U
from ..model.plausibility import RANGES
from ..model.presets import muscle_coefficients
from ..model.spec import (
    AttachmentPoint,
    Body,
    Environment,
    Eye,
    FrogSpec,
    HingeJoint,
    LightSource,
    VirtualMuscle,
    WrapCylinder,
    mirror_name,
    side_of_name,
)
from ..model.validation import errors, validate
from . import mjcf, mjcf_writer, physics_options

# The add-on's default control step (Environment): a foreign model's physics
# step is kept exactly, the control step made the whole number of them
# nearest to this.
_CONTROL_STEP_S = Environment().control_step_s
# Two numbers this close count as the same (recognising the add-on's values).
_SAME_REL = 1e-9
# A foreign model's eyes look this far outwards (as the paper frog's).
_EYE_OUTWARD_RAD = math.radians(30.0)
# A foreign muscle without a strength in the file gets this U (N).
_DEFAULT_MAX_FORCE_N = 1.0


class MJCFImportError(ValueError):
    """An MJCF file that cannot be imported: `problems` says why, one line each."""

    def __init__(self, problems: list[str], source: str):
        self.problems = list(problems)
        self.source = source
        super().__init__(f"{source} cannot be imported:\n{problem_lines(self.problems)}")


@dataclass
class SceneLight:
    """An MJCF `<light>` in world coordinates (reference pose)."""

    name: str
    position_m: tuple[float, float, float]
    direction: tuple[float, float, float]
    directional: bool


@dataclass
class SceneCamera:
    """An MJCF `<camera>` in world coordinates (reference pose); quaternion
    wxyz of MuJoCo's camera frame (looking along its -z, up its +y)."""

    name: str
    position_m: tuple[float, float, float]
    quaternion: tuple[float, float, float, float]
    fovy_deg: float


@dataclass
class ImportReport:
    """What an import kept in another form (`changed`) and what the add-on
    cannot hold and left out (`unsupported`), each line naming the element."""

    source: str
    unsupported: list[str] = field(default_factory=list)
    changed: list[str] = field(default_factory=list)
    lights: list[SceneLight] = field(default_factory=list)
    cameras: list[SceneCamera] = field(default_factory=list)
    renamed: dict[str, str] = field(default_factory=dict)
    """The new name -> the file's, of each element renamed (names are unique
    across kinds in the add-on, per kind in MuJoCo)."""

    def message(self) -> str:
        """One message listing every unsupported element, then the changes."""
        lines = []
        if self.unsupported:
            lines.append(f"not imported ({len(self.unsupported)}): the add-on cannot hold")
            lines += [f"  - {item}" for item in self.unsupported]
        if self.changed:
            lines.append(f"imported in another form ({len(self.changed)}):")
            lines += [f"  - {item}" for item in self.changed]
        if not lines:
            return f"{self.source}: imported as it is"
        return f"{self.source}:\n" + "\n".join(lines)


def import_mjcf(path, strict: bool = False) -> tuple[FrogSpec, ImportReport]:
    """Read the MJCF file at `path` into a FrogSpec and an ImportReport.

    `strict`: raise MJCFImportError when anything would be left out."""
    path = Path(path)
    source = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise MJCFImportError(["no such file"], source) from None
    except IsADirectoryError:
        raise MJCFImportError(["it is a folder, not an MJCF file"], source) from None
    except OSError as error:
        raise MJCFImportError([f"cannot read it: {error.strerror}"], source) from None
    except UnicodeDecodeError:
        raise MJCFImportError(["not MJCF: the file is not UTF-8 text"], source) from None
    try:
        root = ET.fromstring(text)
    except ET.ParseError as error:
        raise MJCFImportError([f"not MJCF: not readable XML ({error})"], source) from None
    if root.tag != "mujoco":
        raise MJCFImportError(
            [f"not MJCF: its top element is <{root.tag}>, MJCF's is <mujoco>"], source
        )
    mjcf.route_mujoco_messages()
    try:
        # MuJoCo's bindings warn in Python (a deprecated attribute, a loose
        # flex): said in the report, not on stderr
        with warnings.catch_warnings(record=True) as warned:
            warnings.simplefilter("always")
            mj_spec = mujoco.MjSpec.from_file(str(path))
            model = mj_spec.compile()
    except ValueError as error:
        problems = [f"MuJoCo cannot load it: {_one_line(error)}"]
        problems += [f"composite {label}: this MuJoCo no longer reads <composite> (nor can the"
                     " add-on hold one); make it plain bodies or a flexcomp"
                     for label in _composites(path, root)]
        raise MJCFImportError(problems, source) from None
    report = ImportReport(source)
    report.changed += [f"MuJoCo warned: {_one_line(w.message)}" for w in warned]
    spec = _Reader(model, mj_spec, report, path.stem).read()
    problems = [str(p) for p in errors(validate(spec))]
    if problems:
        raise MJCFImportError(
            ["the imported model does not validate (a case the importer does not handle):",
             *problems], source)
    if strict and report.unsupported:
        raise MJCFImportError(
            ["--strict: the add-on cannot hold these elements:", *report.unsupported], source
        )
    return spec, report


def _one_line(error: Exception) -> str:
    return " ".join(str(error).split())


def _composites(path: Path, root: ET.Element, depth: int = 0):
    """The label of each <composite> in the file and the files it includes."""
    for element in root.iter():
        if element.tag == "composite":
            yield repr(element.get("prefix") or element.get("type") or "")
        elif element.tag == "include" and element.get("file") and depth < 8:
            included = path.parent / element.get("file")
            try:
                yield from _composites(
                    included, ET.fromstring(included.read_text(encoding="utf-8")), depth + 1
                )
            except (OSError, UnicodeDecodeError, ET.ParseError):
                continue  # MuJoCo's own message names an unreadable include


def _vec(values) -> tuple[float, ...]:
    return tuple(float(v) for v in values)


def _mat_to_quat(matrix) -> np.ndarray:
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.asarray(matrix, float).reshape(9))
    return quat


def _same(a: float, b: float) -> bool:
    return math.isclose(a, b, rel_tol=_SAME_REL, abs_tol=1e-12)


class _Reader:
    def __init__(self, model: mujoco.MjModel, mj_spec, report: ImportReport, stem: str):
        self.model = model
        self.mj_spec = mj_spec
        self.report = report
        self.stem = stem
        self.data = mujoco.MjData(model)
        mujoco.mj_forward(model, self.data)  # at qpos0: the reference pose
        self.body_name: dict[int, str] = {}
        self.kept_body: dict[int, int] = {}  # MuJoCo body id -> the kept body it is part of
        self.joint_of_body: dict[int, int] = {}  # kept body -> its hinge (MuJoCo joint id)
        self.addon = self._is_addon_file()
        # Blender gives every element one object, so names are unique across
        # bodies, joints and muscles (MuJoCo's namespaces are per kind)
        self.used_names: set[str] = set()

    # --- names --------------------------------------------------------------

    def _name(self, objtype, index: int, fallback: str) -> str:
        name = mujoco.mj_id2name(self.model, objtype, index)
        return name if name else fallback

    def _site(self, name: str) -> int:
        return mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, name)

    def _is_addon_file(self) -> bool:
        """The add-on's own export: its light, head and torso sites, its root
        joint and its eyes' light sensors."""
        return all(self._site(n) >= 0 for n in (names.LIGHT_SITE, names.HEAD_SITE,
                                                 names.TORSO_SITE)) and mujoco.mj_name2id(
            self.model, mujoco.mjtObj.mjOBJ_JOINT, names.ROOT_JOINT) >= 0 and all(
            self._site(names.eye_site(eye)) >= 0 for eye in self._eye_names()) and bool(
            self._eye_names())

    # --- the whole ------------------------------------------------------------

    def read(self) -> FrogSpec:
        root = self._root_body()
        self._read_tree(root)
        bodies = self._bodies()
        self._initial_pose = self._initial_qpos()
        joints = self._joints()
        muscles = self._muscles(bodies, joints)
        self._actuators(joints, muscles)
        self._world_extras()
        head, eyes, light = self._head_eyes_light(bodies, root)
        environment = self._environment()
        mode = "muscle" if self._muscle_actuators else "skeleton"
        spec = FrogSpec(
            name=self.model.names[: self.model.names.index(b"\0")].decode() or self.stem,
            bodies=bodies, joints=joints, muscles=muscles, light=light, eyes=eyes,
            head_body=head, control_mode=mode, environment=environment,
            servo_limit="muscle-envelope" if self._limiters else "constant",
        )
        sided = [item.name for item in joints + muscles if side_of_name(item.name) != "centre"]
        names_all = {item.name for item in joints + muscles}
        spec.symmetric = bool(sided) and all(mirror_name(n) in names_all for n in sided)
        if self.addon and mode == "muscle":
            self.report.changed.append(
                "the file is a muscle-mode export: it holds no servos; skeleton mode's are"
                " the default ones (servo limit 'constant', caps from the muscles)")
            return spec
        if self._servo_joints and self.addon:
            spec = self._with_servo_strengths(spec)
        return spec

    # --- the body tree ----------------------------------------------------------

    def _subtree_mass(self, body: int) -> float:
        return float(self.model.body_subtreemass[body])

    def _root_body(self) -> int:
        m = self.model
        world_children = [b for b in range(1, m.nbody) if m.body_parentid[b] == 0]
        moving = [b for b in world_children if self._moves(b)]
        static = [b for b in world_children if b not in moving]
        for body in static:
            self.report.unsupported.append(
                f"body {self._name(mujoco.mjtObj.mjOBJ_BODY, body, f'#{body}')!r}"
                " (fixed to the world, with what hangs from it): the add-on's world is its floor")
        if not moving:
            raise MJCFImportError(["it has no body that moves; the add-on needs a creature"],
                                  self.report.source)
        moving.sort(key=self._subtree_mass, reverse=True)
        for body in moving[1:]:
            self.report.unsupported.append(
                f"body {self._name(mujoco.mjtObj.mjOBJ_BODY, body, f'#{body}')!r} and what"
                " hangs from it (a second creature: the add-on holds one)")
        return moving[0]

    def _moves(self, body: int) -> bool:
        """Whether anything in the subtree of `body` (a child of the world) moves."""
        m = self.model
        return m.body_mocapid[body] < 0 and any(
            m.body_dofnum[b] > 0 and self._in_subtree(b, body) for b in range(1, m.nbody))

    def _in_subtree(self, body: int, top: int) -> bool:
        while body != 0:
            if body == top:
                return True
            body = int(self.model.body_parentid[body])
        return False

    def _joint_label(self, joint: int) -> str:
        kind = mujoco.mjtJoint(self.model.jnt_type[joint]).name[len("mjJNT_"):].lower()
        return f"{self._name(mujoco.mjtObj.mjOBJ_JOINT, joint, f'#{joint}')!r} ({kind})"

    def _read_tree(self, root: int) -> None:
        m = self.model
        used_names = self.used_names
        root_joints = list(range(m.body_jntadr[root], m.body_jntadr[root] + m.body_jntnum[root]))
        if not (len(root_joints) == 1 and m.jnt_type[root_joints[0]] == mujoco.mjtJoint.mjJNT_FREE):
            what = listed(self._joint_label(j) for j in root_joints) or "none (fixed to the world)"
            self.report.changed.append(
                f"root body {self._name(mujoco.mjtObj.mjOBJ_BODY, root, '#')!r}: its joints"
                f" {what} became the add-on's free root joint (it moves in all 6 directions)")
        for body in range(root, m.nbody):
            if not self._in_subtree(body, root):
                continue
            name = self._name(mujoco.mjtObj.mjOBJ_BODY, body, f"body{body}")
            if body == root:
                self._keep(body, name, used_names)
                continue
            joints = list(range(m.body_jntadr[body], m.body_jntadr[body] + m.body_jntnum[body]))
            hinges = [j for j in joints if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE]
            for joint in joints:
                if hinges and joint == hinges[0]:
                    continue
                reason = ("a second joint on the body: the add-on has one hinge per body"
                          if m.jnt_type[joint] == mujoco.mjtJoint.mjJNT_HINGE
                          else "the add-on's joints below the root are hinges")
                self.report.unsupported.append(
                    f"joint {self._joint_label(joint)} on body {name!r}: {reason}")
            if not hinges and m.body_mass[body] < RANGES["mass_kg"][0]:
                parent = self.kept_body[int(m.body_parentid[body])]
                self.kept_body[body] = parent
                self.report.changed.append(
                    f"body {name!r} (massless, no hinge): merged into {self.body_name[parent]!r}")
                continue
            self._keep(body, name, used_names)
            if hinges:
                self.joint_of_body[body] = hinges[0]

    def _keep(self, body: int, name: str, used: set[str]) -> None:
        self.kept_body[body] = body
        self.body_name[body] = self._unique(name, "body", "body")

    def _unique(self, name: str, kind: str, suffix: str) -> str:
        """`name`, or `name_suffix` (and a number) when another element has it."""
        given, candidate, count = name, name, 1
        while candidate in self.used_names:
            candidate = f"{given}_{suffix}" if count == 1 else f"{given}_{suffix}{count}"
            count += 1
        self.used_names.add(candidate)
        if candidate != given:
            self.report.renamed[candidate] = given
            self.report.changed.append(
                f"{kind} {given!r} renamed {candidate!r}: another element has its name")
        return candidate

    def _bodies(self) -> list[Body]:
        return [self._body(b) for b in self.body_name]

    def _geoms_of(self, body: int) -> list[int]:
        m = self.model
        return [g for g in range(m.ngeom) if self.kept_body.get(int(m.geom_bodyid[g])) == body]

    def _body(self, body: int) -> Body:
        m, d = self.model, self.data
        name = self.body_name[body]
        parent = int(m.body_parentid[body])
        welded = None if body == self._root or body in self.joint_of_body \
            else self.body_name[self.kept_body[parent]]
        merged = [b for b, k in self.kept_body.items() if k == body and b != body]
        geoms = self._geoms_of(body)
        mass = float(m.body_mass[body]) + sum(float(m.body_mass[b]) for b in merged)
        ellipsoid = len(geoms) == 1 and m.geom_type[geoms[0]] == mujoco.mjtGeom.mjGEOM_ELLIPSOID
        if ellipsoid and not merged and self._ellipsoid_carries_body(geoms[0], body):
            geom = geoms[0]
            density, given_mass = self._geom_density(geom)
            return Body(
                name=name, semi_axes_m=_vec(m.geom_size[geom]), position_m=_vec(d.geom_xpos[geom]),
                quaternion=_vec(self._geom_world_quat(geom, body)),
                mass_kg=given_mass, density_kg_m3=density, welded_to=welded,
            )
        semi_axes, centre, quat = self._equivalent_ellipsoid(body, merged, mass)
        shapes = [mujoco.mjtGeom(m.geom_type[g]).name[len("mjGEOM_"):].lower() for g in geoms]
        self.report.changed.append(
            f"body {name!r}: {listed(shapes) or 'no geom'} became its equivalent-inertia ellipsoid"
            " (same mass, centre of mass and inertia)")
        return Body(name=name, semi_axes_m=semi_axes, position_m=centre, quaternion=quat,
                    mass_kg=max(mass, RANGES["mass_kg"][0]), welded_to=welded)

    @property
    def _root(self) -> int:
        return next(iter(self.body_name))

    def _geom_world_quat(self, geom: int, body: int) -> np.ndarray:
        # the body's world frame times the geom's local one: the same sign as
        # the file's, so that a re-export writes the same quaternions
        return quat_multiply(self.data.xquat[body], self.model.geom_quat[geom])

    def _ellipsoid_carries_body(self, geom: int, body: int) -> bool:
        m, d = self.model, self.data
        a, b, c = m.geom_size[geom]
        mass = float(m.body_mass[body])
        expected = sorted(mass / 5.0 * np.array([b * b + c * c, a * a + c * c, a * a + b * b]))
        return all(_same(x, y) for x, y in zip(expected, sorted(m.body_inertia[body]),
                                               strict=True)) and np.allclose(
            d.geom_xpos[geom], d.xipos[body], rtol=0, atol=1e-9)

    def _geom_density(self, geom: int) -> tuple[float, float | None]:
        """(density, mass or None) as the file gives them: the add-on writes
        one or the other."""
        name = mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_GEOM, geom)
        spec_geom = self.mj_spec.geom(name) if name else None
        mass = float(self.model.body_mass[self.model.geom_bodyid[geom]])
        if spec_geom is not None and math.isnan(spec_geom.mass):
            a, b, c = self.model.geom_size[geom]
            density = float(spec_geom.density)
            if _same(density * 4.0 / 3.0 * math.pi * a * b * c, mass):
                return density, None
        return Body.density_kg_m3, mass  # (unused where the mass is given)

    def _equivalent_ellipsoid(self, body: int, merged: list[int], mass: float):
        """The uniform ellipsoid of the body's (and its merged bodies') mass,
        centre of mass and inertia."""
        m, d = self.model, self.data
        parts = [body, *merged]
        if mass <= 0:
            centre = d.xpos[body].copy()
            return (RANGES["semi_axis_m"][0],) * 3, _vec(centre), _vec(d.xquat[body])
        centre = sum(m.body_mass[p] * d.xipos[p] for p in parts) / mass
        inertia = np.zeros((3, 3))
        for p in parts:
            rotation = d.ximat[p].reshape(3, 3)
            offset = d.xipos[p] - centre
            inertia += rotation @ np.diag(m.body_inertia[p]) @ rotation.T
            inertia += m.body_mass[p] * (offset @ offset * np.eye(3) - np.outer(offset, offset))
        moments, axes = np.linalg.eigh(inertia)
        if np.linalg.det(axes) < 0:
            axes[:, 2] *= -1
        total = moments.sum()
        low = RANGES["semi_axis_m"][0]
        semi = tuple(
            max(low, math.sqrt(max(0.0, 5.0 / (2.0 * mass) * (total - 2.0 * i)))) for i in moments
        )
        return semi, _vec(centre), _vec(_mat_to_quat(axes))

    # --- joints -------------------------------------------------------------------

    def _joints(self) -> list[HingeJoint]:
        m, d = self.model, self.data
        order = list(self.joint_of_body.items())
        sensor_order = self._sensor_order(names.angle_sensor, [
            self._name(mujoco.mjtObj.mjOBJ_JOINT, j, "") for _, j in order])
        if sensor_order is not None:
            order = [order[i] for i in sensor_order]
        joints = []
        self.joint_name: dict[int, str] = {}
        self._joint_ref: dict[int, float] = {}
        for body, joint in order:
            name = self._unique(self._name(mujoco.mjtObj.mjOBJ_JOINT, joint,
                                           f"{self.body_name[body]}_hinge"), "joint", "joint")
            ref = float(m.qpos0[m.jnt_qposadr[joint]])
            if m.jnt_limited[joint]:
                low, high = (float(v) - ref for v in m.jnt_range[joint])
            else:
                low, high = RANGES["angle_rad"]
                self.report.changed.append(
                    f"joint {name!r}: unlimited; given the range [-2 pi, 2 pi]")
            dof = m.jnt_dofadr[joint]
            self._joint_notes(joint, name, ref, dof)
            initial = float(self._initial_pose[m.jnt_qposadr[joint]]) - ref
            if not low <= initial <= high:
                initial = min(max(initial, low), high)
                self.report.changed.append(
                    f"joint {name!r}: its reference angle is outside its range; episodes start"
                    f" at {math.degrees(initial):.6g} deg, the nearest limit")
            joints.append(HingeJoint(
                name=name, parent=self.body_name[self.kept_body[int(m.body_parentid[body])]],
                child=self.body_name[body], anchor_m=_vec(d.xanchor[joint]),
                axis=_vec(d.xaxis[joint]), range_rad=(low, high), initial_angle_rad=initial,
                stiffness_nm_per_rad=float(m.jnt_stiffness[joint]),
                damping_nms_per_rad=float(m.dof_damping[dof]),
            ))
            self.joint_name[joint] = name
            self._joint_ref[joint] = ref
        return joints

    def _joint_notes(self, joint: int, name: str, ref: float, dof: int) -> None:
        m = self.model
        armature = float(m.dof_armature[dof])
        if not _same(armature, mjcf_writer.JOINT_ARMATURE_KG_M2) and armature != 0.0:
            self.report.changed.append(
                f"joint {name!r}: armature {armature:.6g} kg m^2 became the add-on's"
                f" {mjcf_writer.JOINT_ARMATURE_KG_M2:g}")
        if m.dof_frictionloss[dof] > 0:
            self.report.changed.append(
                f"joint {name!r}: friction loss {m.dof_frictionloss[dof]:.6g} N m not kept")
        if m.jnt_stiffness[joint] > 0 and not _same(float(m.qpos_spring[m.jnt_qposadr[joint]]),
                                                     ref):
            self.report.changed.append(
                f"joint {name!r}: its spring pulls towards its reference angle, not its springref")

    def _sensor_order(self, sensor_name, element_names) -> list[int] | None:
        """The order of `element_names` by the add-on's sensors named
        sensor_name(element), when every element has one (an add-on file)."""
        ids = [mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SENSOR, sensor_name(n))
               if n else -1 for n in element_names]
        if not ids or min(ids) < 0:
            return None
        return sorted(range(len(ids)), key=ids.__getitem__)

    def _initial_qpos(self) -> np.ndarray:
        key = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_KEY, "initial")
        return self.model.key_qpos[key].copy() if key >= 0 else self.model.qpos0.copy()

    # --- muscles ------------------------------------------------------------------

    def _muscles(self, bodies: list[Body], joints: list[HingeJoint]) -> list[VirtualMuscle]:
        m, d = self.model, self.data
        self.muscle_of_tendon: dict[int, str] = {}
        muscles = []
        hinge_by_pair = {frozenset((j.parent, j.child)): j for j in joints}
        if self.addon and m.ntendon == 0:
            return self._site_muscles(joints)
        for tendon in range(m.ntendon):
            name = self._unique(self._name(mujoco.mjtObj.mjOBJ_TENDON, tendon, f"tendon{tendon}"),
                                "tendon", "muscle")
            start, count = m.tendon_adr[tendon], m.tendon_num[tendon]
            types = [m.wrap_type[i] for i in range(start, start + count)]
            if any(t == mujoco.mjtWrap.mjWRAP_JOINT for t in types):
                self.report.unsupported.append(
                    f"fixed tendon {name!r}: the add-on's tendons are muscles' paths")
                continue
            if any(t == mujoco.mjtWrap.mjWRAP_PULLEY for t in types):
                self.report.unsupported.append(f"tendon {name!r}: pulleys (branching paths)")
                continue
            path, wraps = [], []
            for i in range(start, start + count):
                objid = int(m.wrap_objid[i])
                if m.wrap_type[i] == mujoco.mjtWrap.mjWRAP_SITE:
                    body = self.kept_body.get(int(m.site_bodyid[objid]))
                    if body is None:
                        break
                    path.append(AttachmentPoint(self.body_name[body], _vec(d.site_xpos[objid])))
                else:
                    wrap = self._wrap(name, objid, int(m.wrap_prm[i]), path, hinge_by_pair)
                    if wrap is not None:
                        wraps.append(wrap)
            else:
                muscles.append(self._muscle(name, tendon, path, wraps))
                self.muscle_of_tendon[tendon] = name
                continue
            self.report.unsupported.append(
                f"tendon {name!r}: it reaches a body outside the creature")
        return muscles

    def _site_muscles(self, joints: list[HingeJoint]) -> list[VirtualMuscle]:
        """A skeleton-mode add-on file's muscles: no tendons, but each muscle's
        points are sites named muscle/index and its wraps geoms muscle/wrapN
        with their side sites. Muscles in an order that keeps every body's
        sites in the file's order (the writer's: muscle by muscle)."""
        m, d = self.model, self.data
        eyes = set(self._eye_names())
        points: dict[str, dict[int, AttachmentPoint]] = {}
        sequences: dict[int, list[str]] = {}
        for site in range(m.nsite):
            site_name = self._name(mujoco.mjtObj.mjOBJ_SITE, site, "")
            muscle, _, index = site_name.rpartition("/")
            if not (muscle and index.isdigit()) or site_name in {names.eye_site(e) for e in eyes}:
                continue
            body = self.kept_body[int(m.site_bodyid[site])]
            points.setdefault(muscle, {})[int(index)] = AttachmentPoint(
                self.body_name[body], _vec(d.site_xpos[site]))
            sequence = sequences.setdefault(body, [])
            if muscle not in sequence:
                sequence.append(muscle)
        sorter = graphlib.TopologicalSorter({name: set() for name in points})
        for sequence in sequences.values():
            for before, after in zip(sequence, sequence[1:], strict=False):
                sorter.add(after, before)
        first = {name: i for i, name in enumerate(points)}
        ready, order = [], []
        sorter.prepare()
        while sorter.is_active():
            ready = sorted(sorter.get_ready(), key=first.__getitem__)
            order += ready
            sorter.done(*ready)
        muscles = []
        for name in order:
            path = [points[name][i] for i in sorted(points[name])]
            wraps = []
            for index in range(len(joints) + 1):
                geom = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, names.wrap_geom(name, index))
                if geom < 0:
                    break
                side = self._site(names.wrap_side_site(name, index))
                owner = self.body_name[self.kept_body[int(m.geom_bodyid[geom])]]
                joint = next(j for j in joints if j.parent == owner and np.allclose(
                    j.anchor_m, d.geom_xpos[geom], rtol=0, atol=1e-9))
                wraps.append(WrapCylinder(joint.name, float(m.geom_size[geom][0]),
                                          _vec(d.site_xpos[side])))
            self.muscle_of_tendon[-1 - len(muscles)] = name
            muscles.append(self._muscle_from(name, path, wraps, 0.0, 0.0))
        return muscles

    def _eye_names(self) -> list[str]:
        """The eyes of an add-on file, by its light sensors, in their order."""
        prefix = names.eye_sensor("")
        return [self._name(mujoco.mjtObj.mjOBJ_SENSOR, s, "")[len(prefix):]
                for s in range(self.model.nsensor)
                if self._name(mujoco.mjtObj.mjOBJ_SENSOR, s, "").startswith(prefix)]

    def _wrap(self, tendon, geom, side_site, path, hinge_by_pair) -> WrapCylinder | None:
        """A wrapping geom as a WrapCylinder: a cylinder on the axis of the
        hinge that the path's last point and the next one span."""
        m, d = self.model, self.data
        geom_name = self._name(mujoco.mjtObj.mjOBJ_GEOM, geom, f"#{geom}")
        kind = mujoco.mjtGeom(m.geom_type[geom]).name[len("mjGEOM_"):].lower()
        nxt = self._next_site_body(tendon, geom)
        joint = hinge_by_pair.get(frozenset((path[-1].body, nxt))) if path and nxt else None
        if kind == "cylinder" and joint is not None and side_site >= 0:
            axis = d.geom_xmat[geom].reshape(3, 3)[:, 2]
            offset = d.geom_xpos[geom] - np.asarray(joint.anchor_m)
            along = np.cross(offset, np.asarray(joint.axis) / np.linalg.norm(joint.axis))
            owner = self.kept_body.get(int(m.geom_bodyid[geom]))
            if abs(abs(float(axis @ joint.axis) / np.linalg.norm(joint.axis)) - 1) < 1e-9 \
                    and np.linalg.norm(along) < 1e-9 and owner is not None \
                    and self.body_name[owner] == joint.parent:
                return WrapCylinder(joint.name, float(m.geom_size[geom][0]),
                                    _vec(d.site_xpos[side_site]))
        self.report.unsupported.append(
            f"wrapping {kind} {geom_name!r} of tendon {tendon!r}: the add-on wraps only around"
            " a cylinder on a hinge's axis (the tendon is imported without it)")
        return None

    def _next_site_body(self, tendon_name, geom) -> str | None:
        m = self.model
        tendon = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_TENDON, tendon_name)
        if tendon < 0:
            return None
        start, count = m.tendon_adr[tendon], m.tendon_num[tendon]
        seen = False
        for i in range(start, start + count):
            if seen and m.wrap_type[i] == mujoco.mjtWrap.mjWRAP_SITE:
                body = self.kept_body.get(int(m.site_bodyid[m.wrap_objid[i]]))
                return self.body_name.get(body) if body is not None else None
            if m.wrap_type[i] != mujoco.mjtWrap.mjWRAP_SITE and m.wrap_objid[i] == geom:
                seen = True
        return None

    def _muscle(self, name, tendon, path, wraps) -> VirtualMuscle:
        m = self.model
        spring = m.tendon_lengthspring[tendon]
        stiffness = float(m.tendon_stiffness[tendon])
        muscle = self._muscle_from(name, path, wraps, stiffness, float(m.tendon_damping[tendon]))
        natural = None
        if stiffness > 0 and spring[0] == 0.0:
            natural = float(spring[1])  # the add-on's dead band 0..L
        elif stiffness > 0:
            self.report.changed.append(
                f"tendon {name!r}: its spring's rest length {listed(_vec(spring))} m became"
                " the add-on's: it resists stretch beyond the muscle's natural length only")
        return dataclasses.replace(muscle, natural_length_m=natural)

    def _muscle_from(self, name, path, wraps, stiffness, damping) -> VirtualMuscle:
        elastic_k, viscous_b = muscle_coefficients(path)
        return VirtualMuscle(
            name=name, side=side_of_name(name), path=path, elastic_k_per_m=elastic_k,
            viscous_b_s_per_m=viscous_b, max_force_n=_DEFAULT_MAX_FORCE_N,
            tendon_stiffness_n_per_m=stiffness, tendon_damping_ns_per_m=damping, wraps=wraps,
        )

    # --- actuators ------------------------------------------------------------------

    def _actuators(self, joints: list[HingeJoint], muscles: list[VirtualMuscle]) -> None:
        m = self.model
        self._muscle_actuators: list[str] = []
        self._servo_joints: dict[str, tuple[int, ...]] = {}
        self._limiters = False
        joints_by_name = {j.name: i for i, j in enumerate(joints)}
        muscles_by_name = {mu.name: i for i, mu in enumerate(muscles)}
        actuated = set()
        initial_lengths = self._tendon_lengths(self._initial_pose)
        for act in range(m.nu):
            name = self._name(mujoco.mjtObj.mjOBJ_ACTUATOR, act, f"actuator{act}")
            trn, target = m.actuator_trntype[act], int(m.actuator_trnid[act, 0])
            if trn == mujoco.mjtTrn.mjTRN_TENDON and target in self.muscle_of_tendon:
                index = muscles_by_name[self.muscle_of_tendon[target]]
                law = self._addon_muscle_law(act, float(initial_lengths[target]))
                if law is None:
                    self.report.unsupported.append(
                        f"actuator {name!r} on tendon {muscles[index].name!r}: not the add-on's"
                        " muscle law (a general actuator with an affine gain, ctrl 0..1);"
                        " the tendon is a muscle of strength"
                        f" {_DEFAULT_MAX_FORCE_N:g} N")
                else:
                    muscles[index] = dataclasses.replace(muscles[index], **law)
                    self._muscle_actuators.append(muscles[index].name)
                actuated.add(target)
                continue
            if trn == mujoco.mjtTrn.mjTRN_JOINT and target in self.joint_name:
                joint_name = self.joint_name[target]
                if name.endswith((names.POSITIVE_LIMIT_SUFFIX, names.NEGATIVE_LIMIT_SUFFIX)) \
                        and self.addon:
                    self._limiters = True
                    continue
                index = joints_by_name[joint_name]
                if self.addon:
                    self._servo_joints[joint_name] = (act,)
                    continue
                torque = self._servo_torque(act, name, joint_name)
                if torque is not None:
                    self._servo_joints[joint_name] = (act,)
                    joints[index] = dataclasses.replace(joints[index], servo_max_torque_nm=torque)
                continue
            if trn == mujoco.mjtTrn.mjTRN_JOINT:
                what = f"joint {self._joint_label(target)}, which is not imported"
            elif trn == mujoco.mjtTrn.mjTRN_TENDON:
                tendon = self._name(mujoco.mjtObj.mjOBJ_TENDON, target, f"#{target}")
                what = f"tendon {tendon!r}, which is not imported"
            else:
                what = f"a {mujoco.mjtTrn(trn).name[len('mjTRN_'):].lower()} transmission"
            self.report.unsupported.append(f"actuator {name!r}: drives {what}")
        for tendon, muscle in self.muscle_of_tendon.items():
            if tendon not in actuated and not self.addon:
                self.report.changed.append(
                    f"tendon {muscle!r}: passive in the file; it becomes a muscle (with an"
                    f" actuator) of strength {_DEFAULT_MAX_FORCE_N:g} N")

    def _tendon_lengths(self, qpos) -> np.ndarray:
        data = mujoco.MjData(self.model)
        data.qpos[:] = qpos
        mujoco.mj_forward(self.model, data)
        return data.ten_length.copy()

    def _addon_muscle_law(self, act: int, length: float) -> dict | None:
        """K, B, U (and the maximum pull) of the add-on's muscle actuator:
        ctrl (g0 + g1 l + g2 dl/dt), g0 = -U (1 - K L), g1 = -U K, g2 = -U B,
        with L the tendon's length in the initial pose (the same law for any
        other L with U and K to match)."""
        m = self.model
        if not (m.actuator_gaintype[act] == mujoco.mjtGain.mjGAIN_AFFINE
                and m.actuator_biastype[act] == mujoco.mjtBias.mjBIAS_NONE
                and m.actuator_dyntype[act] == mujoco.mjtDyn.mjDYN_NONE
                and tuple(m.actuator_ctrlrange[act]) == (0.0, 1.0)
                and m.actuator_gear[act, 0] == 1.0):
            return None
        g0, g1, g2 = (float(v) for v in m.actuator_gainprm[act, :3])
        tendon = int(m.actuator_trnid[act, 0])
        natural = None
        if m.tendon_stiffness[tendon] > 0 and m.tendon_lengthspring[tendon][0] == 0.0:
            natural = float(m.tendon_lengthspring[tendon][1])
        used = length if natural is None else natural
        force = -g0 - g1 * used
        if not force > 0 or g1 > 0 or g2 > 0:
            return None
        low, high = m.actuator_forcerange[act]
        pull = -float(low) if m.actuator_forcelimited[act] and high == 0.0 and low < 0 else None
        if pull is not None and _same(pull, DEFAULT_MAX_PULL_PER_U * force):
            pull = None
        return {"max_force_n": force, "elastic_k_per_m": -g1 / force,
                "viscous_b_s_per_m": -g2 / force, "max_pull_n": pull,
                "natural_length_m": natural}

    def _servo_torque(self, act: int, name: str, joint: str) -> float | None:
        """A hinge actuator's peak torque (N m): a motor's gear times its
        largest control, a position servo's force limit; None (reported) for
        other kinds."""
        m = self.model
        gain, bias = m.actuator_gaintype[act], m.actuator_biastype[act]
        gear = abs(float(m.actuator_gear[act, 0]))
        control = float(np.max(np.abs(m.actuator_ctrlrange[act]))) if m.actuator_ctrllimited[act] \
            else math.inf
        limit = float(np.max(np.abs(m.actuator_forcerange[act]))) \
            if m.actuator_forcelimited[act] else math.inf
        if gain == mujoco.mjtGain.mjGAIN_FIXED and bias == mujoco.mjtBias.mjBIAS_NONE:
            torque = min(gear * float(m.actuator_gainprm[act, 0]) * control, limit)
            kind = "motor"
        elif gain == mujoco.mjtGain.mjGAIN_FIXED and bias == mujoco.mjtBias.mjBIAS_AFFINE \
                and m.actuator_biasprm[act, 1] < 0:
            kp = float(m.actuator_gainprm[act, 0]) * gear
            torque = min(limit, kp * mjcf.SERVO_FULL_TORQUE_ERROR_RAD)
            kind = "position servo"
        else:
            self.report.unsupported.append(
                f"actuator {name!r} on hinge {joint!r}: no add-on equivalent (the add-on drives"
                " a hinge by its position servo or by muscles)")
            return None
        if not math.isfinite(torque) or torque <= 0:
            self.report.unsupported.append(
                f"actuator {name!r} on hinge {joint!r}: a {kind} without a finite torque")
            return None
        torque = min(torque, RANGES["servo_max_torque_nm"][1])
        self.report.changed.append(
            f"actuator {name!r} ({kind}) on hinge {joint!r}: the add-on's position servo,"
            f" capped at its peak torque {torque:.6g} N m")
        return torque

    # --- the world ------------------------------------------------------------------

    def _world_extras(self) -> None:
        m, d = self.model, self.data
        for kind, count in (("equality constraint", m.neq), ("flex", m.nflex)):
            objtype = mujoco.mjtObj.mjOBJ_EQUALITY if kind.startswith("eq") \
                else mujoco.mjtObj.mjOBJ_FLEX
            for i in range(count):
                label = self._name(objtype, i, f"#{i}")
                if kind.startswith("eq"):
                    label += f" ({mujoco.mjtEq(m.eq_type[i]).name[len('mjEQ_'):].lower()})"
                self.report.unsupported.append(f"{kind} {label}: the add-on has none")
        self._floor = -1
        for geom in range(m.ngeom):
            if m.geom_bodyid[geom] != 0:
                continue
            name = self._name(mujoco.mjtObj.mjOBJ_GEOM, geom, f"#{geom}")
            if m.geom_type[geom] == mujoco.mjtGeom.mjGEOM_PLANE and self._floor < 0:
                self._floor = geom
                z = d.geom_xmat[geom].reshape(3, 3)[:, 2]
                if abs(d.geom_xpos[geom][2]) > 1e-9 or z[2] < 1 - 1e-9:
                    self.report.changed.append(
                        f"floor {name!r}: not level at z = 0; the add-on's floor is")
                continue
            self.report.unsupported.append(
                f"geom {name!r} fixed to the world: the add-on's world is its floor")
        if self._floor < 0:
            self.report.changed.append("no floor plane in the file: the add-on adds one at z = 0")
        light_names = set()
        for light in range(m.nlight):
            name = self._name(mujoco.mjtObj.mjOBJ_LIGHT, light, f"light{light}")
            light_names.add(name)
            self.report.lights.append(SceneLight(
                name, _vec(d.light_xpos[light]), _vec(d.light_xdir[light]),
                bool(m.light_type[light] == mujoco.mjtLightType.mjLIGHT_DIRECTIONAL)))
        for camera in range(m.ncam):
            self.report.cameras.append(SceneCamera(
                self._name(mujoco.mjtObj.mjOBJ_CAMERA, camera, f"camera{camera}"),
                _vec(d.cam_xpos[camera]), _vec(_mat_to_quat(d.cam_xmat[camera])),
                float(m.cam_fovy[camera])))
        scene = [f"light {light.name!r}" for light in self.report.lights] + [
            f"camera {camera.name!r}" for camera in self.report.cameras]
        if scene and not self.addon:
            self.report.changed.append(
                f"{listed(scene)}: the scene's, not the model's (Blender's import adds them;"
                " a model JSON holds none)")
        if not self.addon:
            extras = [("sensor", m.nsensor), ("contact pair", m.npair),
                      ("contact exclusion", m.nexclude), ("keyframe", m.nkey)]
            for kind, count in extras:
                if count:
                    self.report.changed.append(
                        f"{count} {kind}(s) not kept: the add-on makes its own")
            self.report.changed.append(
                "contacts: each body touches the floor only (the add-on's rule)")
            used = {int(m.wrap_objid[i]) for i in range(m.nwrap)
                    if m.wrap_type[i] == mujoco.mjtWrap.mjWRAP_SITE}
            used |= {int(m.wrap_prm[i]) for i in range(m.nwrap)
                     if m.wrap_type[i] not in (mujoco.mjtWrap.mjWRAP_SITE,
                                               mujoco.mjtWrap.mjWRAP_JOINT)}
            free = [self._name(mujoco.mjtObj.mjOBJ_SITE, s, f"#{s}") for s in range(m.nsite)
                    if s not in used]
            if free:
                self.report.changed.append(
                    f"sites on no tendon not kept ({listed(free)}): the add-on's sites are"
                    " muscle points")

    def _environment(self) -> Environment:
        m = self.model
        gravity = np.asarray(m.opt.gravity, float)
        if abs(gravity[0]) > 1e-12 or abs(gravity[1]) > 1e-12 or gravity[2] > 0:
            self.report.changed.append(
                f"gravity {listed(_vec(gravity))} m/s^2: the add-on's points down (-z)")
        timestep = float(m.opt.timestep)
        count = max(1, round(_CONTROL_STEP_S / timestep))
        if _same(count * timestep, _CONTROL_STEP_S):
            control = _CONTROL_STEP_S
        else:
            control = count * timestep
        mode = "muscle" if self._muscle_actuators else "skeleton"
        substeps = None if (count == physics_options.DEFAULT_SUBSTEPS[mode]
                            and control == _CONTROL_STEP_S) else count
        physics = physics_options.PHYSICS[mode]
        integrator = mujoco.mjtIntegrator(m.opt.integrator).name[len("mjINT_"):]
        wanted = {"EULER": "Euler", "IMPLICITFAST": "implicitfast", "RK4": "RK4",
                  "IMPLICIT": "implicit"}.get(integrator, integrator)
        if wanted != physics.integrator:
            self.report.changed.append(
                f"integrator {wanted}: the add-on's {mode} mode integrates with"
                f" {physics.integrator}")
        friction = float(m.geom_friction[self._floor][0]) if self._floor >= 0 \
            else Environment().friction
        key = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "initial")
        place = True
        if self.addon and key >= 0:
            adr = m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, names.ROOT_JOINT)]
            place = not _same(float(m.key_qpos[key][adr + 2]), float(m.qpos0[adr + 2]))
            if not place:
                # an unmoved key: placing was off, or the frog stood on the
                # floor already (then either gives the same file; on is the default)
                data = mujoco.MjData(m)
                data.qpos[:] = m.key_qpos[key]
                mujoco.mj_forward(m, data)
                place = abs(mjcf._lowest_point_z(m, data)) < 1e-12
        return Environment(
            gravity_m_s2=float(max(0.0, -gravity[2])), friction=friction, control_step_s=control,
            substeps=substeps, place_on_ground=place,
        )

    def _head_eyes_light(self, bodies: list[Body], root: int):
        m, d = self.model, self.data
        by_name = {b.name: b for b in bodies}
        if self.addon:
            head = self.body_name[self.kept_body[int(m.site_bodyid[self._site(names.HEAD_SITE)])]]
            light = LightSource(_vec(d.site_xpos[self._site(names.LIGHT_SITE)]))
            eyes = []
            for eye in self._eye_names():
                site = self._site(names.eye_site(eye))
                body = int(m.site_bodyid[site])
                side = side_of_name(eye)
                if side == "centre":
                    side = "left" if d.site_xpos[site][1] > d.xpos[body][1] else "right"
                eyes.append(Eye(eye, side, self.body_name[self.kept_body[body]],
                                _vec(d.site_xpos[site]),
                                _vec(quat_multiply(d.xquat[body], m.site_quat[site]))))
            return head, eyes, light
        head = next((n for n in by_name if n.lower() == "head"), self.body_name[root])
        body = by_name[head]
        centre = np.asarray(body.position_m)
        reach = max(body.semi_axes_m)
        eyes = []
        for name, side, sign in (("eye.L", "left", 1.0), ("eye.R", "right", -1.0)):
            quat = quat_from_axis_angle((0.0, 0.0, 1.0), sign * _EYE_OUTWARD_RAD)
            eyes.append(Eye(name, side, head, _vec(centre + np.array([0, sign * 0.25 * reach, 0])),
                            _vec(quat)))
        distance = Environment().light_distance_m
        light = LightSource(_vec(centre + np.array([distance, 0.0, 0.0])))
        self.report.changed.append(
            f"eyes eye.L and eye.R added on body {head!r} and the light {distance:g} m ahead"
            " of it (the file has none; the controller reads them)")
        return head, eyes, light

    # --- a skeleton-mode file's muscle strengths ------------------------------------

    def _with_servo_strengths(self, spec: FrogSpec) -> FrogSpec:
        """Solve each muscle's U (and U B) so that every servo's torque lines
        are the file's, from the muscles' moment arms in the initial pose."""
        targets = self._servo_lines(spec)
        if not spec.muscles:
            return self._explicit_servo_caps(spec, targets)
        probe = mjcf.build_probe(spec)
        data = mujoco.MjData(probe.model)
        data.qpos[:] = probe.initial_qpos
        mujoco.mj_forward(probe.model, data)
        arms = mjcf.tendon_jacobian(probe.model, data)
        rows_u, rows_ub, want_u, want_ub = [], [], [], []
        for joint in spec.joints:
            dof = probe.model.joint(joint.name).dofadr[0]
            (t_pos, c_pos), (t_neg, c_neg) = targets[joint.name]
            arm = np.array([arms[probe.model.tendon(mu.name).id, dof] for mu in spec.muscles])
            for sign, torque, slope in ((True, t_pos, c_pos), (False, t_neg, c_neg)):
                # an arm about a joint the muscle does not cross is rounding noise
                pulls = np.where(((arm < 0) == sign) & (np.abs(arm) > 1e-9), np.abs(arm), 0.0)
                if not pulls.any():
                    continue
                rows_u.append(pulls)
                want_u.append(torque)
                rows_ub.append(pulls * np.abs(arm))
                want_ub.append(slope)
        strengths = _positive_solution(np.array(rows_u), np.array(want_u))
        envelope = spec.servo_limit == "muscle-envelope"
        slopes = _positive_solution(np.array(rows_ub), np.array(want_ub)) if envelope \
            else strengths
        if strengths is None or slopes is None:
            self.report.changed.append(
                "the servos' strengths are not those of positive muscles: each servo keeps its"
                " torque cap, the muscles the strength of 1 N")
            return self._explicit_servo_caps(spec, targets)
        spec.muscles = [
            dataclasses.replace(mu, max_force_n=float(u),
                                viscous_b_s_per_m=float(ub / u) if envelope
                                else mu.viscous_b_s_per_m)
            for mu, u, ub in zip(spec.muscles, strengths, slopes, strict=True)
        ]
        self.report.changed.append(
            "the file is a skeleton-mode export: it holds servos, not muscle strengths; each"
            " muscle's U" + (" and B" if envelope else "") + " is solved to give the same servos"
            " (K is the presets' rule)")
        return spec

    def _servo_lines(self, spec: FrogSpec) -> dict[str, tuple[tuple[float, float], ...]]:
        """Per joint, ((T+, c+), (T-, c-)) as the file's servo (and limiters) say."""
        m = self.model
        lines = {}
        for joint in spec.joints:
            (act,) = self._servo_joints.get(joint.name, (-1,))
            if spec.servo_limit == "muscle-envelope":
                servo = m.actuator(joint.name)
                kp, kv = -servo.biasprm[1], -servo.biasprm[2]
                mid = servo.biasprm[0] / kp
                plus = m.actuator(joint.name + names.POSITIVE_LIMIT_SUFFIX).biasprm
                minus = m.actuator(joint.name + names.NEGATIVE_LIMIT_SUFFIX).biasprm
                lines[joint.name] = ((plus[0] + kp * mid, kv - plus[2]),
                                     (-(minus[0] + kp * mid), kv - minus[2]))
            else:
                low, high = m.actuator_forcerange[act]
                lines[joint.name] = ((float(high), 0.0), (float(-low), 0.0))
        return lines

    def _explicit_servo_caps(self, spec, targets) -> FrogSpec:
        spec.joints = [
            dataclasses.replace(j, servo_max_torque_nm=float(max(targets[j.name][0][0],
                                                                  targets[j.name][1][0])))
            for j in spec.joints
        ]
        return spec


def _positive_solution(rows: np.ndarray, wanted: np.ndarray) -> np.ndarray | None:
    """x > 0 with rows @ x == wanted (to rounding), or None: each muscle's
    share of its joints' torques when each gives its equations alone (the
    mean of wanted / the row's sum), moved by the least change that meets all
    equations. A muscle in no equation keeps the mean share."""
    if rows.size == 0:
        return None
    alone = np.where(rows > 0, (wanted / rows.sum(axis=1))[:, None], np.nan)
    counted = (rows > 0).sum(axis=0)
    prior = np.where(counted > 0, np.nansum(alone, axis=0) / np.maximum(counted, 1),
                     np.nanmean(alone))
    solution = prior + np.linalg.pinv(rows) @ (wanted - rows @ prior)
    residual = np.abs(rows @ solution - wanted)
    if solution.min() <= 0 or residual.max() > 1e-12 * max(1.0, np.abs(wanted).max()):
        return None
    return solution
