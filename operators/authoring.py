"""Building a frog in the scene: bodies, joints, points, muscles, mirror,
light, eyes, the paper frog preset, validation and export.

Each operator checks its input first and either changes the scene and
reports what it did, or reports why it could not and changes nothing. All
are undoable (``UNDO`` in ``bl_options``). Stable ids, for scripts:
``frog.make_body``, ``frog.add_joint``, ``frog.add_point``,
``frog.add_muscle``, ``frog.add_wrap_cylinder``, ``frog.set_natural_length``, ``frog.mirror``,
``frog.add_light``, ``frog.add_eyes``, ``frog.create_paper_frog``,
``frog.validate``, ``frog.select_problem``, ``frog.export_mjcf``,
``frog.export_spec``, ``frog.import_spec``.
"""

import bpy
import mathutils
from bpy.props import EnumProperty, IntProperty, StringProperty
from bpy_extras.io_utils import ExportHelper, ImportHelper

from ..adapters import blender_to_core, core_to_blender, stage
from ..frog_addon.model import mirror as core_mirror
from ..frog_addon.model.spec import (
    Eye,
    SpecFormatError,
    load_spec,
    mirror_name,
    save_spec,
    side_of_name,
)
from ..frog_addon.model.validation import errors
from ..frog_addon.sim.variants import DEFAULT_PRESET, PRESETS, preset
from .problems import (
    compile_problem,
    first_lines,
    mujoco_missing,
    report_errors,
    scene_problems,
    show_problems,
    structurally_valid_spec,
)

UNDOABLE = {"REGISTER", "UNDO"}


def next_order(scene):
    return 1 + max((obj.frog.order for obj in scene.objects if obj.frog.role != "NONE"),
                   default=-1)


class FROG_OT_make_body(bpy.types.Operator):
    """Make the selected meshes rigid bodies: each is the ellipsoid fitted to its dimensions"""

    bl_idname = "frog.make_body"
    bl_label = "Make Body"
    bl_options = UNDOABLE

    def execute(self, context):
        meshes = [o for o in context.selected_objects if o.type == "MESH"]
        if not meshes:
            self.report({"ERROR"}, "Select one or more mesh objects to make bodies")
            return {"CANCELLED"}
        busy = [o.name for o in meshes if o.frog.role not in ("NONE", "BODY")]
        if busy:
            self.report({"ERROR"}, f"Already used as something else: {', '.join(busy)}")
            return {"CANCELLED"}
        order = next_order(context.scene)
        for index, obj in enumerate(sorted(meshes, key=lambda o: o.name)):
            if obj.frog.role != "BODY":
                obj.frog.role = "BODY"
                obj.frog.order = order + index
            obj.display_type = "SOLID"
            obj.color = core_to_blender.BODY_COLOUR  # what the stage's materials render
        self.report({"INFO"}, f"{len(meshes)} bod{'y' if len(meshes) == 1 else 'ies'}: "
                    + ", ".join(o.name for o in meshes))
        return {"FINISHED"}


