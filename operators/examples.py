"""*Load Example Run* (``frog.load_example_run``): an example run's frog built
in a scene of its own and its evolved episode baked, without evolving.

The example's network is replayed by the core (one episode, well under a
second) and checked against the fitness recorded with it, bit for bit;
anything wrong is reported before the new scene exists, so the file is left
as it was.
"""

from pathlib import Path

import bpy
from bpy.props import EnumProperty, StringProperty

from ..adapters import core_to_blender, stage
from ..frog_addon.evolve.example_runs import ExampleError, load_example, shipped_examples
from ..frog_addon.model.spec import relabelled
from ..frog_addon.sim.metrics import episode_metrics
from ..frog_addon.sim.trajectory import relabelled_trajectory
from .authoring import frame_in_views

NO_EXAMPLE = "NONE"
# Blender keeps only pointers to a dynamic enum's strings: the list must live on.
_example_items: list[tuple[str, str, str]] = []


def example_items(_self, _context):
    _example_items[:] = [
        (folder.name, folder.name, f"The shipped example run {folder.name}")
        for folder in shipped_examples()
    ] or [(NO_EXAMPLE, "No example runs shipped", "")]
    return _example_items


def example_scene_name(example) -> str:
    return f"Example {example.name}"


class FROG_OT_load_example_run(bpy.types.Operator):
    """Build an example run's frog in a new scene and bake its evolved episode (no evolving)"""

    bl_idname = "frog.load_example_run"
    bl_label = "Load Example Run"
    bl_options = {"REGISTER", "UNDO"}

    example: EnumProperty(name="Example", description="A shipped example run",
                          items=example_items)
    folder: StringProperty(name="Folder", subtype="DIR_PATH", default="",
                           description="An example run's folder elsewhere; empty: the shipped"
                           " example chosen above")

    def execute(self, context):
        if self.folder:
            folder = Path(bpy.path.abspath(self.folder))
        elif self.example == NO_EXAMPLE:
            self.report({"ERROR"}, "No example runs are shipped; pick an example run's folder")
            return {"CANCELLED"}
        else:
            folder = next(p for p in shipped_examples() if p.name == self.example)
        try:
            example = load_example(folder)
            trajectory = example.replay()
        except ExampleError as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        scene = core_to_blender.new_scene(example_scene_name(example))
        spec = example.spec
        with context.temp_override(scene=scene):
            try:
                core_to_blender.build_frog(bpy.context, spec)
            except core_to_blender.NameTaken:
                # the file has a frog of these names already: the example's get a prefix
                prefix = f"{example.name}/"
                spec = relabelled(spec, prefix, (0.0, 0.0, 0.0))
                trajectory = relabelled_trajectory(trajectory, prefix, (0.0, 0.0, 0.0))
                core_to_blender.build_frog(bpy.context, spec, light_name=f"{prefix}frog_light")
            summary = core_to_blender.bake_trajectory(
                bpy.context, trajectory, spec, "SET_60",
                head_path_name=f"{example.name}/{core_to_blender.HEAD_PATH_NAME}",
            )
        stage.ensure_camera(scene)
        if context.window is not None:
            context.window.scene = scene
            with context.temp_override(scene=scene):
                frame_in_views(bpy.context, scene.objects)
        metrics = episode_metrics(trajectory)
        self.report({"INFO"}, f"Scene '{scene.name}': {example.description}; fitness"
                    f" {trajectory.fitness:.2f} (as recorded), {metrics.jumps} jumps, head"
                    f" {metrics.forward_distance_m:+.2f} m forward, {summary['frames']} frames")
        return {"FINISHED"}


classes = (FROG_OT_load_example_run,)

register, unregister = bpy.utils.register_classes_factory(classes)
