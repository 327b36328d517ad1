"""Give an example script the add-on's operators (`bpy.ops.frog.*`), and the
steps the Blender examples share: `run(main)`, `new_file(argv, default_out)`,
`validate_or_exit()`, `evolve(...)`, `bake_and_render(blend, video)`.

In a Blender that has the Frog Jump extension installed and enabled, the
operators are there already and this does nothing. Otherwise (the bpy module
of the project's venvs, or a Blender without the extension) it imports this
checkout as the package `frog_jump`, the extension's id, the way Blender
imports an extension (`tools/checkout.py`, which the tests use too), and
registers it. A Blender binary then also needs
mujoco on its Python path: install the extension, or run `make blender-site`
(README.md, "Running the Blender tests in a real Blender"), whose folder this
adds to the path as the test runner does.
"""

import argparse
import os
import shutil
import sys
from pathlib import Path

import bpy

REPO_ROOT = Path(__file__).resolve().parents[1]
QUICK = os.environ.get("FROG_EXAMPLE_QUICK") == "1"


def enable_addon():
    """Make bpy.ops.frog usable; returns the add-on's package where this
    loaded it, else None (the installed extension is used)."""
    if hasattr(bpy.types, "FROG_OT_create_paper_frog"):
        return None
    if str(REPO_ROOT) not in sys.path:
        sys.path.insert(0, str(REPO_ROOT))  # for tools.checkout: a Blender binary does not add it
    from tools.checkout import blender_site, load_addon

    site = blender_site()
    if site.is_dir() and str(site) not in sys.path:
        sys.path.insert(0, str(site))  # mujoco for a Blender binary's own Python
    addon = load_addon()
    addon.register()
    return addon


def run(main):
    """main(arguments) with the add-on's operators: the script's own arguments
    (after `--` in a Blender binary); afterwards the add-on is unregistered if
    this loaded it (the bpy module can hang at exit otherwise)."""
    addon = enable_addon()
    try:
        main(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:])
    finally:
        if addon is not None:
            addon.unregister()


def new_file(argv, default_out, description):
    """The script's --out folder (made if missing) from its arguments; the
    scene starts empty, as Blender's File > New > General without its cube."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--out", type=Path, default=Path(default_out))
    out = parser.parse_args(argv).out.resolve()
    out.mkdir(parents=True, exist_ok=True)
    bpy.ops.wm.read_homefile(use_empty=True)
    return out


def validate_or_exit():
    """Validate, as the panel's button does: print every problem (each names
    its object), exit on an error; warnings do not block export."""
    bpy.ops.frog.validate()
    problems = bpy.context.window_manager.frog_problems
    for problem in problems:
        print(problem.message)
    if any(problem.severity == "error" for problem in problems):
        raise SystemExit(1)


def evolve(scene, name, generations, hidden_units):
    """Evolve the scene's creature with ESP in the run `name` (its folder next
    to the saved .blend; the same example's earlier run is replaced),
    with FROG_EXAMPLE_QUICK=1 on a budget of seconds. In background mode
    `evolve_start` runs to the end and prints its progress."""
    evolution = scene.frog_jump.evolution
    evolution.generations, evolution.hidden_units = generations, hidden_units
    evolution.preview_every = 0  # no live previews: nobody watches in background mode
    if QUICK:
        scene.frog_jump.environment.episode_steps = 30
        evolution.generations, evolution.subpop_size = 1, 4
        evolution.trials_per_neuron, evolution.hidden_units = 2, 3
    blend = Path(bpy.data.filepath)
    shutil.rmtree(blend.parent / f"{blend.stem}_frog_runs" / name, ignore_errors=True)
    bpy.ops.frog.evolve_start(name=name)


def bake_and_render(blend, video):
    """Bake the best frog into keyframes (the run's end baked it already;
    baking again replaces the keys, never adds to them), render it on the
    stage (floor, contact shadow, light marker, 1280x720 at 60 fps) as
    `video` beside the .blend, with FROG_EXAMPLE_QUICK=1 a few small PNG
    frames in frames/ instead, and save the .blend."""
    bpy.ops.frog.bake()
    if QUICK:
        bpy.ops.frog.render_animation(filepath=str(blend.parent / "frames"), output="PNG",
                                      resolution_x=320, resolution_y=180, frame_step=15)
    else:
        bpy.ops.frog.render_animation(filepath=str(blend.parent / video), output="VIDEO")
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
