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

Here the file is read and checked; `reader.Reader` turns the compiled model
into the spec, one module per job: `bodies`, `joints`, `muscles`,
`actuators`, `world` (floor, physics, scene, senses), `servos` (a
skeleton-mode file's muscle strengths), on the state of `state`; `report`
holds the error and the report.
"""

from __future__ import annotations

import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco

from ...model.spec import FrogSpec
from ...model.validation import errors, validate
from .. import mjcf
from .reader import Reader
from .report import ImportReport, MJCFImportError, SceneCamera, SceneLight

__all__ = ["ImportReport", "MJCFImportError", "SceneCamera", "SceneLight", "import_mjcf"]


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
    spec = Reader(model, mj_spec, report, path.stem).read()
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
