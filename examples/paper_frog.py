"""The paper's frog in Blender, end to end: create, validate, export, evolve, bake, render.

    blender -b --python examples/paper_frog.py [-- --out out/paper_frog]
    .venv-bpy45/bin/python examples/paper_frog.py [--out out/paper_frog]

Every step is one of the add-on's operators (`bpy.ops.frog.*`), as a button
in the sidebar's Frog tab would run it; in background mode `evolve_start`
runs to the end and prints its progress. Outputs: the MJCF, the .blend (it
renders as it is: F12), the run folder and a video. With FROG_EXAMPLE_QUICK=1
the budget is seconds and a few PNG frames replace the video (how `make test`
runs it).
"""

import sys
from pathlib import Path

import bpy

sys.path.insert(0, str(Path(__file__).resolve().parent))  # Blender does not add it
from blender_addon import bake_and_render, evolve, new_file, run, validate_or_exit  # noqa: E402


def main(argv):
    out = new_file(argv, "out/paper_frog", __doc__.splitlines()[0])

    # 1. The paper's frog as editable objects: bodies, joints, muscles, eyes, light.
    bpy.ops.frog.create_paper_frog()
    scene = bpy.context.scene
    scene.frog_jump.control_mode = "muscle"  # or "skeleton": joint-angle servos

    # 2. Validate: every problem is listed by object (the panel's list);
    #    warnings (the paper knee's weak extension) do not block export.
    validate_or_exit()

    # 3. Export the MJCF (MuJoCo compiles it first; nothing is written if it fails).
    bpy.ops.frog.export_mjcf(filepath=str(out / "paper_frog.xml"))

    # 4. Evolve: the paper's ESP (Table 2) for a few generations. The run
    #    folder goes next to the saved .blend: save first.
    blend = out / "paper_frog.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    evolve(scene, "paper_frog", generations=5, hidden_units=20)

    # 5. Bake the best frog into keyframes and render it on the stage (floor,
    #    contact shadow, light marker, 1280x720 at 60 fps): the video `jump`.
    bake_and_render(blend, "jump")
    print(f"paper_frog: outputs in {out}")


if __name__ == "__main__":
    run(main)
