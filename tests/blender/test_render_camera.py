"""The render's camera shows the jump: it follows the frog so that the frog
fills a good part of every frame (counted in the render's pixels), the whole
path stays an option, and every scene the add-on makes renders with F12."""

import bpy
import mathutils
import numpy as np
from blender_harness import tiny_frog
from bpy_extras.object_utils import world_to_camera_view

from tools.checkout import load_addon

EXAMPLE = "paper-muscle"
FROG_ROLES = ("BODY", "MUSCLE")
SHARE_PERCENT = 10  # of 1280x720 (128x72): the pixels are counted as a share of the frame


def example_scene():
    bpy.ops.wm.read_homefile(use_empty=True)
    assert bpy.ops.frog.load_example_run(example=EXAMPLE) == {"FINISHED"}
    return bpy.data.scenes[f"Example {EXAMPLE}"]


def render_default(scene, tmp_path, **options):
    """Render Jump with its default settings (one frame written: the stage set up)."""
    with bpy.context.temp_override(scene=scene):
        assert bpy.ops.frog.render_animation(
            filepath=str(tmp_path / "setup"), output="PNG",
            frame_step=scene.frame_end - scene.frame_start + 1, **options) == {"FINISHED"}


def frog_share(scene, tmp_path, frame):
    """The share of the frame the frog's pixels cover at `frame`: rendered
    with only the frog's bodies and muscles visible, on a transparent film."""
    scene.frame_set(frame)
    scene.render.filepath = str(tmp_path / f"only_frog_{frame:04d}.png")
    with bpy.context.temp_override(scene=scene):
        assert bpy.ops.render.render(write_still=True, scene=scene.name) == {"FINISHED"}
    image = bpy.data.images.load(scene.render.filepath)
    pixels = np.empty(image.size[0] * image.size[1] * 4, dtype=np.float32)
    image.pixels.foreach_get(pixels)
    bpy.data.images.remove(image)
    return float((pixels[3::4] > 0.5).mean())


def test_the_frog_fills_at_least_3_percent_of_every_frame_of_the_default_render(addon,
                                                                                 tmp_path):
    scene = example_scene()
    render_default(scene, tmp_path)
    assert (scene.render.resolution_x, scene.render.resolution_y) == (1280, 720)
    camera = scene.camera
    assert camera is not None and camera.animation_data.action is not None  # it follows
    # only the frog renders, against nothing
    for obj in scene.objects:
        obj.hide_render = obj.frog.role not in FROG_ROLES
    scene.render.film_transparent = True
    scene.render.use_stamp = False
    scene.render.resolution_percentage = SHARE_PERCENT
    shares = [frog_share(scene, tmp_path, frame)
              for frame in range(scene.frame_start, scene.frame_end + 1)]
    assert len(shares) == 201
    print(f"frog's share of the frame over {len(shares)} frames: min {min(shares):.2%},"
          f" median {float(np.median(shares)):.2%}, max {max(shares):.2%}")
    assert min(shares) >= 0.03, (min(shares), int(np.argmin(shares)))


def test_the_whole_path_is_still_an_option(addon, tmp_path):
    scene = example_scene()
    render_default(scene, tmp_path, framing="WHOLE_PATH")
    camera = scene.camera
    assert camera.animation_data is None or camera.animation_data.action is None
    light = scene.objects["frog_light"].matrix_world.translation
    for point in (light, *[obj.matrix_world.translation for obj in scene.objects
                           if obj.frog.role == "BODY"]):
        view = world_to_camera_view(scene, camera, mathutils.Vector(point))
        assert 0 < view.x < 1 and 0 < view.y < 1 and view.z > 0, (point, view)


def test_every_scene_the_add_on_makes_has_a_camera_that_renders(addon, tmp_path):
    stage = load_addon().adapters.stage
    bpy.ops.wm.read_homefile(use_empty=True)
    paper = bpy.context.scene
    assert paper.camera is None
    assert bpy.ops.frog.create_paper_frog() == {"FINISHED"}
    assert bpy.ops.frog.load_example_run(example=EXAMPLE) == {"FINISHED"}
    assert len(bpy.data.scenes) == 2
    for scene in bpy.data.scenes:
        assert scene.camera is not None and scene.camera.get(stage.CAMERA_MARK), scene.name
        scene.render.resolution_percentage = 10
        scene.eevee.taa_render_samples = 1  # the new scene's EEVEE: 64 take minutes on a CPU
        scene.render.filepath = str(tmp_path / f"{scene.name}.png")
        assert bpy.ops.render.render(write_still=True, scene=scene.name) == {"FINISHED"}
        assert (tmp_path / f"{scene.name}.png").exists()
        # the creature is in the picture before anything is rendered on a stage
        for obj in scene.objects:
            if obj.frog.role == "BODY":
                view = world_to_camera_view(scene, scene.camera, obj.matrix_world.translation)
                assert 0 < view.x < 1 and 0 < view.y < 1 and view.z > 0, (obj.name, view)


def test_the_light_comes_into_the_picture_when_the_frog_nears_it(addon, tmp_path):
    scene = example_scene()
    head = scene.frog_jump.head
    scene.frame_set(scene.frame_end)
    light = scene.objects["frog_light"]
    # the light moved to just ahead of where the jump ends
    light.location = head.matrix_world.translation + mathutils.Vector((0.4, 0.0, 0.0))
    render_default(scene, tmp_path)
    camera = scene.camera
    for frame in (scene.frame_start, scene.frame_end):
        scene.frame_set(frame)
        seen = world_to_camera_view(scene, camera, light.matrix_world.translation)
        inside = 0 < seen.x < 1 and 0 < seen.y < 1 and seen.z > 0
        # far at the start (2 m and more): out of the picture; near at the end: in it
        assert inside == (frame == scene.frame_end), (frame, seen)
        frog = world_to_camera_view(scene, camera, head.matrix_world.translation)
        assert 0 < frog.x < 1 and 0 < frog.y < 1 and frog.z > 0, (frame, frog)


def test_the_live_evolution_scene_gets_a_camera_from_its_preview(addon, tmp_path):
    """A frog built by hand has no camera; Evolve's baked preview gives its scene one."""
    scene = tiny_frog(tmp_path, generations=1)
    camera = scene.camera
    scene.camera = None
    bpy.data.objects.remove(camera)  # as if the frog had been built with Make Body
    assert bpy.ops.frog.evolve_start(name="live") == {"FINISHED"}
    assert scene.camera is not None
    scene.render.resolution_percentage = 10
    scene.render.filepath = str(tmp_path / "f12.png")
    scene.eevee.taa_render_samples = 1
    assert bpy.ops.render.render(write_still=True, scene=scene.name) == {"FINISHED"}
    assert (tmp_path / "f12.png").exists()