class FROG_OT_add_joint(bpy.types.Operator):
    """Join the two selected bodies with a hinge (the active one is the child)"""

    bl_idname = "frog.add_joint"
    bl_label = "Add Joint"
    bl_options = UNDOABLE

    name: StringProperty(name="Name", default="", description="Joint name; empty: from the child")
    location: EnumProperty(
        name="Location",
        items=(
            ("CURSOR", "3D Cursor", "Put the hinge at the 3D cursor"),
            ("BETWEEN", "Between", "Put the hinge halfway between the two bodies"),
        ),
        default="CURSOR",
    )

    def execute(self, context):
        bodies = [o for o in context.selected_objects if o.frog.role == "BODY"]
        child = context.active_object
        if len(bodies) != 2 or child not in bodies:
            self.report({"ERROR"}, "Select two bodies, the child last (active)")
            return {"CANCELLED"}
        parent = bodies[0] if bodies[1] is child else bodies[1]
        for obj in context.scene.objects:
            if obj.frog.role == "JOINT" and obj.frog.child_body is child:
                self.report({"ERROR"}, f"{child.name} already hangs from joint {obj.name}")
                return {"CANCELLED"}
        name = self.name or f"{child.name}_joint"
        if name in bpy.data.objects:
            self.report({"ERROR"}, f"An object named {name} exists; give the joint another name")
            return {"CANCELLED"}
        if self.location == "CURSOR":
            anchor = context.scene.cursor.location.copy()
        else:
            anchor = 0.5 * (parent.matrix_world.translation + child.matrix_world.translation)
        scale = blender_to_core.metres_per_unit(context.scene)
        obj = core_to_blender.new_empty(context, name, "SINGLE_ARROW", 0.03 / scale)
        obj.location = anchor
        props = obj.frog
        props.role = "JOINT"
        props.order = next_order(context.scene)
        props.axis = "Z"
        # a limb's hinge turns in the sagittal plane: its axis points sideways (world Y)
        obj.rotation_mode = "QUATERNION"
        obj.rotation_quaternion = core_to_blender.axis_rotation((0.0, 1.0, 0.0), "Z")
        props.parent_body, props.child_body = parent, child
        props.range_min, props.range_max = -1.0, 1.0
        core_to_blender.follow_parent_body(obj)
        self.report({"INFO"}, f"Joint {name}: {parent.name} -> {child.name}")
        return {"FINISHED"}


class FROG_OT_add_point(bpy.types.Operator):
    """Add a muscle attachment/via point at the 3D cursor, fixed in the active body"""

    bl_idname = "frog.add_point"
    bl_label = "Add Point"
    bl_options = UNDOABLE

    name: StringProperty(name="Name", default="", description="Point name; empty: from the body")

    def execute(self, context):
        body = context.active_object
        if body is None or body.frog.role != "BODY":
            self.report({"ERROR"}, "Make the body the point belongs to active")
            return {"CANCELLED"}
        scale = blender_to_core.metres_per_unit(context.scene)
        name = self.name or f"{body.name}:point"
        obj = core_to_blender.new_point(
            context, name, body, tuple(context.scene.cursor.location * scale), scale
        )
        self.report({"INFO"}, f"Point {obj.name} on {body.name}")
        return {"FINISHED"}


class FROG_OT_add_muscle(bpy.types.Operator):
    """Add a muscle through the selected points in selection order (origin, via, insertion)"""

    bl_idname = "frog.add_muscle"
    bl_label = "Add Muscle"
    bl_options = UNDOABLE

    name: StringProperty(name="Name", default="muscle", description="The muscle's name")
    points: StringProperty(
        name="Points",
        default="",
        description="Point object names, comma-separated, in path order; empty: the selected"
        " points in the order they were selected",
    )

    def execute(self, context):
        if self.points.strip():
            names = [n.strip() for n in self.points.split(",") if n.strip()]
            missing = [n for n in names if n not in context.scene.objects]
            if missing:
                self.report({"ERROR"}, f"No such object(s): {', '.join(missing)}")
                return {"CANCELLED"}
            points = [context.scene.objects[n] for n in names]
        else:
            points = selection_in_order(context)
        points = [p for p in points if p.frog.role != "MUSCLE"]
        if len(points) < 2:
            self.report(
                {"ERROR"},
                "A muscle needs at least 2 points (origin and insertion): select them in order",
            )
            return {"CANCELLED"}
        not_empty = [p.name for p in points if p.type != "EMPTY"]
        if not_empty:
            self.report(
                {"ERROR"}, f"Muscle points must be empties (Add Point): {', '.join(not_empty)}"
            )
            return {"CANCELLED"}
        other = [f"{p.name} (a {p.frog.role.lower()})" for p in points
                 if p.frog.role not in ("NONE", "POINT")]
        if other:
            self.report({"ERROR"}, f"Not muscle points: {', '.join(other)}; a muscle passes"
                        " through points made with Add Point")
            return {"CANCELLED"}
        if self.name in bpy.data.objects:
            self.report(
                {"ERROR"}, f"An object named {self.name} exists; give the muscle another name"
            )
            return {"CANCELLED"}
        for point in points:
            if point.frog.role == "NONE":
                point.frog.role = "POINT"
        positions = [p.matrix_world.translation.copy() for p in points]
        obj = core_to_blender.new_muscle_curve(context, self.name, points, positions)
        obj.frog.order = next_order(context.scene)
        obj.frog.side = side_of_name(self.name)
        unhooked = [p.name for p in points if blender_to_core.owning_body(p) is None]
        if unhooked:
            self.report({"WARNING"}, f"Muscle {obj.name} added, but these points are hooked to no"
                        f" body: {', '.join(unhooked)}")
        else:
            self.report({"INFO"}, f"Muscle {obj.name} through {len(points)} points")
        return {"FINISHED"}


