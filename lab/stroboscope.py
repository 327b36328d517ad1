"""A stroboscopic picture of example runs' episodes, rendered in Blender.

    .venv-bpy45/bin/python -m lab.stroboscope --every 8 --out docs/results/paper10/stroboscope.png \
        examples/runs/paper-skeleton examples/runs/paper-muscle

Each example is replayed (checked against its recorded fitness, bit for
bit) and drawn as photographers show a frog's jump: the frog's bodies every
`--every` control frames on one image, side view (x towards the light, z
up), older poses paler; one row per example, top to bottom in the order
given, each labelled with its fitness, jumps and forward distance. Rendered
with Workbench in Blender as a Python module (background mode), an
orthographic camera framing every row.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import bpy

from frog_addon.evolve.example_runs import load_example
from frog_addon.sim.metrics import episode_metrics
from tools.checkout import load_addon

ROW_SPACING_M = 0.45
LABEL_HEIGHT_M = 0.3
MIN_WIDTH_M = 1.2
FLOOR_COLOUR = (0.55, 0.55, 0.52, 1.0)
PALE, DARK = (0.75, 0.82, 0.88), (0.1, 0.4, 0.08)


def draw_row(example, trajectory, row: int, every: int, sphere, collection) -> tuple[float, float]:
    """The row's poses; returns the x range its bodies cover."""
    lift = -row * ROW_SPACING_M
    frames = list(range(0, trajectory.n_frames, every))
    if frames[-1] != trajectory.n_frames - 1:
        frames.append(trajectory.n_frames - 1)
    semi_axes = {body.name: body.semi_axes_m for body in example.spec.bodies}
    xs = []
    for order, frame in enumerate(frames):
        shade = order / max(1, len(frames) - 1)
        colour = tuple(p + (d - p) * shade for p, d in zip(PALE, DARK, strict=True)) + (1.0,)
        for index, name in enumerate(trajectory.body_names):
            obj = bpy.data.objects.new(f"{example.name}/{frame}/{name}", sphere)
            position = trajectory.body_position_m[frame, index]
            obj.location = (position[0], position[1], position[2] + lift)
            obj.rotation_mode = "QUATERNION"
            obj.rotation_quaternion = tuple(trajectory.body_quaternion_wxyz[frame, index])
            obj.scale = semi_axes[name]
            obj.color = colour
            collection.objects.link(obj)
            xs.append(position[0])
    metrics = episode_metrics(trajectory)
    label = bpy.data.curves.new(f"{example.name}/label", "FONT")
    label.body = (f"{example.settings.mode} ({example.name}): fitness {trajectory.fitness:.1f},"
                  f" {metrics.jumps} jumps, {metrics.forward_distance_m:+.2f} m")
    label.size = 0.035
    text = bpy.data.objects.new(f"{example.name}/label", label)
    text.location = (min(xs), 0.0, lift + LABEL_HEIGHT_M)
    text.rotation_euler = (1.5707963, 0.0, 0.0)  # facing the camera (-y)
    text.color = (0.1, 0.1, 0.1, 1.0)
    collection.objects.link(text)
    floor = bpy.data.objects.new(f"{example.name}/floor", sphere)
    floor.scale = (10.0, 0.2, 0.002)
    floor.location = (0.0, 0.3, lift - 0.002)
    floor.color = FLOOR_COLOUR
    collection.objects.link(floor)
    return min(xs), max(xs)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("examples", nargs="+", type=Path, help="example run folders, top first")
    parser.add_argument("--every", type=int, default=8, help="control frames between poses")
    parser.add_argument("--out", type=Path, required=True, help="the PNG to write")
    parser.add_argument("--width", type=int, default=1600, help="pixels")
    arguments = parser.parse_args(argv)

    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    collection = scene.collection
    # the bodies' mesh, as the add-on makes it
    sphere = load_addon().adapters.core_to_blender.unit_sphere_mesh("unit_sphere")
    low, high = float("inf"), float("-inf")
    for row, folder in enumerate(arguments.examples):
        example = load_example(folder)
        trajectory = example.replay()
        row_low, row_high = draw_row(example, trajectory, row, arguments.every, sphere, collection)
        low, high = min(low, row_low), max(high, row_high)

    margin = 0.1
    width_m = max(high - low + 2 * margin, MIN_WIDTH_M)
    top = LABEL_HEIGHT_M + 0.08
    bottom = -(len(arguments.examples) - 1) * ROW_SPACING_M - 0.05
    height_m = top - bottom
    camera_data = bpy.data.cameras.new("strobe")
    camera_data.type = "ORTHO"
    camera_data.ortho_scale = max(width_m, height_m)
    camera = bpy.data.objects.new("strobe", camera_data)
    camera.location = (0.5 * (low + high), -3.0, 0.5 * (top + bottom))
    camera.rotation_euler = (1.5707963, 0.0, 0.0)
    collection.objects.link(camera)
    scene.camera = camera
    scene.render.engine = "BLENDER_WORKBENCH"
    scene.display.shading.color_type = "OBJECT"
    scene.display.shading.light = "STUDIO"
    scene.render.resolution_x = arguments.width
    scene.render.resolution_y = max(2, round(arguments.width * height_m / width_m))
    scene.render.resolution_percentage = 100
    scene.render.film_transparent = False
    scene.world = bpy.data.worlds.new("strobe") if scene.world is None else scene.world
    scene.world.color = (1.0, 1.0, 1.0)
    scene.render.image_settings.file_format = "PNG"
    arguments.out.parent.mkdir(parents=True, exist_ok=True)
    scene.render.filepath = str(arguments.out.resolve())
    bpy.ops.render.render(write_still=True)
    print(f"wrote {arguments.out} ({scene.render.resolution_x}x{scene.render.resolution_y}, "
          f"{len(arguments.examples)} episodes, a pose every {arguments.every} frames)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
