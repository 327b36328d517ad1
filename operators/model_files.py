"""Checking the scene's frog and its files: validation (the problems listed
in the Frog panel, each with a Select button), the MJCF export and the JSON
model's export and import.

Stable ids, for scripts: ``frog.validate``, ``frog.select_problem``,
``frog.export_mjcf``, ``frog.export_spec``, ``frog.import_spec``.
"""

import bpy
from bpy.props import EnumProperty, IntProperty, StringProperty
from bpy_extras.io_utils import ExportHelper, ImportHelper

from ..adapters import blender_to_core
from ..frog_addon.model.schema import setting_of
from ..frog_addon.model.spec import (
    CONTROL_MODE_CHOICES,
    FrogSpec,
    SpecFormatError,
    load_spec,
    save_spec,
)
from ..frog_addon.model.validation import errors
from .authoring import UNDOABLE, build_into_scene
from .problems import (
    compile_problem,
    first_lines,
    mujoco_missing,
    report_errors,
    scene_problems,
    show_problems,
)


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
        name=setting_of(FrogSpec, "control_mode").label,
        items=(("SCENE", "Scene's", "The scene's control mode"), *CONTROL_MODE_CHOICES),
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
    FROG_OT_validate,
    FROG_OT_select_problem,
    FROG_OT_export_mjcf,
    FROG_OT_export_spec,
    FROG_OT_import_spec,
)

register, unregister = bpy.utils.register_classes_factory(classes)