class FROG_OT_add_wrap_cylinder(bpy.types.Operator):
    """Add a wrapping cylinder on a joint the active muscle crosses, on the side the muscle passes,
so that its moment arm keeps its sign"""

    bl_idname = "frog.add_wrap_cylinder"
    bl_label = "Add Wrap Cylinder"
    bl_options = UNDOABLE

    joint: StringProperty(
        name="Joint", default="",
        description="The joint to wrap; empty: the first crossed joint whose moment arm flips,"
        " else the first crossed joint",
    )

    def execute(self, context):
        muscle_obj = context.active_object
        if muscle_obj is None or muscle_obj.frog.role != "MUSCLE":
            self.report({"ERROR"}, "Make the muscle to wrap active")
            return {"CANCELLED"}
        scene = context.scene
        # other muscles' flips are no reason to refuse
        spec = structurally_valid_spec(self, scene)
        if spec is None:
            return {"CANCELLED"}
        from ..frog_addon.sim.analysis import analyse, suggested_wrap

        try:
            wrap = suggested_wrap(spec, muscle_obj.name, self.joint or None)
        except ValueError as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        from ..frog_addon.sim.mjcf import MJCFBuildError

        already = [item.wrap.name for item in muscle_obj.frog.wraps
                   if item.wrap is not None and item.wrap.frog.joint is not None
                   and item.wrap.frog.joint.name == wrap.joint]
        if already:
            self.report({"ERROR"}, f"{muscle_obj.name} has a wrap on {wrap.joint} already"
                        f" ({already[0]}); a muscle passes one wrap a joint: move or resize"
                        " that one, or delete it first")
            return {"CANCELLED"}
        name = core_to_blender.wrap_name(muscle_obj.name, len(muscle_obj.frog.wraps))
        if name in bpy.data.objects:
            self.report({"ERROR"}, f"An object named {name} exists; rename it")
            return {"CANCELLED"}
        objects = {o.name: o for o in scene.objects}
        scale = blender_to_core.metres_per_unit(scene)
        added = core_to_blender.add_wrap(context, muscle_obj, name, wrap, scale, objects)
        context.view_layer.update()
        spec, _ = blender_to_core.read_spec(scene)
        try:
            curves = analyse(spec, [wrap.joint], two_joint_grids=False).joint(wrap.joint)
        except MJCFBuildError as error:
            # the scene as it was: the wrap and its entry in the muscle's list removed
            muscle_obj.frog.wraps.remove(len(muscle_obj.frog.wraps) - 1)
            bpy.data.objects.remove(added)
            self.report({"ERROR"}, f"Not added: {compile_problem(spec, error)}")
            return {"CANCELLED"}
        arms = curves.moment_arms_m[curves.muscles.index(muscle_obj.name)] * 1000
        self.report({"INFO"}, f"{name} on {wrap.joint}, radius {wrap.radius_m * 1000:.1f} mm:"
                    f" the moment arm now runs from {arms.min():.1f} to {arms.max():.1f} mm")
        return {"FINISHED"}


def selection_in_order(context):
    """The selected objects in the order they were selected (tracked by the
    add-on's selection handler), the active one last."""
    selected = list(context.selected_objects)
    order = context.window_manager.frog_selection_order.split("\n")
    rank = {name: index for index, name in enumerate(order) if name}
    selected.sort(key=lambda o: (o is context.active_object, rank.get(o.name, -1), o.name))
    return selected


