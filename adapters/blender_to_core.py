"""Read the Blender scene into the core's model: the one way in.

    spec, problems = read_spec(scene)      # problems: what only the scene can tell
    problems += validation.validate(spec)  # the core checks the rest
    settings = run_settings(scene)         # the evolution settings (ValueError if refused)
    folder = run_folder(scene)             # the scene's last run, if it is a folder

Every object with a ``frog.role`` contributes its element, named as the
object is. Positions and axes come from world matrices at the current frame
(the scene is the reference pose), lengths in metres through the scene's unit
scale. Nothing here changes the scene.
"""

import math
import os

import bpy
import mathutils

from ..frog_addon.evolve.run_settings import RunSettings
from ..frog_addon.model.geometry import canonical_quat
from ..frog_addon.model.schema import setting_of
from ..frog_addon.model.spec import (
    AttachmentPoint,
    Body,
    Environment,
    Eye,
    FrogSpec,
    HingeJoint,
    LightSource,
    VirtualMuscle,
    WrapCylinder,
)
from ..frog_addon.model.validation import Problem
from ..properties.evolution import EVOLUTION_FIELDS

AXIS_VECTORS = {
    "X": mathutils.Vector((1.0, 0.0, 0.0)),
    "Y": mathutils.Vector((0.0, 1.0, 0.0)),
    "Z": mathutils.Vector((0.0, 0.0, 1.0)),
}


def run_settings(scene) -> RunSettings:
    """The RunSettings that the scene's control and evolution settings ask for;
    ValueError (from the core) names a setting the engine refuses."""
    settings = scene.frog_jump
    evolution = settings.evolution
    return RunSettings(
        mode=settings.control_mode,
        algorithm=evolution.algorithm,
        symmetric=settings.symmetric,
        n_hidden=evolution.hidden_units,
        generations=evolution.generations,
        seed=evolution.seed,
        subpop_size=evolution.subpop_size,
        trials_per_neuron=evolution.trials_per_neuron,
        stagnation_generations=evolution.stagnation,
    )


def settings_problems(scene) -> list[Problem]:
    """The scene's evolution settings that the engine would refuse, in the
    panel's words (the fields never clamp: Validate and Evolve name them);
    each bound is its setting's record's (frog_addon/model/schema.py)."""
    evolution = scene.frog_jump.evolution
    problems = []
    for attribute, (owner, field) in EVOLUTION_FIELDS.items():
        info = setting_of(owner, field)
        if info.low is None or info.algorithm not in ("", evolution.algorithm):
            continue
        value = getattr(evolution, attribute)
        if value < info.low:
            problems.append(Problem("evolution", "", f"{info.label} is {value}; make it at least"
                                    f" {info.low:g} (Evolution panel)"))
    if not problems:
        try:
            run_settings(scene)
        except ValueError as error:
            problems.append(Problem("evolution", "", f"{error} (Evolution panel)"))
    return problems


def existing_folder(path: str) -> str | None:
    """A folder setting (a Blender path: ``//`` is the .blend's folder) as an
    absolute path, or None where it is empty or names no folder."""
    folder = bpy.path.abspath(path)
    if not path or not folder or not os.path.isdir(folder):
        return None
    return folder


def run_folder(scene, chosen: str = "") -> str | None:
    """The run an operator is asked for: `chosen` if given, else the scene's
    last run (``frog_jump.evolution.run_folder``); None where it is no folder."""
    return existing_folder(chosen or scene.frog_jump.evolution.run_folder)


def metres_per_unit(scene) -> float:
    return scene.unit_settings.scale_length


def frog_objects(scene, role):
    """The scene's objects of `role`, in model order (then by name)."""
    found = [obj for obj in scene.objects if obj.frog.role == role]
    return sorted(found, key=lambda obj: (obj.frog.order, obj.name))


def _vec(vector, scale=1.0):
    return tuple(float(x) * scale for x in vector)


def _quat(quaternion):
    return canonical_quat(tuple(quaternion))


REST_MATRIX_KEY = "frog_rest_matrix"
# The largest cosine between two axes of a body's world matrix still read as
# square (single-precision matrices of rotated, scaled objects stay below 1e-5).
SHEAR_TOLERANCE = 1e-4


