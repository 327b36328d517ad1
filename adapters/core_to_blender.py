"""Write the core's model into the Blender scene: the one way out.

    objects = build_frog(context, spec)       # every element as an editable object
    write_body(obj, body, scale)              # or update one element in place

Bodies become meshes (a unit sphere scaled to the semi-axes), joints and
points empties, muscles poly curves whose points are hooked to their point
empties (so they follow the bodies), eyes empties parented to the head, the
light a point lamp. `build_frog` checks every name first and creates nothing
if one is taken, so a failure leaves the file as it was.
"""

import math

import bmesh
import bpy
import mathutils
import numpy as np

from ..frog_addon.model.geometry import quat_multiply, rotate_each
from ..frog_addon.model.spec import FrogSpec
from .blender_to_core import AXIS_VECTORS, REST_MATRIX_KEY, metres_per_unit, rest_matrix

BODY_COLOUR = (0.45, 0.65, 0.3, 1.0)
MUSCLE_RADIUS_M = 0.0015
POINT_SIZE_M = 0.004


class NameTaken(Exception):
    """An object of that name exists already; Blender would rename ours."""


def point_name(muscle_name: str, index: int) -> str:
    return f"{muscle_name}:p{index}"


def wrap_name(muscle_name: str, index: int) -> str:
    return f"{muscle_name}:wrap{index}"


def element_object_names(spec: FrogSpec, light_name="frog_light") -> list[str]:
    names = [b.name for b in spec.bodies] + [j.name for j in spec.joints]
    for muscle in spec.muscles:
        names.append(muscle.name)
        names += [point_name(muscle.name, i) for i in range(len(muscle.path))]
        names += [wrap_name(muscle.name, i) for i in range(len(muscle.wraps))]
    names += [e.name for e in spec.eyes]
    if spec.light is not None:
        names.append(light_name)
    return names


def check_names_free(spec: FrogSpec, light_name="frog_light") -> None:
    taken = [name for name in element_object_names(spec, light_name) if name in bpy.data.objects]
    if taken:
        shown = ", ".join(taken[:5]) + (" ..." if len(taken) > 5 else "")
        raise NameTaken(
            f"{len(taken)} object name(s) of the model are taken in this file ({shown});"
            " delete or rename those objects, or use a new file"
        )


def unit_sphere_mesh(name: str):
    """A smooth UV sphere of radius 1: a body's mesh, scaled to its semi-axes."""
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
    obj = bpy.data.objects.new(body.name, unit_sphere_mesh(body.name))
    obj.color = BODY_COLOUR
    _link(context, obj, collection)
    write_body(obj, body, scale)
    return obj


def axis_rotation(axis_world, local_axis="Z"):
    """A rotation that takes the empty's local axis onto the world axis."""
    return AXIS_VECTORS[local_axis].rotation_difference(mathutils.Vector(axis_world).normalized())


def write_joint(obj, joint, scale, objects):
    obj.parent = None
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
    obj.matrix_basis = mathutils.Matrix.LocRotScale(obj.location, obj.rotation_quaternion, None)
    follow_parent_body(obj)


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


def follow_parent_body(joint_obj):
    """Parent a joint's empty to its parent body (keeping where it is), so
    that it moves with the baked motion."""
    parent = joint_obj.frog.parent_body
    if parent is None or joint_obj.parent is parent:
        return
    place(joint_obj, rest_matrix(joint_obj), parent, record=False)


def place(obj, world_matrix, body=None, record=True):
    """Put `obj` at `world_matrix` (in the modelled pose), fixed in `body` if
    given: parented, the parent's modelled pose cancelled, so that it stays
    there and follows the body's baked motion. The body's matrix must be up
    to date (view_layer.update() after moving it)."""
    if body is not None:
        obj.parent = body
        obj.matrix_parent_inverse = rest_matrix(body).inverted()
        if record:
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
    for index, wrap in enumerate(muscle.wraps):
        add_wrap(context, obj, wrap_name(muscle.name, index), wrap, scale, objects, collection)
    return obj