class FROG_OT_set_natural_length(bpy.types.Operator):
    """Set the selected muscles' natural length L to their current length"""

    bl_idname = "frog.set_natural_length"
    bl_label = "Set Natural Length"
    bl_options = UNDOABLE

    def execute(self, context):
        muscles = [o for o in context.selected_objects if o.frog.role == "MUSCLE"]
        if not muscles:
            self.report({"ERROR"}, "Select one or more muscles")
            return {"CANCELLED"}
        scale = blender_to_core.metres_per_unit(context.scene)
        for obj in muscles:
            obj.frog.natural_length = blender_to_core.muscle_length(obj, scale) / scale
        self.report({"INFO"}, ", ".join(
            f"{o.name}: L = {o.frog.natural_length * scale * 1000:.1f} mm" for o in muscles))
        return {"FINISHED"}


class FROG_OT_mirror(bpy.types.Operator):
    """Mirror the selected .L/.R bodies, joints and muscles to the other side"""

    bl_idname = "frog.mirror"
    bl_label = "Mirror"
    bl_options = UNDOABLE

    def execute(self, context):
        scene = context.scene
        scale = blender_to_core.metres_per_unit(scene)
        chosen = [o for o in context.selected_objects
                  if o.frog.role in ("BODY", "JOINT", "MUSCLE", "EYE")]
        centre = [o.name for o in chosen if side_of_name(o.name) == "centre"]
        chosen = [o for o in chosen if side_of_name(o.name) != "centre"]
        if not chosen:
            self.report({"ERROR"}, "Select bodies, joints or muscles named .L or .R to mirror")
            return {"CANCELLED"}
        order = {"BODY": 0, "JOINT": 1, "MUSCLE": 2, "EYE": 3}
        chosen.sort(key=lambda o: order[o.frog.role])
        mirrored = []
        for obj in chosen:
            partner_name = mirror_name(obj.name)
            existing = scene.objects.get(partner_name)
            if existing is None and partner_name in bpy.data.objects:
                self.report({"ERROR"}, f"{partner_name} exists in another scene; rename it")
                return {"CANCELLED"}
            mirrored.append(self.mirror_one(context, obj, existing, scale))
        context.view_layer.update()
        message = f"Mirrored {len(mirrored)}: {', '.join(mirrored)}"
        if centre:
            message += f" (left alone, no side in the name: {', '.join(centre)})"
        self.report({"INFO"}, message)
        return {"FINISHED"}

    def mirror_one(self, context, obj, existing, scale):
        objects = {o.name: o for o in context.scene.objects}
        role = obj.frog.role
        if role == "BODY":
            body = core_mirror.mirror_body(blender_to_core.read_body(obj, scale))
            target = existing or bpy.data.objects.new(body.name, obj.data)
            if existing is None:
                for collection in obj.users_collection:
                    collection.objects.link(target)
            # the mesh's own box may be off-centre: mirror the object, not the ellipsoid
            target.matrix_world = mirror_matrix(obj.matrix_world)
            target.frog.role = "BODY"
            target.frog.order = obj.frog.order
            for key in ("use_mass", "mass", "density"):
                setattr(target.frog, key, getattr(obj.frog, key))
            welded = obj.frog.welded_to
            target.frog.welded_to = objects.get(mirror_name(welded.name)) if welded else None
            return target.name
        if role == "JOINT":
            joint = core_mirror.mirror_joint(blender_to_core.read_joint(obj, scale))
            target = existing or core_to_blender.new_empty(
                context, joint.name, obj.empty_display_type, obj.empty_display_size
            )
            core_to_blender.write_joint(target, joint, scale, objects)
            target.frog.order = obj.frog.order
            return target.name
        if role == "EYE":
            eye = core_mirror.mirror_eye(blender_to_core.read_eye(obj, scale))
            target = existing or core_to_blender.new_empty(
                context, eye.name, obj.empty_display_type, obj.empty_display_size
            )
            target.parent = None
            core_to_blender.write_eye(target, eye, scale, objects)
            target.frog.order = obj.frog.order
            return target.name
        muscle = core_mirror.mirror_muscle(blender_to_core.read_muscle(obj, scale, []))
        if existing is not None:
            old_points = blender_to_core.muscle_point_objects(existing)
            old_wraps = [item.wrap for item in existing.frog.wraps if item.wrap is not None]
            bpy.data.objects.remove(existing)
            for wrap in old_wraps:
                bpy.data.objects.remove(wrap)
            for point in old_points:
                if point is not None and not any(
                    o.frog.role == "MUSCLE" and point in blender_to_core.muscle_point_objects(o)
                    for o in context.scene.objects
                ):
                    bpy.data.objects.remove(point)
        names = [core_to_blender.point_name(muscle.name, i) for i in range(len(muscle.path))]
        names += [core_to_blender.wrap_name(muscle.name, i) for i in range(len(muscle.wraps))]
        for name in names:
            if name in bpy.data.objects:
                bpy.data.objects.remove(bpy.data.objects[name])
        target = core_to_blender.new_muscle(context, muscle, scale, objects)
        target.frog.order = obj.frog.order
        target.frog.action = obj.frog.action
        return target.name