def rest_matrix(obj) -> mathutils.Matrix:
    """The object's world matrix in the modelled (reference) pose, whatever a
    bake animates: the matrix saved before the first bake, else the current
    one, through the parents' rest matrices. Built from matrix_basis, which
    is current as soon as it is set (matrix_world waits for a depsgraph
    update)."""
    saved = obj.get(REST_MATRIX_KEY)
    if saved is not None:
        return mathutils.Matrix([saved[0:4], saved[4:8], saved[8:12], saved[12:16]])
    if obj.parent is not None:
        return rest_matrix(obj.parent) @ obj.matrix_parent_inverse @ obj.matrix_basis
    return obj.matrix_basis.copy()


def owning_body(obj):
    """The body a point or eye is fixed in: its own setting, else the
    nearest body among its parents."""
    if obj.frog.body is not None:
        return obj.frog.body
    return parent_body(obj)


def read_body(obj, scale) -> Body:
    """The ellipsoid fitted to the object's bounding box, in world space."""
    matrix = rest_matrix(obj)
    corners = [mathutils.Vector(corner) for corner in obj.bound_box]
    centre_local = sum(corners, mathutils.Vector()) / 8.0
    half_extent = [
        0.5 * (max(c[i] for c in corners) - min(c[i] for c in corners)) for i in range(3)
    ]
    _, rotation, size = matrix.decompose()
    mirrored = matrix.to_3x3().determinant() < 0
    semi_axes = [abs(size[i]) * half_extent[i] * scale for i in range(3)]
    if mirrored:
        # a negatively scaled object has no valid ellipsoid: let validation name it
        semi_axes = [-a for a in semi_axes]
    props = obj.frog
    return Body(
        name=obj.name,
        semi_axes_m=tuple(semi_axes),
        position_m=_vec(matrix @ centre_local, scale),
        quaternion=_quat(rotation),
        mass_kg=props.mass if props.use_mass else None,
        density_kg_m3=props.density,
        welded_to=props.welded_to.name if props.welded_to else None,
    )


def joint_axis_world(obj, rest=True) -> mathutils.Vector:
    matrix = rest_matrix(obj) if rest else obj.matrix_world
    return (matrix.to_3x3() @ AXIS_VECTORS[obj.frog.axis]).normalized()


def read_joint(obj, scale) -> HingeJoint:
    props = obj.frog
    return HingeJoint(
        name=obj.name,
        parent=props.parent_body.name if props.parent_body else "",
        child=props.child_body.name if props.child_body else "",
        anchor_m=_vec(rest_matrix(obj).translation, scale),
        axis=_vec(joint_axis_world(obj)),
        range_rad=(float(props.range_min), float(props.range_max)),
        initial_angle_rad=float(props.initial_angle),
        stiffness_nm_per_rad=props.stiffness,
        damping_nms_per_rad=props.damping,
        servo_max_torque_nm=props.servo_torque or None,
    )


def muscle_point_objects(obj):
    """The muscle's point objects in path order; None for one removed from
    the file (one deleted from the scene is still there: check users_scene)."""
    return [item.point for item in obj.frog.points]


def read_muscle(obj, scale, problems) -> VirtualMuscle:
    props = obj.frog
    path = []
    for index, point in enumerate(muscle_point_objects(obj)):
        if point is None or not point.users_scene:
            # None: removed from bpy.data (or an undone add); no scene: deleted
            # with X or the outliner, kept in bpy.data by this very pointer
            what = "" if point is None else f" ({point.name})"
            problems.append(
                Problem(
                    "muscle", obj.name,
                    f"point {index + 1}{what} was deleted; undo the delete, or remove the muscle"
                    " and add it again through the points it should have",
                )
            )
            continue
        body = owning_body(point)
        position = rest_matrix(point).translation
        path.append(AttachmentPoint(body.name if body else "", _vec(position, scale)))
    wraps = []
    for index, item in enumerate(props.wraps):
        wrap = item.wrap
        if wrap is None or not wrap.users_scene:
            problems.append(Problem("muscle", obj.name, f"its wrapping cylinder {index + 1} was"
                                    " deleted; undo the delete, or add the wrap again"))
            continue
        wraps.append(
            WrapCylinder(
                joint=wrap.frog.joint.name if wrap.frog.joint else "",
                radius_m=wrap.frog.wrap_radius * scale,
                side_point_m=_vec(rest_matrix(wrap).translation, scale),
            )
        )
    return VirtualMuscle(
        name=obj.name,
        side=props.side,
        path=path,
        wraps=wraps,
        elastic_k_per_m=props.elastic_k,
        viscous_b_s_per_m=props.viscous_b,
        max_force_n=props.max_force,
        natural_length_m=props.natural_length * scale or None,
        max_pull_n=props.max_pull or None,
        tendon_stiffness_n_per_m=props.tendon_stiffness,
        tendon_damping_ns_per_m=props.tendon_damping,
    )


