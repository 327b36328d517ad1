"""Muscles in the scene: adding one through points, wrapping it round a
joint it crosses, setting its natural length, and the selection order Add
Muscle follows.

Stable ids, for scripts: ``frog.add_muscle``, ``frog.add_wrap_cylinder``,
``frog.set_natural_length``.
"""

import bpy
from bpy.props import StringProperty

from ..adapters import blender_to_core, core_to_blender
from ..frog_addon.model.spec import side_of_name
from . import app_handlers
from .authoring import UNDOABLE, next_order
from .problems import compile_problem, structurally_valid_spec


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


classes = (FROG_OT_add_muscle, FROG_OT_add_wrap_cylinder, FROG_OT_set_natural_length)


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


HANDLERS = ((bpy.app.handlers.depsgraph_update_post, track_selection_order),)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    bpy.types.WindowManager.frog_selection_order = StringProperty(default="")
    app_handlers.add(HANDLERS)


def unregister():
    app_handlers.remove(HANDLERS)
    del bpy.types.WindowManager.frog_selection_order
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