def mirror_matrix(matrix):
    """The world matrix mirrored through y = 0, kept right-handed (the object
    is mirrored, then its own y axis flipped back)."""
    flip = mathutils.Matrix.Diagonal((1.0, -1.0, 1.0, 1.0))
    return flip @ matrix @ flip


class FROG_OT_add_light(bpy.types.Operator):
    """Add the light the frog moves towards, ahead of its head by the environment's distance"""

    bl_idname = "frog.add_light"
    bl_label = "Add Light"
    bl_options = UNDOABLE

    def execute(self, context):
        scene = context.scene
        existing = blender_to_core.frog_objects(scene, "LIGHT")
        if existing:
            self.report({"ERROR"}, f"The scene has a frog light already ({existing[0].name})")
            return {"CANCELLED"}
        if "frog_light" in bpy.data.objects:
            self.report({"ERROR"}, "An object named frog_light exists in another scene")
            return {"CANCELLED"}
        head = scene.frog_jump.head
        scale = blender_to_core.metres_per_unit(scene)
        ahead = scene.frog_jump.environment.light_distance / scale
        origin = head.matrix_world.translation if head else mathutils.Vector((0, 0, 0))
        position = origin + mathutils.Vector((ahead, 0.0, 0.0))
        core_to_blender.new_light(context, tuple(position * scale), scale)
        self.report({"INFO"}, f"Light {ahead * scale:.2f} m ahead of "
                    f"{head.name if head else 'the origin'} (the frog moves along +X)")
        return {"FINISHED"}


class FROG_OT_add_eyes(bpy.types.Operator):
    """Add a left and a right eye (light sensors) on the active body, which becomes the head"""

    bl_idname = "frog.add_eyes"
    bl_label = "Add Eyes"
    bl_options = UNDOABLE

    def execute(self, context):
        head = context.active_object
        if head is None or head.frog.role != "BODY":
            self.report({"ERROR"}, "Make the head body active")
            return {"CANCELLED"}
        scene = context.scene
        if blender_to_core.frog_objects(scene, "EYE"):
            self.report({"ERROR"}, "The scene has eyes already")
            return {"CANCELLED"}
        taken = [n for n in ("eye.L", "eye.R") if n in bpy.data.objects]
        if taken:
            self.report({"ERROR"}, f"Objects named {', '.join(taken)} exist; rename them")
            return {"CANCELLED"}
        scale = blender_to_core.metres_per_unit(scene)
        body = blender_to_core.read_body(head, scale)
        centre = mathutils.Vector(body.position_m)
        a, b, c = (abs(x) for x in body.semi_axes_m)
        objects = {head.name: head}
        left = Eye(
            "eye.L", "left", head.name,
            tuple(centre + mathutils.Vector((0.5 * a, 0.5 * b, 0.7 * c))),
        )
        core_to_blender.new_eye(context, left, scale, objects)
        core_to_blender.new_eye(context, core_mirror.mirror_eye(left), scale, objects)
        scene.frog_jump.head = head
        self.report({"INFO"}, f"Eyes on {head.name}, which is now the head")
        return {"FINISHED"}


class FROG_OT_create_paper_frog(bpy.types.Operator):
    """Build the paper's frog (7 hinges and 11 muscles a side) as editable objects"""

    bl_idname = "frog.create_paper_frog"
    bl_label = "Create Paper Frog"
    bl_options = UNDOABLE

    preset: bpy.props.EnumProperty(
        name="Preset",
        description="paper: the frog the project ships; paper-v1: the first model, for earlier"
        " figures (docs/model.md)",
        items=[(name, name, "") for name in PRESETS],
        default=DEFAULT_PRESET,
    )

    def execute(self, context):
        spec = preset(self.preset, context.scene.frog_jump.control_mode)
        return build_into_scene(self, context, spec)


