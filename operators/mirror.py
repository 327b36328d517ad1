"""Mirroring the selected .L/.R bodies, joints, eyes and muscles through
y = 0 to the other side (``frog.mirror``)."""

import bpy
import mathutils

from ..adapters import blender_to_core, core_to_blender
from ..frog_addon.model import mirror as core_mirror
from ..frog_addon.model.spec import mirror_name, side_of_name
from .authoring import UNDOABLE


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


classes = (FROG_OT_mirror,)

register, unregister = bpy.utils.register_classes_factory(classes)
