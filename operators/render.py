"""Render the baked jump: the stage (adapters/stage.py), then the frames.

``frog.render_animation`` sets up the render stage around the baked head path
(floor, shadows, light marker, world, camera, 1280x720, Workbench by default)
and keeps it in the scene, so that the saved file renders the same picture
with F12 or ``bpy.ops.render.render()``; then it renders the baked frames to
an MP4 or PNG frames. Only the output (file, format, frame step) is put back
afterwards. Progress: the cursor's counter in Blender's interface, one line
per frame with an ETA in background mode.
"""

import os
import time
from pathlib import Path

import bpy
from bpy.props import EnumProperty, IntProperty, StringProperty

from ..adapters import core_to_blender, stage

ENGINES = (
    ("BLENDER_WORKBENCH", "Workbench", "Fast preview: object colours, soft shadows"),
    ("EEVEE", "EEVEE", "Real-time renderer: lit materials, soft shadows (slower)"),
    ("CYCLES", "Cycles", "Path traced (slow on a CPU)"),
)


class FROG_OT_render_animation(bpy.types.Operator):
    """Render the baked jump on a stage (floor, shadows, light marker), framed by a camera"""

    bl_idname = "frog.render_animation"
    bl_label = "Render Jump"
    bl_options = {"REGISTER", "UNDO"}

    filepath: StringProperty(name="Output", subtype="FILE_PATH", default="//frog_render/",
                             description="Folder (PNG frames) or file stem (video)")
    output: EnumProperty(
        name="Output",
        items=(("VIDEO", "Video (MP4)", "One H.264 video"), ("PNG", "PNG Frames", "One per frame")),
        default="VIDEO",
    )
    view: EnumProperty(name="View", items=stage.VIEWS, default="TOWARDS_LIGHT")
    framing: EnumProperty(name="Framing", items=stage.FRAMINGS, default="FOLLOW")
    engine: EnumProperty(name="Engine", items=ENGINES, default="BLENDER_WORKBENCH")
    resolution_x: IntProperty(name="Width", default=stage.RESOLUTION[0], min=16)
    resolution_y: IntProperty(name="Height", default=stage.RESOLUTION[1], min=16)
    frame_step: IntProperty(name="Frame Step", default=1, min=1,
                            description="Render every this many frames (the video keeps "
                            "real time)")

    def execute(self, context):
        scene = context.scene
        if not core_to_blender.head_paths(scene):
            self.report({"ERROR"}, "Nothing baked yet: bake a run first")
            return {"CANCELLED"}
        if self.output == "VIDEO" and not bpy.app.build_options.codec_ffmpeg:
            self.report({"ERROR"}, "This Blender has no FFmpeg; render PNG frames instead")
            return {"CANCELLED"}
        engine = stage.eevee_engine() if self.engine == "EEVEE" else self.engine
        stage.set_up_stage(context, self.view, engine, (self.resolution_x, self.resolution_y),
                           self.framing)
        try:
            written = render_frames(context, self.filepath, self.output, self.frame_step)
        except OSError as error:
            self.report({"ERROR"}, f"Cannot write the render: {error}")
            return {"CANCELLED"}
        self.report({"INFO"}, f"Rendered {written} ({scene.frame_start}-{scene.frame_end})")
        return {"FINISHED"}


def render_frames(context, filepath, output, frame_step):
    """Render the scene's frames with its own settings to `filepath`; the
    scene's output settings are put back afterwards."""
    scene = context.scene
    render = scene.render
    saved = {
        "filepath": render.filepath, "fps_base": render.fps_base,
        "frame_step": scene.frame_step, "file_format": render.image_settings.file_format,
        # Blender 5 picks image or video output first (media_type), then the format
        "media_type": getattr(render.image_settings, "media_type", None),
    }
    scene.frame_step = frame_step
    target = bpy.path.abspath(filepath)
    if output == "VIDEO":
        Path(target).parent.mkdir(parents=True, exist_ok=True)
        set_output_format(render.image_settings, "VIDEO", "FFMPEG")
        # every frame_step-th frame: a video at fps / frame_step keeps real time
        render.fps_base = render.fps_base * frame_step
        render.ffmpeg.format = "MPEG4"
        render.ffmpeg.codec = "H264"
        render.filepath = target
    else:
        Path(target).mkdir(parents=True, exist_ok=True)
        set_output_format(render.image_settings, "IMAGE", "PNG")
        render.filepath = os.path.join(target, "frame_")
    progress = FrameProgress(context, len(range(scene.frame_start, scene.frame_end + 1,
                                                frame_step)))
    bpy.app.handlers.render_post.append(progress)
    try:
        bpy.ops.render.render(animation=True, scene=scene.name)
        written = render.frame_path(frame=scene.frame_start) if output == "VIDEO" else target
    finally:
        bpy.app.handlers.render_post.remove(progress)
        progress.end()
        render.filepath, render.fps_base = saved["filepath"], saved["fps_base"]
        set_output_format(render.image_settings, saved["media_type"], saved["file_format"])
        scene.frame_step = saved["frame_step"]
    return written


class FrameProgress:
    """A render_post handler counting rendered frames: the cursor's counter
    in the interface, a line with the ETA per frame in background mode."""

    def __init__(self, context, n_frames):
        self.n_frames = n_frames
        self.done = 0
        self.started = time.perf_counter()
        self.window_manager = None if bpy.app.background else context.window_manager
        if self.window_manager is not None:
            self.window_manager.progress_begin(0, n_frames)

    def __call__(self, scene, *_args):
        self.done += 1
        if self.window_manager is not None:
            self.window_manager.progress_update(self.done)
            return
        per_frame = (time.perf_counter() - self.started) / self.done
        print(f"frog: rendered frame {scene.frame_current} ({self.done}/{self.n_frames}),"
              f" {per_frame:.2f} s a frame, ETA {per_frame * (self.n_frames - self.done):.0f} s",
              flush=True)

    def end(self):
        if self.window_manager is not None:
            self.window_manager.progress_end()


def set_output_format(image_settings, media_type, file_format):
    if media_type is not None and hasattr(image_settings, "media_type"):
        image_settings.media_type = media_type
    image_settings.file_format = file_format


classes = (FROG_OT_render_animation,)

register, unregister = bpy.utils.register_classes_factory(classes)