def build_into_scene(operator, context, spec):
    bodies = blender_to_core.frog_objects(context.scene, "BODY")
    if bodies:
        operator.report(
            {"ERROR"},
            f"The scene has a frog already ({len(bodies)} bodies); use a new scene (Scene > New)",
        )
        return {"CANCELLED"}
    try:
        objects = core_to_blender.build_frog(context, spec)
    except core_to_blender.NameTaken as error:
        operator.report({"ERROR"}, str(error))
        return {"CANCELLED"}
    stage.ensure_camera(context.scene)
    frame_in_views(context, objects.values())
    operator.report(
        {"INFO"},
        f"{spec.name}: {len(spec.bodies)} bodies, {len(spec.joints)} joints,"
        f" {len(spec.muscles)} muscles ({len(objects)} objects)",
    )
    return {"FINISHED"}


def frame_in_views(context, objects):
    """Centre the window's 3D views on `objects` (their boxes), at a distance
    that shows them whole; no 3D view (background mode): nothing."""
    screen = context.screen
    objects = [o for o in objects if o.type in ("MESH", "CURVE")]
    if screen is None or not objects:
        return
    context.view_layer.update()
    centre, length = stage.creature_extent(objects)
    for area in screen.areas:
        if area.type == "VIEW_3D":
            view = area.spaces.active.region_3d
            view.view_location = centre
            view.view_distance = 2.0 * length
            area.tag_redraw()


class FROG_OT_validate(bpy.types.Operator):
    """List every problem of the scene's frog in the Frog panel"""

    bl_idname = "frog.validate"
    bl_label = "Validate"
    bl_options = {"REGISTER"}

    def execute(self, context):
        _, problems = scene_problems(context.scene)
        problems += blender_to_core.settings_problems(context.scene)
        show_problems(context, problems)
        if errors(problems):
            self.report({"WARNING"}, f"{len(problems)} problem(s): {first_lines(problems)}")
        elif problems:
            self.report({"INFO"}, f"The frog is valid, with {len(problems)} warning(s):"
                        f" {first_lines(problems)}")
        else:
            self.report({"INFO"}, "The frog is valid")
        return {"FINISHED"}


class FROG_OT_select_problem(bpy.types.Operator):
    """Select the object this problem is about"""

    bl_idname = "frog.select_problem"
    bl_label = "Select"
    bl_options = {"REGISTER", "UNDO"}

    index: IntProperty(name="Problem", default=0, min=0)

    def execute(self, context):
        problems = context.window_manager.frog_problems
        if self.index >= len(problems):
            self.report({"ERROR"}, "No such problem; validate again")
            return {"CANCELLED"}
        name = problems[self.index].object_name
        obj = context.scene.objects.get(name)
        if obj is None:
            self.report({"WARNING"}, "This problem is about the model as a whole")
            return {"CANCELLED"}
        for other in context.selected_objects:
            other.select_set(False)
        obj.select_set(True)
        context.view_layer.objects.active = obj
        return {"FINISHED"}


