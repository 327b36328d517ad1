"""Bake speed and UI responsiveness, measured side by side in one run, in the
bpy module (Blender 4.5 or 5.3, background mode).

  .venv-bpy45/bin/python -m lab.bench_bake --repeats 5
  .venv-bpy53/bin/python -m lab.bench_bake --repeats 5 --skip-stall

1. Bake: the add-on's bake (F-curves filled with keyframe_points.add +
   foreach_set) of one replayed paper-frog trajectory (16 bodies, 201 frames,
   location + quaternion, plus 22 muscle activations and colours) against the
   per-frame way most scripts do it: at every frame set each body's transform
   and each muscle's activation and colour, and call keyframe_insert for each
   (the same channels). Target: >= 20x.
2. UI stall: a paper-sized evolution (100 networks a generation, 200 steps)
   runs in its worker thread while the main thread does what Blender's timer
   would: every 50 ms it calls the session's pump() (draining events, updating
   the panel, baking a preview every generation in slices of about 10 ms).
   The stall is how late each pump comes beyond the 50 ms asked for, or how
   long one takes; longest and median are printed.
   Target: longest < 50 ms.

Medians over --repeats; the machine is shared and noisy. Ratios print last.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time

import bpy
import numpy as np

from tools.checkout import load_addon


def paper_scene():
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.frog.create_paper_frog()
    return bpy.context.scene


def a_trajectory(addon):
    """A real replay of a random network on the paper frog."""
    core = addon.frog_addon
    from importlib import import_module

    mjcf = import_module(f"{core.__name__}.sim.mjcf")
    trajectory = import_module(f"{core.__name__}.sim.trajectory")
    evaluation = import_module(f"{core.__name__}.sim.evaluation")
    compiled = mjcf.build_model(import_module(f"{core.__name__}.model.presets").paper_frog())
    shape = evaluation.ControlIO.of(compiled.layout, True).network_shape(20)
    genome = np.random.default_rng(3).uniform(-6, 6, (20, shape.genome_length))
    return trajectory.replay(compiled, genome, True), compiled


def naive_bake(scene, trajectory, spec, scale=1.0):
    import mathutils

    objects = [scene.objects[name] for name in trajectory.body_names]
    muscles = [(i, scene.objects[name]) for i, name in enumerate(trajectory.actuator_names)]
    bodies = {b.name: b for b in spec.bodies}
    for obj in objects:
        obj.rotation_mode = "QUATERNION"
    for frame in range(trajectory.n_frames):
        for index, obj in enumerate(objects):
            body = bodies[obj.name]
            rest = mathutils.Matrix.LocRotScale(mathutils.Vector(body.position_m),
                                                mathutils.Quaternion(body.quaternion), None)
            pose = mathutils.Matrix.LocRotScale(
                mathutils.Vector(trajectory.body_position_m[frame, index]),
                mathutils.Quaternion(trajectory.body_quaternion_wxyz[frame, index]), None)
            location, rotation, _ = (pose @ rest.inverted() @ obj.matrix_basis).decompose()
            obj.location, obj.rotation_quaternion = location, rotation
            obj.keyframe_insert("location", frame=scene.frame_start + frame)
            obj.keyframe_insert("rotation_quaternion", frame=scene.frame_start + frame)
        for index, obj in muscles:
            activation = float(trajectory.control[frame, index])
            obj["frog_activation"] = activation
            obj.keyframe_insert('["frog_activation"]', frame=scene.frame_start + frame)
            obj.color = (0.55 + 0.35 * activation, 0.55 - 0.35 * activation, 0.55, 1.0)
            obj.keyframe_insert("color", frame=scene.frame_start + frame)


def clear_animation(scene):
    for obj in scene.objects:
        obj.animation_data_clear()
    for action in list(bpy.data.actions):
        bpy.data.actions.remove(action)


def bench_bake(addon, repeats):
    scene = paper_scene()
    trajectory, compiled = a_trajectory(addon)
    spec_module = __import__(f"{addon.frog_addon.__name__}.model.presets", fromlist=["paper_frog"])
    spec = spec_module.paper_frog()
    fast, slow = [], []
    for _ in range(repeats):
        started = time.perf_counter()
        addon.adapters.core_to_blender.bake_trajectory(bpy.context, trajectory, spec)
        fast.append(time.perf_counter() - started)
        addon.adapters.core_to_blender.clear_bake(bpy.context)
        clear_animation(scene)
        started = time.perf_counter()
        naive_bake(scene, trajectory, spec)
        slow.append(time.perf_counter() - started)
        clear_animation(scene)
    return statistics.median(fast), statistics.median(slow), trajectory.n_frames


def bench_stall(addon, generations):
    scene = paper_scene()
    folder = tempfile.mkdtemp(prefix="frog-bench-stall-")
    bpy.ops.wm.save_as_mainfile(filepath=os.path.join(folder, "stall.blend"))
    evolution = scene.frog_jump.evolution
    evolution.generations = generations
    evolution.preview_every = 1
    module = addon.operators.session
    bpy.ops.frog.evolve_start(name="stall", wait=False)
    session = module.SESSIONS.active
    lateness, busy = [], []
    last = time.perf_counter()
    try:
        while True:
            time.sleep(module.TIMER_INTERVAL_S)
            now = time.perf_counter()
            lateness.append(now - last - module.TIMER_INTERVAL_S)
            more = session.pump()
            last = time.perf_counter()
            busy.append(last - now)
            if not more:
                break
    finally:
        module.SESSIONS.stop()
    return lateness, busy, session.run.optimizer.evaluations


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--stall-generations", type=int, default=3)
    parser.add_argument("--skip-stall", action="store_true")
    arguments = parser.parse_args()
    addon = load_addon()
    addon.register()
    print(f"Blender {bpy.app.version_string}, Python {sys.version.split()[0]},"
          f" {os.cpu_count()} cores")
    fast, slow, frames = bench_bake(addon, arguments.repeats)
    print(f"bake, {frames} frames x 16 bodies (+22 muscles): add-on {fast * 1000:.1f} ms,"
          f" per-frame keyframe_insert {slow * 1000:.1f} ms"
          f" (medians of {arguments.repeats})")
    stall = None
    if not arguments.skip_stall:
        lateness, busy, evaluations = bench_stall(addon, arguments.stall_generations)
        stall = max(lateness + busy)
        print(f"UI stall over {len(lateness)} timer ticks of a run ({evaluations} evaluations,"
              f" a preview baked each generation): late by median"
              f" {statistics.median(lateness) * 1000:.1f} ms, max {max(lateness) * 1000:.1f} ms;"
              f" pump itself median {statistics.median(busy) * 1000:.1f} ms,"
              f" max {max(busy) * 1000:.1f} ms")
    addon.unregister()
    print(f"RATIO bake speed-up (keyframe_insert / add-on): {slow / fast:.1f}x (target >= 20x)")
    if stall is not None:
        print(f"RATIO longest main-thread stall: {stall * 1000:.1f} ms (target < 50 ms)")


if __name__ == "__main__":
    main()