def read_eye(obj, scale) -> Eye:
    body = owning_body(obj)
    matrix = rest_matrix(obj)
    _, rotation, _ = matrix.decompose()
    return Eye(
        name=obj.name,
        side=obj.frog.side,
        body=body.name if body else "",
        position_m=_vec(matrix.translation, scale),
        quaternion=_quat(rotation),
    )


def read_environment(settings) -> Environment:
    env = settings.environment
    return Environment(
        gravity_m_s2=env.gravity,
        friction=env.friction,
        control_step_s=1.0 / env.control_rate if env.control_rate > 0 else math.nan,
        episode_steps=env.episode_steps,
        substeps=env.substeps or None,
        light_distance_m=env.light_distance,
        place_on_ground=env.place_on_ground,
    )


def scene_problems(scene, bodies, muscles, eyes, lights):
    """What the scene shows but a FrogSpec cannot: a body under a parent
    (only its own transform is baked) or with a sheared matrix (no ellipsoid
    is what the scene shows), a muscle point that is no point object or is
    parented to another body than its Body field, a light that moves with a
    body."""
    problems = []
    for obj in bodies:
        if obj.parent is not None:
            problems.append(Problem(
                "body", obj.name, f"it is parented to {obj.parent.name!r}; a body hangs from a"
                " joint (or a weld), not from a parent: clear its parent (Alt+P, Clear and Keep"
                " Transformation) and join it with Add Joint or Welded To"))
        matrix = rest_matrix(obj).to_3x3()
        columns = [matrix.col[i] for i in range(3)]
        lengths = [c.length for c in columns]
        if min(lengths) > 0:
            skew = max(abs(columns[i].dot(columns[j])) / (lengths[i] * lengths[j])
                       for i, j in ((0, 1), (0, 2), (1, 2)))
            if skew > SHEAR_TOLERANCE:
                problems.append(Problem(
                    "body", obj.name, f"its world matrix is sheared (its axes {skew:.2g} off"
                    " square: a rotated body under a non-uniformly scaled parent), so no"
                    " ellipsoid is what the scene shows; apply the parent's scale (Ctrl+A) or"
                    " clear the parent (Alt+P, Keep Transformation)"))
    for muscle in muscles:
        for index, point in enumerate(muscle_point_objects(muscle)):
            if point is None or not point.users_scene:
                continue  # read_muscle reports it
            if point.frog.role != "POINT":
                role = point.frog.role.lower() if point.frog.role != "NONE" else "no frog element"
                problems.append(Problem(
                    "muscle", muscle.name, f"point {index + 1} ({point.name}) is a {role}, not a"
                    " muscle point; remove the muscle and add it again through points made with"
                    " Add Point"))
                continue
            parent = parent_body(point)
            if parent is not None and point.frog.body is not None and parent != point.frog.body:
                problems.append(Problem(
                    "muscle", muscle.name, f"point {index + 1} ({point.name}) is parented to"
                    f" {parent.name!r} but fixed in {point.frog.body.name!r} (its Body), which is"
                    f" what is simulated; set its Body to {parent.name!r} or parent it back to"
                    f" {point.frog.body.name!r}"))
    for eye in eyes:
        parent = parent_body(eye)
        if parent is not None and eye.frog.body is not None and parent != eye.frog.body:
            problems.append(Problem(
                "eye", eye.name, f"it is parented to {parent.name!r} but fixed in"
                f" {eye.frog.body.name!r} (its Body), which is what is simulated; set its Body"
                f" to {parent.name!r} or parent it back"))
    for light in lights:
        parent = parent_body(light)
        if parent is not None:
            problems.append(Problem(
                "light", light.name, f"it is parented to body {parent.name!r} and moves with"
                " the frog in the scene, but the simulated light stays where it is in the"
                " modelled pose; clear its parent (Alt+P, Keep Transformation)",
                severity="warning"))
    return problems


