"""Write the core's model into the Blender scene: the one way out.

    objects = build_frog(context, spec)       # every element as an editable object
    write_body(obj, body, scale)              # or update one element in place

Bodies become meshes (a unit sphere scaled to the semi-axes), joints and
points empties, muscles poly curves whose points are hooked to their point
empties (so they follow the bodies), eyes empties parented to the head, the
light a point lamp. `build_frog` checks every name first and creates nothing
if one is taken, so a failure leaves the file as it was.
"""

import bmesh
import bpy
import mathutils

from ..frog_addon.model import FrogSpec
from .blender_to_core import AXIS_VECTORS, metres_per_unit

BODY_COLOUR = (0.45, 0.65, 0.3, 1.0)
MUSCLE_RADIUS_M = 0.0015
POINT_SIZE_M = 0.004


class NameTaken(Exception):
    """An object of that name exists already; Blender would rename ours."""


def point_name(muscle_name: str, index: int) -> str:
    return f"{muscle_name}:p{index}"


def element_object_names(spec: FrogSpec) -> list[str]:
    names = [b.name for b in spec.bodies] + [j.name for j in spec.joints]
    for muscle in spec.muscles:
        names.append(muscle.name)
        names += [point_name(muscle.name, i) for i in range(len(muscle.path))]
    names += [e.name for e in spec.eyes]
    if spec.light is not None:
        names.append("frog_light")
    return names


def check_names_free(spec: FrogSpec) -> None:
    taken = [name for name in element_object_names(spec) if name in bpy.data.objects]
    if taken:
        shown = ", ".join(taken[:5]) + (" ..." if len(taken) > 5 else "")
        raise NameTaken(
            f"{len(taken)} object name(s) of the model are taken in this file ({shown});"
            " delete or rename those objects, or use a new file"
        )


def _unit_sphere_mesh(name: str):
    mesh = bpy.data.meshes.new(name)
    bm = bmesh.new()
    bmesh.ops.create_uvsphere(bm, u_segments=24, v_segments=12, radius=1.0)
    bm.to_mesh(mesh)
    bm.free()
    for polygon in mesh.polygons:
        polygon.use_smooth = True
    return mesh


def _link(context, obj, collection):
    (collection or context.scene.collection).objects.link(obj)


def write_body(obj, body, scale):
    unit = 1.0 / scale
    obj.rotation_mode = "QUATERNION"
    obj.location = mathutils.Vector(body.position_m) * unit
    obj.rotation_quaternion = mathutils.Quaternion(body.quaternion)
    obj.scale = [a * unit for a in body.semi_axes_m]
    props = obj.frog
    props.role = "BODY"
    props.use_mass = body.mass_kg is not None
    if body.mass_kg is not None:
        props.mass = body.mass_kg
    props.density = body.density_kg_m3


def new_body(context, body, scale, collection=None):
    obj = bpy.data.objects.new(body.name, _unit_sphere_mesh(body.name))
    obj.color = BODY_COLOUR
    _link(context, obj, collection)
    write_body(obj, body, scale)
    return obj


def axis_rotation(axis_world, local_axis="Z"):
    """A rotation that takes the empty's local axis onto the world axis."""
    return AXIS_VECTORS[local_axis].rotation_difference(mathutils.Vector(axis_world).normalized())


def write_joint(obj, joint, scale, objects):
    obj.rotation_mode = "QUATERNION"
    obj.location = mathutils.Vector(joint.anchor_m) / scale
    obj.rotation_quaternion = axis_rotation(joint.axis, "Z")
    props = obj.frog
    props.role = "JOINT"
    props.axis = "Z"
    props.parent_body = objects.get(joint.parent)
    props.child_body = objects.get(joint.child)
    props.range_min, props.range_max = joint.range_rad
    props.initial_angle = joint.initial_angle_rad
    props.stiffness = joint.stiffness_nm_per_rad
    props.damping = joint.damping_nms_per_rad
    props.servo_torque = joint.servo_max_torque_nm or 0.0


def new_empty(context, name, display, size, collection=None):
    obj = bpy.data.objects.new(name, None)
    obj.empty_display_type = display
    obj.empty_display_size = size
    _link(context, obj, collection)
    return obj


def new_joint(context, joint, scale, objects, collection=None):
    obj = new_empty(context, joint.name, "SINGLE_ARROW", 0.03 / scale, collection)
    write_joint(obj, joint, scale, objects)
    return obj


def place(obj, world_matrix, body=None):
    """Put `obj` at `world_matrix`, fixed in `body` if given (parented, the
    parent's current transform cancelled so the object stays where it is).
    The body's matrix_world must be up to date."""
    if body is not None:
        obj.parent = body
        obj.matrix_parent_inverse = body.matrix_world.inverted()
        obj.frog.body = body
    obj.matrix_basis = world_matrix


def new_point(context, name, body_obj, position_m, scale, collection=None):
    obj = new_empty(context, name, "SPHERE", POINT_SIZE_M / scale, collection)
    obj.frog.role = "POINT"
    place(obj, mathutils.Matrix.Translation(mathutils.Vector(position_m) / scale), body_obj)
    return obj