def add_wrap(context, muscle_obj, name, wrap, scale, objects, collection=None):
    """The wrap as an empty at its side point, fixed in its joint's parent
    body, listed in the muscle's wraps."""
    joint_obj = objects.get(wrap.joint)
    body = joint_obj.frog.parent_body if joint_obj else None
    obj = new_empty(context, name, "PLAIN_AXES", 2 * POINT_SIZE_M / scale, collection)
    obj.frog.role = "WRAP"
    obj.frog.joint = joint_obj
    obj.frog.wrap_radius = wrap.radius_m / scale
    place(obj, mathutils.Matrix.Translation(mathutils.Vector(wrap.side_point_m) / scale), body)
    muscle_obj.frog.wraps.add().wrap = obj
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


def new_light(context, position_m, scale, collection=None, name="frog_light"):
    lamp = bpy.data.lights.new(name, "POINT")
    lamp.energy = 200.0
    obj = bpy.data.objects.new(name, lamp)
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
    env.substeps = source.substeps or 0
    env.light_distance = source.light_distance_m
    env.place_on_ground = source.place_on_ground
    settings.control_mode = spec.control_mode
    settings.symmetric = spec.symmetric
    settings.servo_limit = spec.servo_limit
    settings.model_name = spec.name


def new_scene(name):
    """A new, empty scene called `name`; an earlier scene of that name is
    removed first, with its objects."""
    old = bpy.data.scenes.get(name)
    if old is not None:
        for obj in list(old.objects):
            bpy.data.objects.remove(obj)
        bpy.data.scenes.remove(old)
    return bpy.data.scenes.new(name)


def build_frog(context, spec: FrogSpec, collection_name=None, light_name="frog_light"):
    """Every element of `spec` as objects in a new collection of the scene.
    Raises NameTaken (creating nothing) if a name is in use."""
    check_names_free(spec, light_name)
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
        objects[light_name] = new_light(context, spec.light.position_m, scale, collection,
                                        light_name)
    settings = context.scene.frog_jump
    write_environment(settings, spec)
    settings.head = objects.get(spec.head_body)
    context.view_layer.update()
    return objects


# --- baking a trajectory ------------------------------------------------------

BAKE_PREFIX = "frog_bake:"
HEAD_PATH_NAME = "frog_head_path"
HEAD_PATH_MARK = "frog_head_path"  # custom property marking a baked head path
ACTIVATION_KEY = "frog_activation"
LINEAR = 1  # index of LINEAR in Keyframe.interpolation's items (CONSTANT, LINEAR, BEZIER, ...)


class BakeError(Exception):
    """The trajectory cannot be baked into this scene; the message says why."""


def object_fcurves(obj, action_name):
    """The action `action_name` on `obj`, emptied, and the F-curve collection
    to fill: through the action's slot and channelbag (Blender 4.4+ layered
    actions; 5.0 has no Action.fcurves). An action of that name is reused,
    not removed and made anew: removing and creating actions with no undo
    step between crashes Blender's undo (docs/blender.md#undo), and a live
    preview re-bakes without an undo step of its own."""
    animation = obj.animation_data or obj.animation_data_create()
    action = bpy.data.actions.get(action_name)
    if action is None:
        action = bpy.data.actions.new(action_name)
    if animation.action != action:
        animation.action = action
    if not hasattr(action, "slots"):  # before 4.4: a plain action
        action.fcurves.clear()
        return action.fcurves
    slot = animation.action_slot
    if slot is None:
        slot = next((s for s in action.slots if s.target_id_type == "OBJECT"), None)
        slot = slot or action.slots.new(id_type="OBJECT", name=obj.name)
        animation.action_slot = slot
    layer = action.layers[0] if action.layers else action.layers.new("Layer")
    strip = layer.strips[0] if layer.strips else layer.strips.new(type="KEYFRAME")
    fcurves = strip.channelbag(slot, ensure=True).fcurves
    fcurves.clear()
    return fcurves


def fill_fcurve(fcurves, data_path, index, frames, values):
    curve = fcurves.new(data_path, index=index)
    points = curve.keyframe_points
    points.add(len(frames))
    # keyframe co is stored as single precision: hand over a matching buffer
    coordinates = np.empty(2 * len(frames), dtype=np.float32)
    coordinates[0::2] = frames
    coordinates[1::2] = values
    points.foreach_set("co", coordinates)
    points.foreach_set("interpolation", np.full(len(frames), LINEAR, dtype=np.int32))
    # no curve.update(): the keys arrive sorted and linear, with no handles to fit
    return curve