class FROG_OT_export_mjcf(bpy.types.Operator, ExportHelper):
    """Export the frog as MuJoCo MJCF (compiled by MuJoCo first; nothing is written if invalid)"""

    bl_idname = "frog.export_mjcf"
    bl_label = "Export MJCF"
    bl_options = {"REGISTER"}

    filename_ext = ".xml"
    filter_glob: StringProperty(default="*.xml", options={"HIDDEN"})
    mode: EnumProperty(
        name="Control",
        items=(
            ("SCENE", "Scene's", "The scene's control mode"),
            ("muscle", "Muscle", "Virtual muscles drive the frog"),
            ("skeleton", "Skeleton", "Servos on the joints drive the frog"),
        ),
        default="SCENE",
    )

    def execute(self, context):
        spec, problems = scene_problems(context.scene)
        show_problems(context, problems)
        if errors(problems):
            report_errors(self, errors(problems), "Not exported", "problem(s)")
            return {"CANCELLED"}
        mode = None if self.mode == "SCENE" else self.mode
        try:
            # imported here: the add-on registers (and says what to install)
            # even where mujoco cannot be imported
            from ..frog_addon.sim.mjcf import MJCFBuildError, build_model, write_mjcf
        except ImportError as error:
            self.report({"ERROR"}, mujoco_missing(error))
            return {"CANCELLED"}
        try:
            compiled = build_model(spec, mode)
            path = write_mjcf(compiled, self.filepath)
        except MJCFBuildError as error:
            problem = compile_problem(spec, error)
            show_problems(context, problems + [problem])
            self.report({"ERROR"}, f"Not exported: {problem}")
            return {"CANCELLED"}
        except OSError as error:
            self.report({"ERROR"}, f"Cannot write {self.filepath}: {error.strerror}")
            return {"CANCELLED"}
        model = compiled.model
        warned = f" ({len(problems)} warning(s) in the Frog panel)" if problems else ""
        self.report({"INFO"}, f"Wrote {path}: {compiled.layout.mode} mode, {model.nbody - 1}"
                    f" bodies, {model.nu} actuators{warned}")
        return {"FINISHED"}


class FROG_OT_export_spec(bpy.types.Operator, ExportHelper):
    """Save the scene's frog as a JSON model file"""

    bl_idname = "frog.export_spec"
    bl_label = "Export Model (JSON)"
    bl_options = {"REGISTER"}

    filename_ext = ".json"
    filter_glob: StringProperty(default="*.json", options={"HIDDEN"})

    def execute(self, context):
        spec, problems = scene_problems(context.scene)
        try:
            save_spec(spec, self.filepath)
        except OSError as error:
            self.report({"ERROR"}, f"Cannot write {self.filepath}: {error.strerror}")
            return {"CANCELLED"}
        if problems:
            show_problems(context, problems)
            self.report({"WARNING"}, f"Saved {self.filepath}, but the model has {len(problems)}"
                        " problem(s) to fix before export")
        else:
            self.report({"INFO"}, f"Saved {self.filepath}")
        return {"FINISHED"}


class FROG_OT_import_spec(bpy.types.Operator, ImportHelper):
    """Build a frog from a JSON model file as editable objects"""

    bl_idname = "frog.import_spec"
    bl_label = "Import Model (JSON)"
    bl_options = UNDOABLE

    filename_ext = ".json"
    filter_glob: StringProperty(default="*.json", options={"HIDDEN"})

    def execute(self, context):
        try:
            spec = load_spec(self.filepath)
        except SpecFormatError as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        return build_into_scene(self, context, spec)


classes = (
    FROG_OT_make_body,
    FROG_OT_add_joint,
    FROG_OT_add_point,
    FROG_OT_add_muscle,
    FROG_OT_add_wrap_cylinder,
    FROG_OT_set_natural_length,
    FROG_OT_mirror,
    FROG_OT_add_light,
    FROG_OT_add_eyes,
    FROG_OT_create_paper_frog,
    FROG_OT_validate,
    FROG_OT_select_problem,
    FROG_OT_export_mjcf,
    FROG_OT_export_spec,
    FROG_OT_import_spec,
)


@bpy.app.handlers.persistent
def track_selection_order(scene, _depsgraph=None):
    """Remember the order objects were selected in (Blender keeps none in
    object mode), for Add Muscle."""
    wm = bpy.context.window_manager
    if wm is None:
        return
    previous = [n for n in wm.frog_selection_order.split("\n") if n]
    selected = {o.name for o in scene.objects if o.select_get()}
    kept = [n for n in previous if n in selected]
    added = sorted(selected - set(kept))
    order = "\n".join(kept + added)
    if order != wm.frog_selection_order:
        wm.frog_selection_order = order


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    bpy.types.WindowManager.frog_selection_order = StringProperty(default="")
    bpy.app.handlers.depsgraph_update_post.append(track_selection_order)


def unregister():
    if track_selection_order in bpy.app.handlers.depsgraph_update_post:
        bpy.app.handlers.depsgraph_update_post.remove(track_selection_order)
    del bpy.types.WindowManager.frog_selection_order
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
