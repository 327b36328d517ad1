"""A MuJoCo model made a muscled creature: gymnasium's hopper imported, given
muscles, evolved towards the light, baked and rendered in Blender.

    blender -b --python examples/import_hopper.py [-- --out out/hopper]
    .venv-bpy45/bin/python examples/import_hopper.py [--out out/hopper]

1. Import MuJoCo Model (MJCF) (File > Import, or the Model panel) reads
   gymnasium's hopper.xml from the installed package: its 4 bodies become
   their equivalent-inertia ellipsoids, its 3 hinges stay as they are, its
   planar root becomes the add-on's free root, and the report lists every such
   change (the Info log).
2. Each hinge gets an antagonist pair of via-point muscles, with the add-on's
   operators as the sidebar's buttons use them (Add Point at the 3D cursor in
   the active body, Add Muscle). Seen along the hinge's axis, a muscle keeps
   its moment arm's sign while its via point (on the parent) and insertion
   (on the child) stay between 0 and 180 degrees apart on one side; the
   hopper's hinges turn through up to 150 degrees, so one muscle starts
   MARGIN_DEG past one end of that window and the other MARGIN_DEG short of
   the other end, each moving through the window as the hinge turns.
3. Validate (the moment arms over each hinge's range: no sign flip), export,
   evolve with ESP towards the light, bake and render.
With FROG_EXAMPLE_QUICK=1 the budget is seconds (how `make test` runs it).
"""

import importlib.util
import math
import sys
from pathlib import Path

import bpy
import mathutils

sys.path.insert(0, str(Path(__file__).resolve().parent))  # Blender does not add it
from blender_addon import bake_and_render, evolve, new_file, run, validate_or_exit  # noqa: E402

MARGIN_DEG = 10.0  # how far each muscle's via-insertion angle stays from 0 and 180 degrees
LEVER_M = 0.08  # via point and insertion this far from the hinge
ORIGIN_M = 0.2  # the origin this far up the parent, beside the via point
MAX_FORCE_N = 3000.0  # U: the hopper weighs 36 kg and its motors give 100-200 N m


def hopper_path() -> Path:
    """gymnasium's hopper, from the installed package (never imported)."""
    found = importlib.util.find_spec("gymnasium")
    if found is None:
        raise SystemExit("gymnasium is not installed: pip install -r requirements/bpy45.txt")
    return Path(found.origin).parent / "envs" / "mujoco" / "assets" / "hopper.xml"


def select_only(obj):
    bpy.ops.object.select_all(action="DESELECT")
    obj.select_set(True)
    bpy.context.view_layer.objects.active = obj


def add_point(scene, body, name, position):
    scene.cursor.location = position
    select_only(body)
    bpy.ops.frog.add_point(name=name)


def add_antagonists(scene, joint):
    """Two via-point muscles across `joint` (an empty of the imported model):
    in the plane across its axis, angles counted about the axis from the
    direction towards the parent's centre; a positive hinge angle turns the
    child's insertion the same way, so the via-insertion angle s runs over
    s0 + [low, high]. s in (0, 180) for one muscle and (-180, 0) for the other."""
    frog = joint.frog
    parent, child = frog.parent_body, frog.child_body
    anchor = joint.matrix_world.translation.copy()
    # the hinge's axis is the empty's local frog.axis (the import's: Z)
    local_axis = mathutils.Vector([float(frog.axis == a) for a in "XYZ"])
    axis = (joint.matrix_world.to_quaternion() @ local_axis).normalized()
    towards = parent.matrix_world.translation - anchor
    first = (towards - towards.dot(axis) * axis).normalized()
    second = axis.cross(first)

    def at(angle_deg, distance):
        angle = math.radians(angle_deg)
        return anchor + distance * (math.cos(angle) * first + math.sin(angle) * second)

    low, high = math.degrees(frog.range_min), math.degrees(frog.range_max)
    muscles = []
    for suffix, start in (("a", MARGIN_DEG - low), ("b", -MARGIN_DEG - high)):
        name = f"{joint.name}_{suffix}"
        add_point(scene, parent, f"{name}:origin", at(0.0, ORIGIN_M) + LEVER_M * 0.2 * second)
        add_point(scene, parent, f"{name}:via", at(0.0, LEVER_M))
        add_point(scene, child, f"{name}:insertion", at(start, LEVER_M))
        bpy.ops.frog.add_muscle(name=name,
                                points=f"{name}:origin, {name}:via, {name}:insertion")
        muscle = bpy.data.objects[name]
        length = ORIGIN_M + abs(2 * LEVER_M * math.sin(math.radians(start) / 2))
        # the presets' rule: no force at 40 % shortening or at 10 lengths per second
        muscle.frog.max_force = MAX_FORCE_N
        muscle.frog.elastic_k = 1.0 / (0.6 * length)
        muscle.frog.viscous_b = 1.0 / (10.0 * length)
        muscles.append(name)
    return muscles


def main(argv):
    out = new_file(argv, "out/hopper", __doc__.splitlines()[0])
    scene = bpy.context.scene

    # 1. Import: the report (printed in background mode) lists what changed.
    bpy.ops.frog.import_mjcf(filepath=str(hopper_path()))
    joints = sorted((o for o in scene.objects if o.frog.role == "JOINT"), key=lambda o: o.name)
    print(f"import_hopper: imported {len(joints)} hinges: {', '.join(j.name for j in joints)}")

    # 2. An antagonist pair of via-point muscles on every hinge; muscle control.
    muscles = [name for joint in joints for name in add_antagonists(scene, joint)]
    scene.frog_jump.control_mode = "muscle"
    scene.frog_jump.symmetric = False  # a hopper has no left and right
    print(f"import_hopper: added {len(muscles)} muscles: {', '.join(muscles)}")

    # 3. Validate (moment arms included), export, evolve towards the light, bake, render.
    validate_or_exit()
    bpy.ops.frog.export_mjcf(filepath=str(out / "hopper.xml"))
    blend = out / "hopper.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    evolve(scene, "hopper", generations=5, hidden_units=8)
    bake_and_render(blend, "hop")
    print(f"import_hopper: outputs in {out}")


if __name__ == "__main__":
    run(main)