def parent_body(obj):
    """The nearest body among the object's parents, or None."""
    parent = obj.parent
    while parent is not None:
        if parent.frog.role == "BODY":
            return parent
        parent = parent.parent
    return None


def read_spec(scene):
    """The scene's frog as a FrogSpec, and the problems only the scene shows
    (the core's `validate` finds the rest)."""
    scale = metres_per_unit(scene)
    settings = scene.frog_jump
    problems = []
    bodies = [read_body(obj, scale) for obj in frog_objects(scene, "BODY")]
    joints = [read_joint(obj, scale) for obj in frog_objects(scene, "JOINT")]
    muscles = [read_muscle(obj, scale, problems) for obj in frog_objects(scene, "MUSCLE")]
    eyes = [read_eye(obj, scale) for obj in frog_objects(scene, "EYE")]
    lights = frog_objects(scene, "LIGHT")
    if len(lights) > 1:
        problems.append(
            Problem(
                "light",
                lights[1].name,
                f"the scene has {len(lights)} frog lights ({', '.join(o.name for o in lights)});"
                " keep one",
            )
        )
    rate = settings.environment.control_rate
    if not rate > 0:
        problems.append(Problem("environment", "", f"Control Rate is {rate:g} Hz; make it > 0"))
    problems += scene_problems(scene, frog_objects(scene, "BODY"), frog_objects(scene, "MUSCLE"),
                               frog_objects(scene, "EYE"), lights)
    light = LightSource(_vec(rest_matrix(lights[0]).translation, scale)) if lights else None
    head = settings.head
    if head is None:
        eye_bodies = {e.body for e in eyes if e.body}
        head_name = eye_bodies.pop() if len(eye_bodies) == 1 else ""
    else:
        head_name = head.name
    spec = FrogSpec(
        name=settings.model_name or scene.name,
        bodies=bodies,
        joints=joints,
        muscles=muscles,
        light=light,
        eyes=eyes,
        head_body=head_name,
        control_mode=settings.control_mode,
        symmetric=settings.symmetric,
        environment=read_environment(settings),
        servo_limit=settings.servo_limit,
    )
    return spec, problems


def object_for_problem(scene, problem: Problem):
    """The object a problem is about, to select it (None if there is none)."""
    if problem.kind == "light":
        lights = frog_objects(scene, "LIGHT")
        return scene.objects.get(problem.element) or (lights[0] if lights else None)
    if problem.element:
        return scene.objects.get(problem.element)
    return None


def muscle_length(obj, scale) -> float:
    """The muscle's length along its points at the current frame (m)."""
    points = [p for p in muscle_point_objects(obj) if p is not None]
    positions = [p.matrix_world.translation for p in points]
    return sum((b - a).length for a, b in zip(positions, positions[1:], strict=False)) * scale


def joint_angle_now(obj) -> float:
    """A joint's angle (rad) at the current frame: how far its child body has
    turned about the hinge axis, relative to its parent, since the modelled
    pose (0 there, the baked angle while a bake plays)."""
    props = obj.frog
    parent, child = props.parent_body, props.child_body
    if parent is None or child is None:
        return 0.0

    def moved(body):
        return (body.matrix_world @ rest_matrix(body).inverted()).to_quaternion()

    turn = moved(parent).inverted() @ moved(child)
    axis = joint_axis_world(obj)
    # the twist of `turn` about the axis (swing-twist decomposition)
    along = turn.x * axis.x + turn.y * axis.y + turn.z * axis.z
    return math.remainder(2.0 * math.atan2(along, turn.w), math.tau)
