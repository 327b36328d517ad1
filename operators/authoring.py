"""Building a frog's parts in the scene: bodies, joints, points, the light,
the eyes and the paper frog preset, and what the other authoring modules
share (``UNDOABLE``, ``build_into_scene``). Muscles are in muscles.py,
mirroring in mirror.py, validation and the model's files in model_files.py.

Each operator checks its input first and either changes the scene and
reports what it did, or reports why it could not and changes nothing. All
are undoable (``UNDO`` in ``bl_options``). Stable ids, for scripts:
``frog.make_body``, ``frog.add_joint``, ``frog.add_point``,
``frog.add_light``, ``frog.add_eyes``, ``frog.create_paper_frog``.
"""

import bpy
import mathutils
from bpy.props import EnumProperty, StringProperty

from ..adapters import blender_to_core, core_to_blender, stage
from ..frog_addon.model import mirror as core_mirror
from ..frog_addon.model.spec import Eye
from ..frog_addon.sim.variants import DEFAULT_PRESET, PRESETS, preset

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


classes = (
    FROG_OT_make_body,
    FROG_OT_add_joint,
    FROG_OT_add_point,
    FROG_OT_add_light,
    FROG_OT_add_eyes,
    FROG_OT_create_paper_frog,
)

register, unregister = bpy.utils.register_classes_factory(classes)
