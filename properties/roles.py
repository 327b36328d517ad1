"""What each object is to the frog: ``Object.frog`` (a PropertyGroup).

An object's ``frog.role`` says what it stands for, and the fields of that role
hold its parameters:

- BODY: a mesh; the ellipsoid fitted to its dimensions (its bounding box,
  scaled) is the rigid body. Mass, or density when no mass is set; optionally
  welded (rigidly fixed) to another body.
- JOINT: an empty at the hinge's anchor; one of its local axes is the hinge
  axis. Parent and child bodies, range and initial angle (radians inside,
  degrees in the UI through Blender's angle unit), passive stiffness/damping.
- MUSCLE: a poly curve through its attachment points, in order (origin, via
  points, insertion), each point hooked to its point object; K, B, U, natural
  length, maximum pull, passive tendon, side.
- POINT: an empty fixed in a body (parented to it): a muscle's attachment or
  via point.
- EYE: an empty on the head; its local x looks, y is its left, z its up.
- LIGHT: the light the frog is drawn to.
- WRAP: an empty fixed in a joint's parent body: a wrapping cylinder on that
  joint's axis (radius `wrap_radius`) that a muscle passes around on the
  empty's side; the muscle lists it in `wraps`.

Lengths are in the scene's units (Blender scales them by the scene's unit
scale); the adapter converts them to metres. Limits are soft (UI sliders
only): a value from a script or a JSON file is kept as it is and validation
names it, rather than Blender clamping it silently.
"""

import bpy
from bpy.props import (
    BoolProperty,
    CollectionProperty,
    EnumProperty,
    IntProperty,
    PointerProperty,
)

from ..frog_addon.model.spec import Body, HingeJoint, VirtualMuscle, WrapCylinder
from .from_schema import angle_property, float_property, unset_is_zero_property
from .registration import pointer_registration

ROLE_ITEMS = (
    ("NONE", "None", "Not part of the frog"),
    ("BODY", "Body", "A rigid body: the ellipsoid fitted to this mesh's dimensions"),
    ("JOINT", "Joint", "A hinge joint between two bodies, at this empty, about one of its axes"),
    ("MUSCLE", "Muscle", "A virtual muscle along this curve's points"),
    ("POINT", "Point", "A muscle's attachment or via point, fixed in a body"),
    ("EYE", "Eye", "A light sensor on the head"),
    ("LIGHT", "Light", "The light source the frog moves towards"),
    ("WRAP", "Wrap", "A wrapping cylinder on a joint's axis; muscles pass it on this empty's side"),
)

SIDE_ITEMS = (
    ("left", "Left", "On the frog's left (names end in .L)"),
    ("right", "Right", "On the frog's right (names end in .R)"),
    ("centre", "Centre", "On the midline"),
)

AXIS_ITEMS = (
    ("X", "X", "The empty's local X axis"),
    ("Y", "Y", "The empty's local Y axis"),
    ("Z", "Z", "The empty's local Z axis"),
)

ACTION_ITEMS = (
    ("AGONIST", "Agonist", "Drives the motion (an extensor, for a jump)"),
    ("ANTAGONIST", "Antagonist", "Opposes the agonist (a flexor)"),
)


def object_pointer(label: str, poll, description: str):
    """A PointerProperty to an object that `poll(self, obj)` accepts."""
    return PointerProperty(name=label, type=bpy.types.Object, poll=poll, description=description)


def is_body(_self, obj):
    return obj.frog.role == "BODY"


def _is_point(_self, obj):
    return obj.type == "EMPTY" and obj.frog.role in ("NONE", "POINT")


def _is_wrap(_self, obj):
    return obj.type == "EMPTY" and obj.frog.role in ("NONE", "WRAP")


def _is_joint(_self, obj):
    return obj.frog.role == "JOINT"


