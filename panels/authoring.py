"""The Frog sidebar tab's authoring panels: the model and its counts, the
active element's parameters, the environment, validation, export."""

import textwrap

import bpy

from ..adapters import blender_to_core

ROLE_LABELS = {"BODY": "bodies", "JOINT": "joints", "MUSCLE": "muscles", "EYE": "eyes",
               "POINT": "points", "LIGHT": "lights", "WRAP": "wraps"}


# about the width of a character of the sidebar's font, in pixels at UI scale 1
CHAR_PX = 7.0
# what a row's icons and buttons take from the text's width
ROW_MARGIN_PX = 60.0


def wrapped_label(layout, context, text, icon="NONE"):
    """`text` as lines that fit the region: Blender cuts a long label in its
    middle instead of wrapping it."""
    scale = context.preferences.system.ui_scale
    chars = max(16, int((context.region.width - ROW_MARGIN_PX * scale) / (CHAR_PX * scale)))
    column = layout.column(align=True)
    for index, line in enumerate(textwrap.wrap(text, chars) or [""]):
        column.label(text=line, icon=icon if index == 0 else "BLANK1")


class FrogPanel:
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Frog"


class FROG_PT_model(FrogPanel, bpy.types.Panel):
    bl_label = "Model"

    def draw(self, context):
        layout = self.layout
        scene = context.scene
        counts = {role: 0 for role in ROLE_LABELS}
        for obj in scene.objects:
            if obj.frog.role in counts:
                counts[obj.frog.role] += 1
        grid = layout.grid_flow(columns=3, align=True)
        for role, label in ROLE_LABELS.items():
            grid.label(text=f"{counts[role]} {label}")
        settings = scene.frog_jump
        layout.prop(settings, "model_name")
        layout.prop(settings, "head")
        layout.prop(settings, "symmetric")
        # shorter than the properties' names, which the default sidebar width cuts
        layout.prop(settings, "servo_limit", text="Servos")
        layout.operator("frog.create_paper_frog", icon="OUTLINER_OB_ARMATURE")
        layout.operator("frog.import_mjcf", icon="IMPORT")
        column = layout.column(align=True)
        column.operator("frog.make_body", icon="MESH_UVSPHERE")
        column.operator("frog.add_joint", icon="EMPTY_SINGLE_ARROW")
        column.operator("frog.add_point", icon="EMPTY_AXIS")
        column.operator("frog.add_muscle", icon="CURVE_PATH")
        column.operator("frog.mirror", icon="MOD_MIRROR")
        row = layout.row(align=True)
        row.operator("frog.add_eyes", icon="HIDE_OFF")
        row.operator("frog.add_light", icon="LIGHT_POINT")


class FROG_PT_element(FrogPanel, bpy.types.Panel):
    bl_label = "Active Element"

    @classmethod
    def poll(cls, context):
        obj = context.active_object
        return obj is not None

    def draw(self, context):
        layout = self.layout
        obj = context.active_object
        props = obj.frog
        layout.prop(props, "role")
        scale = blender_to_core.metres_per_unit(context.scene)
        if props.role == "BODY":
            body = blender_to_core.read_body(obj, scale)
            a, b, c = (x * 1000 for x in body.semi_axes_m)
            layout.label(text=f"Ellipsoid semi-axes: {a:.1f}, {b:.1f}, {c:.1f} mm")
            layout.prop(props, "use_mass")
            layout.prop(props, "mass" if props.use_mass else "density")
            layout.prop(props, "welded_to", text="Weld To")  # "Welded To" is cut
        elif props.role == "JOINT":
            for name in ("parent_body", "child_body", "axis", "range_min", "range_max",
                         "initial_angle", "stiffness", "damping", "servo_torque"):
                layout.prop(props, name)
        elif props.role == "MUSCLE":
            length = blender_to_core.muscle_length(obj, scale)
            natural = props.natural_length * scale
            layout.label(
                text=f"Length now {length * 1000:.1f} mm, L "
                + (f"{natural * 1000:.1f} mm" if natural else "= length in the initial pose")
            )
            for name in ("side", "action", "elastic_k", "viscous_b", "max_force",
                         "natural_length", "max_pull", "tendon_stiffness", "tendon_damping"):
                layout.prop(props, name)
            row = layout.row(align=True)
            row.operator("frog.set_natural_length")
            row.operator("frog.add_wrap_cylinder")
            box = layout.box()
            box.label(text=f"{len(props.points)} points (origin to insertion)")
            for index, item in enumerate(props.points):
                body = blender_to_core.owning_body(item.point) if item.point else None
                box.label(
                    text=f"{index + 1}. {item.point.name if item.point else '(deleted)'}"
                    f" on {body.name if body else 'no body'}"
                )
            for item in props.wraps:
                wrap = item.wrap
                joint = wrap.frog.joint if wrap else None
                box.label(text=f"wrap {wrap.name if wrap else '(deleted)'} on"
                          f" {joint.name if joint else 'no joint'}")
        elif props.role == "WRAP":
            layout.prop(props, "joint")
            layout.prop(props, "wrap_radius")
        elif props.role in ("POINT", "EYE"):
            layout.prop(props, "body")
            if props.role == "EYE":
                layout.prop(props, "side")


class FROG_PT_environment(FrogPanel, bpy.types.Panel):
    bl_label = "Environment"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        env = context.scene.frog_jump.environment
        for name in ("gravity", "friction", "control_rate", "episode_steps", "substeps",
                     "light_distance", "place_on_ground"):
            self.layout.prop(env, name)


class FROG_PT_validation(FrogPanel, bpy.types.Panel):
    bl_label = "Validation and Export"

    def draw(self, context):
        layout = self.layout
        wm = context.window_manager
        layout.operator("frog.validate", icon="CHECKMARK")
        if wm.frog_validated:
            if not wm.frog_problems:
                layout.label(text="No problems", icon="CHECKMARK")
            for index, problem in enumerate(wm.frog_problems):
                row = layout.row()
                wrapped_label(row.column(), context, problem.message,
                              icon="INFO" if problem.severity == "warning" else "ERROR")
                if problem.object_name:
                    row.operator("frog.select_problem", text="", icon="RESTRICT_SELECT_OFF"
                                 ).index = index
        column = layout.column(align=True)
        column.operator("frog.export_mjcf", icon="EXPORT")
        column.operator("frog.export_spec", icon="FILE")
        column.operator("frog.import_spec", icon="IMPORT")


classes = (FROG_PT_model, FROG_PT_element, FROG_PT_environment, FROG_PT_validation)

register, unregister = bpy.utils.register_classes_factory(classes)