def frame_times(trajectory, scene, fps_mode):
    """Scene frames and the matching trajectory times (s)."""
    duration = float(trajectory.time_s[-1])
    if fps_mode == "SET_60":
        scene.render.fps, scene.render.fps_base = round(1.0 / trajectory.control_step_s), 1.0
        times = [float(t) for t in trajectory.time_s]
    else:
        fps = scene.render.fps / scene.render.fps_base
        count = int(math.floor(duration * fps + 1e-9)) + 1
        times = [i / fps for i in range(count)]
    frames = [float(scene.frame_start + i) for i in range(len(times))]
    return frames, times


def sample(times_source, values, times):
    """Linear interpolation of (F, ...) values at `times` (exact at samples)."""
    values = np.asarray(values, dtype=float)
    flat = values.reshape(len(times_source), -1)
    columns = [np.interp(times, times_source, flat[:, c]) for c in range(flat.shape[1])]
    return np.stack(columns, axis=1).reshape((len(times),) + values.shape[1:])


def object_motion(body, rest, positions_m, quaternions, scale):
    """The object's location (scene units) and rotation at every frame: the
    body's rigid motion from its modelled frame, applied to the object's
    modelled transform (so a mesh whose box is off its origin moves right).
    Quaternions keep the sign nearest the previous frame's, so that
    interpolating between keys never spins the long way round."""
    rest_location, rest_rotation, _ = rest.decompose()
    q_body = np.asarray(body.quaternion, float)
    q_body /= np.linalg.norm(q_body)
    q_inverse = q_body * np.array([1.0, -1.0, -1.0, -1.0])
    offset = np.asarray(rest_location, float) * scale - np.asarray(body.position_m, float)
    offset_in_body = rotate_each(q_inverse[None], offset)[0]
    q = quaternions / np.linalg.norm(quaternions, axis=1, keepdims=True)
    locations = (positions_m + rotate_each(q, offset_in_body)) / scale
    relative = quat_multiply(q, q_inverse[None])
    rotations = quat_multiply(relative, np.asarray(rest_rotation, float)[None])
    same_side = np.sign(np.sum(rotations[1:] * rotations[:-1], axis=1))
    same_side[same_side == 0] = 1.0
    flips = np.concatenate([[1.0], np.cumprod(same_side)])
    return locations, rotations * flips[:, None]


def bake_trajectory(context, trajectory, run_spec, fps_mode="SET_60",
                    head_path_name=HEAD_PATH_NAME):
    """Keyframes for every body of `trajectory` on the scene's objects of the
    same names (location and rotation quaternion, one key per frame), muscle
    activations as a keyed property and colour, and the head's path as a
    curve. Baking again replaces the previous bake. Returns a summary."""
    steps = bake_steps(context, trajectory, run_spec, fps_mode, head_path_name)
    while True:
        try:
            next(steps)
        except StopIteration as done:
            return done.value


