"""The Muscle Analysis panel's live recompute, timed in the bpy module
(Blender 4.5 or 5.3, background mode) on the paper frog.

  .venv-bpy45/bin/python -m lab.bench_analysis --repeats 30
  .venv-bpy53/bin/python -m lab.bench_analysis --repeats 30

The knee extensor's insertion is active and is moved 0.1 mm before every
recompute, as a drag would move it. Timed side by side in one run:

- live: `LiveAnalysis.refresh`, what the debounce timer runs: the scene read
  into a spec, the structural checks, the probe MJCF written and compiled,
  the knee swept (61 angles), the joint's current angle read. Target: < 30 ms.
- its parts: reading the scene, `mjcf.build_probe`, the rest of `analyse`
  (the sweep; this one is an estimate, the difference of two timings);
- Validate: every check of the whole frog (`scene_problems`: all 14 joints,
  the two-joint grids), for scale;
- Quick Check (`frog.quick_check`): a one-generation run of the paper frog
  (200-step episodes, 20 hidden neurons) evolved first, untimed; then its
  best network replayed on the run's model and on the edited scene, the two
  head paths built. Target: about a second.

Medians (and the slowest) over --repeats, as wall-clock time and as this
process's CPU time: on a shared machine with more runnable work than cores
(the load average is printed) the wall time includes waiting for a core,
the CPU time is the work a recompute costs.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from importlib import import_module

import bpy

from tools.checkout import load_addon


def timed(call, *arguments, **keywords):
    """(wall ms, CPU ms of this process, result) of one call."""
    started, started_cpu = time.perf_counter(), time.process_time()
    result = call(*arguments, **keywords)
    wall = 1000.0 * (time.perf_counter() - started)
    return wall, 1000.0 * (time.process_time() - started_cpu), result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=30)
    arguments = parser.parse_args()
    addon = load_addon()
    addon.register()
    try:
        core = addon.frog_addon.__name__
        mjcf = import_module(f"{core}.sim.mjcf")
        analysis = import_module(f"{core}.sim.analysis")
        run_module = import_module(f"{core}.evolve.run")
        read_spec = addon.adapters.blender_to_core.read_spec
        live = addon.panels.analysis.LIVE
        scene_problems = addon.operators.problems.scene_problems

        bpy.ops.wm.read_homefile(use_empty=True)
        bpy.ops.frog.create_paper_frog()
        scene = bpy.context.scene
        point = bpy.data.objects["knee_extensor.L:p2"]
        bpy.context.view_layer.objects.active = point
        live.refresh(bpy.context)  # warm-up: imports, first compile
        times = {name: [] for name in ("live", "read scene", "build_probe", "sweep", "Validate")}
        for repeat in range(arguments.repeats):
            point.location.z += 1e-4 * (1 if repeat % 2 else -1)
            bpy.context.view_layer.update()
            times["live"].append(timed(live.refresh, bpy.context)[:2])
            *elapsed, (spec, _) = timed(read_spec, scene)
            times["read scene"].append(elapsed)
            times["build_probe"].append(timed(mjcf.build_probe, spec)[:2])
            whole = timed(analysis.analyse, spec, ["knee.L"], two_joint_grids=False)[:2]
            probe = times["build_probe"][-1]
            times["sweep"].append([whole[0] - probe[0], whole[1] - probe[1]])
            times["Validate"].append(timed(scene_problems, scene)[:2])
        assert live.curves and live.curves[0].joint == "knee.L"
        with tempfile.TemporaryDirectory(prefix="frog-bench-") as folder:
            settings = run_module.RunSettings(generations=1, subpop_size=4, trials_per_neuron=1)
            run_module.EvolutionRun.create(folder, spec, settings).run()
            scene.frog_jump.evolution.run_folder = folder
            times["Quick Check"] = [
                timed(bpy.ops.frog.quick_check)[:2]
                for _ in range(max(3, arguments.repeats // 10))
            ]
    finally:
        addon.unregister()
    print(f"Blender {bpy.app.version_string}, Python {sys.version.split()[0]},"
          f" {arguments.repeats} repeats, paper frog, knee.L (61 angles, 4 muscles);"
          f" load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    medians = {}
    for name, values in times.items():
        wall = [v[0] for v in values]
        cpu = [v[1] for v in values]
        medians[name] = (statistics.median(wall), statistics.median(cpu))
        print(f"  {name:12s} median {medians[name][0]:7.1f} ms wall (slowest {max(wall):7.1f}),"
              f" {medians[name][1]:7.1f} ms CPU")
    live_wall, live_cpu = medians["live"]
    print(f"Validate / live recompute: {medians['Validate'][1] / live_cpu:.1f}x (CPU);"
          f" live recompute {live_wall:.1f} ms wall, {live_cpu:.1f} ms CPU against a target of"
          f" 30 ms; Quick Check {medians['Quick Check'][0] / 1000:.2f} s wall,"
          f" {medians['Quick Check'][1] / 1000:.2f} s CPU against about 1 s")


if __name__ == "__main__":
    main()
