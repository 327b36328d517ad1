"""`make demo`: the whole pipeline, headless, in Blender as a Python module.

    .venv-bpy45/bin/python -m tools.demo [--out out/demo] [--generations 20] [--mode muscle]

1. builds the paper's frog as editable objects (`frog.create_paper_frog`),
   exports its MJCF (`frog.export_mjcf`), saves the .blend;
2. evolves it live with ESP (`frog.evolve_start`; the paper's Table 2
   settings but a short budget of generations), with a progress bar, and
   bakes its best frog into keyframes (`frog.bake`), with the head's path as
   a curve;
3. loads a shipped example run (`--example`; by default `paper-muscle`,
   docs/results.md's best muscle frog of 10 seeds, with the paper's repeated jumps:
   `frog.load_example_run`), which replays it without evolving, checked bit
   for bit against its recorded fitness, and bakes it in a scene of its own;
4. renders that scene with Workbench on the render stage
   (`frog.render_animation`: floor, contact shadow, light marker, 1280x720,
   every 2nd frame at 30 fps), a still of the frame where the head is
   highest (half size), and plots its head's trajectory, side view, like the
   paper's Fig. 3, so that the viewer sees the repeated jumps at once; saves
   the .blend with both scenes and checks that F12 renders each of them;
5. prints the folder holding the outputs.

The add-on is loaded from this checkout (tools/checkout.py, as the Blender
tests load it) and registered as an extension would be.
"""

import argparse
import importlib
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def plot_head_trajectory(trajectory, path, title):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    head = trajectory.head_position_m
    light = trajectory.light_position_m
    figure, axes = plt.subplots(figsize=(8, 3.2), dpi=120)
    axes.plot(head[:, 0], head[:, 2], color="tab:green", lw=1.8, label="head")
    axes.plot(head[0, 0], head[0, 2], "o", color="tab:green", label="start")
    axes.set_xlabel("forward, towards the light (m)")
    axes.set_ylabel("height (m)")
    axes.set_title(title)
    axes.axhline(0.0, color="0.5", lw=0.8)
    axes.annotate(f"light at x = {light[0]:.1f} m", xy=(0.99, 0.92), xycoords="axes fraction",
                  ha="right", color="tab:orange")
    axes.set_aspect("equal", adjustable="datalim")
    axes.legend(loc="upper left")
    figure.tight_layout()
    figure.savefig(path)
    plt.close(figure)


def render_still(scene, frame, path):
    """The scene as saved (its stage and camera), at `frame`, half size."""
    import bpy

    render = scene.render
    saved = render.filepath, render.resolution_percentage
    scene.frame_set(frame)
    render.filepath, render.resolution_percentage = str(path), 50
    try:
        bpy.ops.render.render(write_still=True, scene=scene.name)
    finally:
        render.filepath, render.resolution_percentage = saved


