"""Left/right mirror images of model elements, through the sagittal plane
y = 0, with Blender's .L/.R names swapped. Used by the presets and by the
Blender `frog.mirror` operator. Rotation axes mirror as pseudovectors, so a
joint and its mirror image turned by the same angle move as mirror images.
Each image is its element with only the sided fields replaced, so that a
field without a side (a mass, a range, a strength) is carried as it is.
"""

from __future__ import annotations

from dataclasses import replace

from .geometry import mirror_axis, mirror_point, mirror_quat
from .spec import AttachmentPoint, Body, Eye, HingeJoint, VirtualMuscle, WrapCylinder, mirror_name


def mirror_side(side: str) -> str:
    return {"left": "right", "right": "left"}.get(side, side)


def mirror_body(body: Body) -> Body:
    return replace(
        body,
        name=mirror_name(body.name),
        position_m=mirror_point(body.position_m),
        quaternion=mirror_quat(body.quaternion),
        welded_to=mirror_name(body.welded_to) if body.welded_to else None,
    )


def mirror_joint(joint: HingeJoint) -> HingeJoint:
    return replace(
        joint,
        name=mirror_name(joint.name),
        parent=mirror_name(joint.parent),
        child=mirror_name(joint.child),
        anchor_m=mirror_point(joint.anchor_m),
        axis=mirror_axis(joint.axis),
    )


def mirror_muscle(muscle: VirtualMuscle) -> VirtualMuscle:
    return replace(
        muscle,
        name=mirror_name(muscle.name),
        side=mirror_side(muscle.side),
        path=[
            AttachmentPoint(mirror_name(p.body), mirror_point(p.position_m)) for p in muscle.path
        ],
        wraps=[
            WrapCylinder(mirror_name(w.joint), w.radius_m, mirror_point(w.side_point_m))
            for w in muscle.wraps
        ],
    )


def mirror_eye(eye: Eye) -> Eye:
    return replace(
        eye,
        name=mirror_name(eye.name),
        side=mirror_side(eye.side),
        body=mirror_name(eye.body),
        position_m=mirror_point(eye.position_m),
        quaternion=mirror_quat(eye.quaternion),
    )