def new_muscle_curve(context, name, point_objects, positions, collection=None):
    """A poly curve through the point objects (now at `positions`, scene
    units), each curve point hooked to its point object so that the curve
    follows the bodies."""
    curve = bpy.data.curves.new(name, "CURVE")
    curve.dimensions = "3D"
    curve.bevel_depth = MUSCLE_RADIUS_M / metres_per_unit(context.scene)
    spline = curve.splines.new("POLY")
    spline.points.add(len(point_objects) - 1)
    for curve_point, position in zip(spline.points, positions, strict=False):
        curve_point.co = (*position, 1.0)
    obj = bpy.data.objects.new(name, curve)
    obj.color = (0.8, 0.15, 0.15, 1.0)
    _link(context, obj, collection)
    for index, (point, position) in enumerate(zip(point_objects, positions, strict=False)):
        hook = obj.modifiers.new(f"hook {index}", "HOOK")
        hook.object = point
        hook.vertex_indices_set([index])
        hook.matrix_inverse = mathutils.Matrix.Translation(position).inverted()
        hook.center = position
    obj.frog.role = "MUSCLE"
    for point in point_objects:
        obj.frog.points.add().point = point
    return obj


def write_muscle_properties(obj, muscle, scale):
    props = obj.frog
    props.side = muscle.side
    props.action = "ANTAGONIST" if "flexor" in muscle.name else "AGONIST"
    props.elastic_k = muscle.elastic_k_per_m
    props.viscous_b = muscle.viscous_b_s_per_m
    props.max_force = muscle.max_force_n
    props.natural_length = (muscle.natural_length_m or 0.0) / scale
    props.max_pull = muscle.max_pull_n or 0.0
    props.tendon_stiffness = muscle.tendon_stiffness_n_per_m
    props.tendon_damping = muscle.tendon_damping_ns_per_m


def new_muscle(context, muscle, scale, objects, collection=None):
    points = [
        new_point(
            context, point_name(muscle.name, i), objects.get(p.body), p.position_m, scale,
            collection,
        )
        for i, p in enumerate(muscle.path)
    ]
    positions = [mathutils.Vector(p.position_m) / scale for p in muscle.path]
    obj = new_muscle_curve(context, muscle.name, points, positions, collection)
    write_muscle_properties(obj, muscle, scale)
    return obj


def new_eye(context, eye, scale, objects, collection=None):
    obj = new_empty(context, eye.name, "ARROWS", 0.01 / scale, collection)
    write_eye(obj, eye, scale, objects)
    return obj


def write_eye(obj, eye, scale, objects):
    obj.rotation_mode = "QUATERNION"
    obj.frog.role = "EYE"
    obj.frog.side = eye.side
    world = mathutils.Matrix.LocRotScale(
        mathutils.Vector(eye.position_m) / scale, mathutils.Quaternion(eye.quaternion), None
    )
    place(obj, world, objects.get(eye.body))


def new_light(context, position_m, scale, collection=None):
    lamp = bpy.data.lights.new("frog_light", "POINT")
    lamp.energy = 200.0
    obj = bpy.data.objects.new("frog_light", lamp)
    _link(context, obj, collection)
    obj.location = mathutils.Vector(position_m) / scale
    obj.frog.role = "LIGHT"
    return obj


def write_environment(settings, spec: FrogSpec):
    env, source = settings.environment, spec.environment
    env.gravity = source.gravity_m_s2
    env.friction = source.friction
    env.control_rate = 1.0 / source.control_step_s
    env.episode_steps = source.episode_steps
    env.substeps = source.substeps
    env.light_distance = source.light_distance_m
    env.place_on_ground = source.place_on_ground
    settings.control_mode = spec.control_mode
    settings.symmetric = spec.symmetric
    settings.model_name = spec.name


def build_frog(context, spec: FrogSpec, collection_name=None):
    """Every element of `spec` as objects in a new collection of the scene.
    Raises NameTaken (creating nothing) if a name is in use."""
    check_names_free(spec)
    scale = metres_per_unit(context.scene)
    collection = bpy.data.collections.new(collection_name or spec.name or "Frog")
    context.scene.collection.children.link(collection)
    objects = {}
    order = 0

    def ordered(obj):
        nonlocal order
        obj.frog.order = order
        order += 1
        return obj

    for body in spec.bodies:
        objects[body.name] = ordered(new_body(context, body, scale, collection))
    for body in spec.bodies:
        if body.welded_to:
            objects[body.name].frog.welded_to = objects[body.welded_to]
    context.view_layer.update()
    for joint in spec.joints:
        objects[joint.name] = ordered(new_joint(context, joint, scale, objects, collection))
    for muscle in spec.muscles:
        objects[muscle.name] = ordered(new_muscle(context, muscle, scale, objects, collection))
    for eye in spec.eyes:
        objects[eye.name] = ordered(new_eye(context, eye, scale, objects, collection))
    if spec.light is not None:
        objects["frog_light"] = new_light(context, spec.light.position_m, scale, collection)
    settings = context.scene.frog_jump
    write_environment(settings, spec)
    settings.head = objects.get(spec.head_body)
    context.view_layer.update()
    return objects