def f12_checked(out):
    """Every scene of the saved file renders as F12 would (its own camera,
    engine and settings; for speed a tenth of the size and, in EEVEE, one
    sample: 64 take minutes on a CPU), or the demo stops saying which."""
    import bpy

    for index, scene in enumerate(bpy.data.scenes):
        if scene.camera is None:
            raise SystemExit(f"demo: scene {scene.name!r} has no camera: F12 cannot render it")
        render = scene.render
        saved = render.filepath, render.resolution_percentage, scene.eevee.taa_render_samples
        render.filepath, render.resolution_percentage = str(out / f"f12_scene{index}.png"), 10
        scene.eevee.taa_render_samples = 1
        try:
            bpy.ops.render.render(write_still=True, scene=scene.name)
        finally:
            render.filepath, render.resolution_percentage, scene.eevee.taa_render_samples = saved
        print(f"demo: F12 renders scene {scene.name!r} (camera {scene.camera.name})", flush=True)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "out" / "demo")
    parser.add_argument("--generations", type=int, default=10,
                        help="ESP generations (the paper: 100; the demo's default is short)")
    parser.add_argument("--mode", choices=("muscle", "skeleton"), default="muscle")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--example", type=Path,
                        default=ROOT / "examples" / "runs" / "paper-muscle",
                        help="the example run whose jump the video, still and plot show")
    parser.add_argument("--resolution", type=int, nargs=2, default=(1280, 720))
    parser.add_argument("--frame-step", type=int, default=2,
                        help="render every this many frames (the video keeps real time: "
                        "2 gives 30 fps)")
    args = parser.parse_args(argv)
    out = args.out.resolve()
    out.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()

    import bpy
    from tqdm import tqdm

    from tools.checkout import load_addon

    addon = load_addon()
    addon.register()
    session_module = addon.operators.session
    trajectory_module = importlib.import_module(f"{addon.__name__}.frog_addon.sim.trajectory")

    print(f"demo: Blender {bpy.app.version_string} (bpy module), {os.cpu_count()} cores,"
          f" output in {out}", flush=True)
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    scene.frog_jump.control_mode = args.mode
    bpy.ops.frog.create_paper_frog()
    bpy.ops.frog.export_mjcf(filepath=str(out / f"paper_frog_{args.mode}.xml"))
    blend = out / "frog.blend"
    run_name = f"{args.mode}-seed{args.seed}-{args.generations}gen"
    run_folder = out / "frog_frog_runs" / run_name
    if run_folder.exists():
        import shutil

        shutil.rmtree(run_folder)  # the demo's own earlier output: start afresh
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))

    evolution = scene.frog_jump.evolution
    evolution.generations = args.generations
    evolution.seed = args.seed
    evolution.preview_every = 0
    bpy.ops.frog.evolve_start(name=run_name, wait=False)
    session = session_module.SESSIONS.active
    session.interval_s = 0.05  # this loop pumps every 50 ms, as Blender's timer would
    progress = bpy.context.window_manager.frog_progress
    with tqdm(total=args.generations, unit="gen", desc=f"evolving ({args.mode})") as bar:
        while session.pump():
            if progress.generation > bar.n:
                bar.update(progress.generation - bar.n)
                bar.set_postfix_str(f"best {progress.best_fitness:.1f} m,"
                                    f" {progress.evaluations_per_s:.0f} evals/s")
            time.sleep(0.05)
        bar.update(progress.generation - bar.n)
    session_module.SESSIONS.active = None
    status = session.run.poll()
    if status.state != "finished":
        raise SystemExit(f"demo: the evolution ended {status.state}: {status.error}")

    bpy.ops.frog.bake()  # already baked by the run's final preview: this re-bake is a no-op
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))

    live = trajectory_module.load_trajectory(session.run.folder)

    example_runs = importlib.import_module(f"{addon.__name__}.frog_addon.evolve.example_runs")
    example = example_runs.load_example(args.example)
    print(f"demo: loading the example run {example.name}: {example.description}", flush=True)
    bpy.ops.frog.load_example_run(folder=str(args.example))
    example_scene = bpy.data.scenes[f"Example {example.name}"]
    trajectory = example.replay()
    plot = out / "head_trajectory.png"
    plot_head_trajectory(
        trajectory, plot,
        f"example run {example.name} ({example.settings.mode}, {example.source['generation']}"
        f" generations): fitness {trajectory.fitness:.1f} m (lower is better)",
    )
    print(f"demo: rendering the example's video (Workbench, scene {example_scene.name!r})...",
          flush=True)
    video_stem = out / "jump"
    for old in out.glob("jump*.mp4"):
        old.unlink()
    with bpy.context.temp_override(scene=example_scene):
        bpy.ops.frog.render_animation(filepath=str(video_stem), output="VIDEO",
                                      resolution_x=args.resolution[0],
                                      resolution_y=args.resolution[1],
                                      frame_step=args.frame_step)
    videos = sorted(out.glob("jump*.mp4"))
    still = out / "still.png"
    render_still(example_scene,
                 example_scene.frame_start + int(trajectory.head_position_m[:, 2].argmax()), still)
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    f12_checked(out)
    longest_stall_ms = progress.longest_stall_ms
    addon.unregister()

    print(f"\ndemo: done in {time.perf_counter() - started:.0f} s")
    for label, shown in ((f"live, {args.generations} gen", live), (example.name, trajectory)):
        head = shown.head_position_m
        standing_still = (shown.n_frames - 1) * float(
            ((shown.light_position_m - head[0]) ** 2).sum() ** 0.5)
        print(f"  {label:17} fitness {shown.fitness:.1f} m (summed head-to-light distance"
              f" over {shown.n_frames - 1} steps; standing still scores {standing_still:.1f});"
              f" head {head[-1, 0] - head[0, 0]:+.3f} m towards the light, highest"
              f" {head[:, 2].max():.3f} m")
    print(f"  evaluations       {status.evaluations} in {status.generation} generations (live),"
          f" longest UI stall {longest_stall_ms:.0f} ms")
    print(f"  .blend            {blend}")
    print(f"  run folder        {session.run.folder}")
    print(f"  video             {videos[-1] if videos else '(none)'}")
    print(f"  still (head high) {still}")
    print(f"  head trajectory   {plot}")
    print(f"\noutputs in {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