class FrogMusclePoint(bpy.types.PropertyGroup):
    """One point of a muscle's path, in order."""

    point: object_pointer(
        "Point", _is_point, "The point object (an empty fixed in a body) the muscle passes through")


class FrogMuscleWrap(bpy.types.PropertyGroup):
    """One wrapping cylinder of a muscle."""

    wrap: object_pointer(
        "Wrap", _is_wrap, "The wrap object (an empty on the side the muscle passes the cylinder)")


class FrogObjectProperties(bpy.types.PropertyGroup):
    role: EnumProperty(name="Role", items=ROLE_ITEMS, default="NONE",
                       description="What this object is to the frog")
    order: IntProperty(
        name="Order", default=0, min=0,
        description="Position of this element in the model (keeps exports in a stable order)",
    )
    # --- body
    use_mass: BoolProperty(
        name="Set Mass", default=False,
        description="Give the mass directly; otherwise it is volume times density",
    )
    # used with Set Mass; the core's None is Set Mass off
    mass: float_property(Body, "mass_kg", unit="MASS", precision=4)
    density: float_property(Body, "density_kg_m3", precision=1)
    welded_to: object_pointer(
        "Welded To", is_body, "Fix this body rigidly to another body instead of joining it by"
        " a hinge")
    # --- joint
    parent_body: object_pointer("Parent", is_body, "The body nearer the torso")
    child_body: object_pointer("Child", is_body, "The body the hinge turns")
    axis: EnumProperty(name="Axis", items=AXIS_ITEMS, default="Z",
                       description="Which of the empty's local axes is the hinge axis")
    range_min: angle_property(HingeJoint, "range_rad", end=0)
    range_max: angle_property(HingeJoint, "range_rad", end=1)
    initial_angle: angle_property(HingeJoint, "initial_angle_rad")
    stiffness: float_property(HingeJoint, "stiffness_nm_per_rad", precision=4)
    damping: float_property(HingeJoint, "damping_nms_per_rad", precision=4)
    servo_torque: unset_is_zero_property(
        HingeJoint, "servo_max_torque_nm", "what the crossing muscles can exert", precision=3)
    # --- muscle
    points: CollectionProperty(type=FrogMusclePoint, name="Points")
    wraps: CollectionProperty(type=FrogMuscleWrap, name="Wrapping Cylinders")
    side: EnumProperty(name="Side", items=SIDE_ITEMS, default="centre",
                       description="Which side of the frog the element is on")
    action: EnumProperty(name="Action", items=ACTION_ITEMS, default="AGONIST",
                         description="Agonist or antagonist, for colouring")
    # a new muscle starts with the paper's K, B and U (their records' start)
    elastic_k: float_property(VirtualMuscle, "elastic_k_per_m", precision=3)
    viscous_b: float_property(VirtualMuscle, "viscous_b_s_per_m", precision=3)
    max_force: float_property(VirtualMuscle, "max_force_n", precision=2)
    natural_length: unset_is_zero_property(
        VirtualMuscle, "natural_length_m", "the path's length in the initial pose",
        unit="LENGTH", precision=4)
    max_pull: unset_is_zero_property(VirtualMuscle, "max_pull_n", "2 U", precision=2)
    tendon_stiffness: float_property(VirtualMuscle, "tendon_stiffness_n_per_m", precision=2)
    tendon_damping: float_property(VirtualMuscle, "tendon_damping_ns_per_m", precision=3)
    # --- point and eye
    body: object_pointer("Body", is_body, "The body this point or eye is fixed in")
    # --- wrap
    joint: object_pointer("Joint", _is_joint, "The joint on whose axis the cylinder lies")
    wrap_radius: float_property(WrapCylinder, "radius_m", unit="LENGTH", precision=4)


classes = (FrogMusclePoint, FrogMuscleWrap, FrogObjectProperties)

register, unregister = pointer_registration(
    classes, "Object", "frog", lambda: PointerProperty(type=FrogObjectProperties))
