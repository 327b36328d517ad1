"""Pictures of the Frog sidebar in a real Blender window: docs/figures/ui_*.png.

    python -m tools.ui_screenshots [--out docs/figures]

Needs root (the Blender program of `make blender-app`, Debian 13's Blender
4.3, runs in its Debian root under Xvfb). It makes what it needs first
(`make blender-app extension blender-app-site`), installs the extension zip
into a fresh user folder, opens a 1600x1700 window and walks the workflow:
Create Paper Frog, Validate (showing a warning), a joint's Muscle Analysis with its chart,
Evolve (captured while running), the run's end (Bake and Render). Each
picture is the 3D View with the sidebar's Frog tab, taken from the X screen
(`xwd`; Blender's own screenshot is black under Xvfb).

Inside Blender this file is the session itself (tools/blender_window.py drives
it); an error in any step, timer or draw handler fails the command.
"""

import sys
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
# tall enough for the whole Frog tab, every panel open, without scrolling
SCREEN = "1600x1700x24"


# --- on the host ------------------------------------------------------------


def main(argv=None):
    import argparse
    import json
    import subprocess
    import tempfile

    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, default=REPO_ROOT / "docs" / "figures")
    args = parser.parse_args(argv)
    out = args.out.resolve()
    if not out.is_relative_to(REPO_ROOT):
        parser.error(f"--out must be inside the checkout ({REPO_ROOT}): Blender sees only that")
    subprocess.run(["make", "-s", "blender-app", "extension", "blender-app-site"], cwd=REPO_ROOT,
                   check=True)
    (REPO_ROOT / "out").mkdir(exist_ok=True)
    with tempfile.TemporaryDirectory(dir=REPO_ROOT / "out", prefix="ui-screenshots-") as work:
        results = Path(work) / "results.json"
        inside = lambda path: f"/frog/{Path(path).relative_to(REPO_ROOT)}"  # noqa: E731
        done = subprocess.run(
            ["bash", "tools/blender_app.sh", "exec", "env", f"FROG_XVFB_SCREEN={SCREEN}", "bash",
             "tools/blender_user.sh", "--xvfb",
             "blender", "-noaudio", "--factory-startup", "--python", "tools/ui_screenshots.py",
             "--", inside(results), inside(out)], cwd=REPO_ROOT)
        if done.returncode != 0 or not results.exists():
            print("error: the Blender session failed (its output is above)", file=sys.stderr)
            return 1
        document = json.loads(results.read_text())
    if document["errors"]:
        print("error: the Blender session raised:\n" + "\n".join(document["errors"]),
              file=sys.stderr)
        return 1
    for name in document["values"]["pictures"]:
        print(out / name)
    return 0


# --- inside Blender -----------------------------------------------------------


def session(driver, work, out):
    import math

    import bpy
    import mathutils

    from tools import blender_window

    pictures = []

    def shoot(name):
        yield from driver.wait_redraws(3)
        area, _region, _space = driver.view3d()
        driver.screenshot(out / name, area)
        pictures.append(name)

    def frame_the_frog():
        _area, _region, space = driver.view3d()
        # a three-quarter view from the frog's left, a little above
        space.region_3d.view_rotation = mathutils.Euler(
            (math.radians(65), 0.0, math.radians(20))).to_quaternion()
        with driver.override():
            bpy.ops.object.select_all(action="DESELECT")
            for obj in bpy.context.scene.objects:
                if obj.frog.role == "BODY":
                    obj.select_set(True)
            bpy.ops.view3d.view_selected()
        space.region_3d.view_distance *= 1.4  # a margin around the frog

    blender_window.enable_installed()
    bpy.context.preferences.view.smooth_view = 0  # views change at once, not animated
    yield
    with driver.override():
        bpy.ops.object.select_all(action="SELECT")
        bpy.ops.object.delete()
        bpy.ops.frog.create_paper_frog()
    yield from driver.sidebar("Frog")
    frame_the_frog()
    scene = bpy.context.scene
    torso = scene.objects["torso"]
    bpy.context.view_layer.objects.active = torso
    yield from shoot("ui_model.png")

    # a warning to show: the knee's hinge 30 cm along its own axis (the same
    # motion, far from both bodies); put back and validated again afterwards
    knee = scene.objects["knee.L"]
    knee.location.y += 0.3
    bpy.context.view_layer.update()
    with driver.override():
        bpy.ops.frog.validate()
    yield from shoot("ui_validation.png")
    knee.location.y -= 0.3
    bpy.context.view_layer.update()
    with driver.override():
        bpy.ops.frog.validate()

    bpy.context.view_layer.objects.active = knee
    analysis = blender_window.submodule("panels.analysis")
    yield from driver.wait_until(lambda: analysis.LIVE.target == "knee.L" and analysis.LIVE.curves,
                                 "the analysis of knee.L")
    yield from shoot("ui_muscle_analysis.png")

    scene.frog_jump.environment.episode_steps = 60
    evolution = scene.frog_jump.evolution
    evolution.generations = 1000  # cancelled once pictured
    evolution.subpop_size = 4
    evolution.trials_per_neuron = 2
    evolution.preview_every = 2
    bpy.ops.wm.save_as_mainfile(filepath=str(work / "ui-screenshots.blend"))
    progress = bpy.context.window_manager.frog_progress
    bpy.context.view_layer.objects.active = torso
    with driver.override():
        assert bpy.ops.frog.evolve_start(name="screenshots") == {"FINISHED"}
    yield from driver.wait_until(lambda: progress.generation >= 3, "generation 3")
    yield from shoot("ui_evolution_running.png")
    assert progress.state == "running", progress.state
    with driver.override():
        assert bpy.ops.frog.evolve_cancel() == {"FINISHED"}
        assert bpy.ops.frog.bake() == {"FINISHED"}
    scene.frame_set(scene.frame_start + (scene.frame_end - scene.frame_start) // 2)
    frame_the_frog()
    yield from shoot("ui_bake_render.png")
    driver.record("pictures", pictures)


def in_blender():
    sys.path.insert(0, str(REPO_ROOT))
    from tools import blender_window

    results, out = blender_window.script_arguments()
    driver = blender_window.WindowDriver(results)
    driver.run(session(driver, Path(results).parent, Path(out)))


if __name__ == "__main__":
    if "bpy" in sys.modules:  # `blender --python tools/ui_screenshots.py`
        in_blender()
    else:
        sys.exit(main())
