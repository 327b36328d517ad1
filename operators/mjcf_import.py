"""Import MJCF: any MuJoCo model as the add-on's editable objects
(``frog.import_mjcf``, in File > Import and the Frog tab's Model panel).

The core reads the file (frog_addon/sim/mjcf_import/) and the scene is
built as Import Model (JSON) builds it; the file's lights and cameras become
Blender lights and cameras. What the add-on cannot hold is reported in one
message (a warning; with Strict, a refusal). A file that cannot be read
leaves the scene as it was.
"""

import math

import bpy
import mathutils
from bpy.props import BoolProperty, StringProperty
from bpy_extras.io_utils import ImportHelper

from ..adapters import blender_to_core
from .authoring import UNDOABLE, build_into_scene
from .problems import mujoco_missing

# Prefix of the scene lights and cameras an import adds (not model objects).
SCENE_OBJECT_PREFIX = "mjcf:"


class FROG_OT_import_mjcf(bpy.types.Operator, ImportHelper):
    """Build a MuJoCo model (MJCF) as editable frog objects: bodies, hinges, muscles;
    what the add-on cannot hold is listed"""

    bl_idname = "frog.import_mjcf"
    bl_label = "Import MuJoCo Model (MJCF)"
    bl_options = UNDOABLE

    filename_ext = ".xml"
    filter_glob: StringProperty(default="*.xml", options={"HIDDEN"})
    strict: BoolProperty(
        name="Strict",
        description="Refuse the file if it has anything the add-on cannot hold",
        default=False,
    )

    def execute(self, context):
        try:
            # imported here: the add-on registers even where mujoco cannot be imported
            from ..frog_addon.sim.mjcf_import import MJCFImportError, import_mjcf
        except ImportError as error:
            self.report({"ERROR"}, mujoco_missing(error))
            return {"CANCELLED"}

        try:
            spec, report = import_mjcf(self.filepath, strict=self.strict)
        except MJCFImportError as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        result = build_into_scene(self, context, spec)
        if result != {"FINISHED"}:
            return result
        scale = blender_to_core.metres_per_unit(context.scene)
        add_scene_lights_and_cameras(context, report, scale)
        if report.unsupported or report.changed:
            self.report({"WARNING"}, report.message())
        return result


def add_scene_lights_and_cameras(context, report, scale):
    """The file's lights and cameras, as the scene's (named mjcf:<name>)."""
    collection = context.scene.collection
    for light in report.lights:
        data = bpy.data.lights.new(SCENE_OBJECT_PREFIX + light.name,
                                   "SUN" if light.directional else "SPOT")
        obj = bpy.data.objects.new(SCENE_OBJECT_PREFIX + light.name, data)
        obj.location = mathutils.Vector(light.position_m) / scale
        # a Blender light shines along its -z
        obj.rotation_euler = mathutils.Vector(light.direction).to_track_quat("-Z", "Y").to_euler()
        collection.objects.link(obj)
    for camera in report.cameras:
        data = bpy.data.cameras.new(SCENE_OBJECT_PREFIX + camera.name)
        data.sensor_fit = "VERTICAL"
        data.angle_y = math.radians(camera.fovy_deg)
        obj = bpy.data.objects.new(SCENE_OBJECT_PREFIX + camera.name, data)
        obj.location = mathutils.Vector(camera.position_m) / scale
        # MuJoCo's and Blender's cameras both look along their -z, up their +y
        obj.rotation_mode = "QUATERNION"
        obj.rotation_quaternion = mathutils.Quaternion(camera.quaternion)
        collection.objects.link(obj)


def menu_import(self, _context):
    self.layout.operator(FROG_OT_import_mjcf.bl_idname, text="MuJoCo Model (.xml) for Frog Jump")


classes = (FROG_OT_import_mjcf,)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    bpy.types.TOPBAR_MT_file_import.append(menu_import)


def unregister():
    bpy.types.TOPBAR_MT_file_import.remove(menu_import)
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
