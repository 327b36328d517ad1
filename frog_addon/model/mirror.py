"""Left/right mirror images of model elements, through the sagittal plane
y = 0, with Blender's .L/.R names swapped. Used by the presets and by the
Blender `frog.mirror` operator. Rotation axes mirror as pseudovectors, so a
joint and its mirror image turned by the same angle move as mirror images.

An image is its element with each field of SIDED mirrored as SIDED says (a
list of points or wraps element by element); every other field, one without
a side (a mass, a range, a strength), is carried as it is.
"""

from __future__ import annotations

from dataclasses import fields, replace

from .geometry import mirror_axis, mirror_point, mirror_quat
from .spec import Body, Eye, HingeJoint, VirtualMuscle, mirror_name


def mirror_side(side: str) -> str:
    return {"left": "right", "right": "left"}.get(side, side)


def mirrored(element):
    """The mirror image of a body, joint, muscle, eye, muscle point or wrap."""
    return replace(element, **{
        f.name: SIDED[f.name](getattr(element, f.name))
        for f in fields(element) if f.name in SIDED
    })


def _each(elements):
    return [mirrored(e) for e in elements]


# The fields of the model's elements that have a side, by name, and how each
# mirrors: names (the element's own and those it refers to), world positions,
# orientations and rotation axes.
SIDED = {
    "name": mirror_name,
    "parent": mirror_name,
    "child": mirror_name,
    "body": mirror_name,
    "joint": mirror_name,
    "welded_to": lambda name: mirror_name(name) if name else None,
    "side": mirror_side,
    "position_m": mirror_point,
    "anchor_m": mirror_point,
    "side_point_m": mirror_point,
    "quaternion": mirror_quat,
    "axis": mirror_axis,
    "path": _each,
    "wraps": _each,
}


def mirror_body(body: Body) -> Body:
    return mirrored(body)


def mirror_joint(joint: HingeJoint) -> HingeJoint:
    return mirrored(joint)


def mirror_muscle(muscle: VirtualMuscle) -> VirtualMuscle:
    return mirrored(muscle)


def mirror_eye(eye: Eye) -> Eye:
    return mirrored(eye)