def bake_steps(context, trajectory, run_spec, fps_mode="SET_60", head_path_name=HEAD_PATH_NAME):
    """`bake_trajectory` one object at a time: a generator that yields after
    each object and returns the summary, so that a UI timer can bake a live
    preview in slices without freezing the interface. Everything is checked
    before the first object changes."""
    scene = context.scene
    scale = metres_per_unit(scene)
    bodies = {b.name: b for b in run_spec.bodies}
    targets = []
    for index, name in enumerate(trajectory.body_names):
        obj = scene.objects.get(name)
        if obj is None or obj.frog.role != "BODY":
            raise BakeError(f"the run's body {name!r} is not a body object of this scene")
        if obj.parent is not None:
            raise BakeError(f"body {name!r} has a parent; clear it (keep transform) to bake")
        targets.append((index, obj))
    frames, times = frame_times(trajectory, scene, fps_mode)
    source_times = np.asarray(trajectory.time_s, dtype=float)
    positions = sample(source_times, trajectory.body_position_m, times)
    quaternions = sample(source_times, trajectory.body_quaternion_wxyz, times)
    for index, obj in targets:
        rest = rest_matrix(obj)
        if obj.get(REST_MATRIX_KEY) is None:
            obj[REST_MATRIX_KEY] = [x for row in rest for x in row]
        locations, rotations = object_motion(
            bodies[obj.name], rest, positions[:, index], quaternions[:, index], scale
        )
        obj.rotation_mode = "QUATERNION"
        fcurves = object_fcurves(obj, BAKE_PREFIX + obj.name)
        for axis in range(3):
            fill_fcurve(fcurves, "location", axis, frames, locations[:, axis])
        for axis in range(4):
            fill_fcurve(fcurves, "rotation_quaternion", axis, frames, rotations[:, axis])
        yield obj.name
    baked_muscles = 0
    if trajectory.mode == "muscle":
        activations = sample(source_times, trajectory.control, times)
        for index, name in enumerate(trajectory.actuator_names):
            obj = scene.objects.get(name)
            if obj is None or obj.frog.role != "MUSCLE":
                continue
            obj[ACTIVATION_KEY] = 0.0
            fcurves = object_fcurves(obj, BAKE_PREFIX + obj.name)
            values = [float(a) for a in activations[:, index]]
            fill_fcurve(fcurves, f'["{ACTIVATION_KEY}"]', 0, frames, values)
            rest_colour, active_colour = (0.55, 0.55, 0.55), muscle_base_colour(obj)
            for channel in range(3):
                fill_fcurve(fcurves, "color", channel, frames, [
                    rest_colour[channel] + (active_colour[channel] - rest_colour[channel]) * a
                    for a in values])
            baked_muscles += 1
            yield obj.name
    head_path = build_head_path(context, trajectory, scale, head_path_name)
    scene.frame_end = int(frames[-1])
    return {
        "bodies": len(targets),
        "muscles": baked_muscles,
        "frames": len(frames),
        "head_path": head_path.name,
    }


def muscle_base_colour(obj):
    return (0.9, 0.2, 0.15) if obj.frog.action == "AGONIST" else (0.2, 0.4, 0.95)


def head_paths(scene):
    """The scene's baked head paths (objects marked as such)."""
    return [obj for obj in scene.objects if obj.get(HEAD_PATH_MARK)]


def build_head_path(context, trajectory, scale, name=HEAD_PATH_NAME):
    """The head's path as a poly curve (the paper's Fig. 3), replacing the
    previous one of that name: its curve is refilled, not removed and made
    anew (see object_fcurves)."""
    obj = bpy.data.objects.get(name)
    if obj is not None and obj.type != "CURVE":
        bpy.data.objects.remove(obj)
        obj = None
    if obj is None:
        curve = bpy.data.curves.get(name) or bpy.data.curves.new(name, "CURVE")
        obj = bpy.data.objects.new(name, curve)
    curve = obj.data
    curve.dimensions = "3D"
    curve.bevel_depth = 0.002 / scale
    curve.splines.clear()
    spline = curve.splines.new("POLY")
    points = trajectory.head_position_m
    spline.points.add(len(points) - 1)
    flat = []
    for position in points:
        flat += [float(position[0]) / scale, float(position[1]) / scale,
                 float(position[2]) / scale, 1.0]
    spline.points.foreach_set("co", flat)
    obj[HEAD_PATH_MARK] = True
    obj["frog_fitness"] = float(trajectory.fitness)  # for the render's stamp
    obj.color = (1.0, 0.8, 0.1, 1.0)
    if obj.name not in context.scene.collection.objects:
        context.scene.collection.objects.link(obj)
    return obj


def clear_bake(context):
    """Remove every baked action and the head path; bodies go back to their
    modelled pose."""
    scene = context.scene
    removed = 0
    for obj in scene.objects:
        action_name = BAKE_PREFIX + obj.name
        if obj.animation_data is not None and obj.animation_data.action is not None:
            if obj.animation_data.action.name == action_name:
                obj.animation_data.action = None
        action = bpy.data.actions.get(action_name)
        if action is not None:
            bpy.data.actions.remove(action)
            removed += 1
        saved = obj.get(REST_MATRIX_KEY)
        if saved is not None:
            obj.matrix_basis = rest_matrix(obj)
            del obj[REST_MATRIX_KEY]
        if ACTIVATION_KEY in obj:
            del obj[ACTIVATION_KEY]
    for old in head_paths(scene):
        bpy.data.objects.remove(old)
    return removed
