"""How validation and export grow with the number of muscles.

  nice -n 10 .venv-bpy45/bin/python -m lab.bench_scaling_muscles [--counts 100,1000,10000]

The model is the paper frog (model.presets.paper_frog) with each of its 22
muscles there `round(count / 22)` times (renamed copies, the same paths), so
the muscles grow while the bodies and hinges stay. For each count it times,
in this process, what the command line does:

- validate: sim.physics_checks.validate_model (the structural checks, the moment-arm
  sweeps of every joint and joint pair), as `python -m frog_addon validate`;
- export: sim.physics_checks.check_model and sim.mjcf.build_model (the probe, the
  measurements, the final MJCF compiled by MuJoCo), as `... export`;
- compile: MuJoCo's compiler alone (mujoco.MjModel.from_xml_string) on the
  exported MJCF, once (an export compiles a model of all the muscles three
  times: the check's probe, the export's probe, the exported model).

Prints the process's CPU time and the wall clock of each, their growth
against the smallest count, and the slope of log(time) against log(muscles):
between neighbouring counts, and fitted over all counts by least squares
(1 is linear, 2 quadratic).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import time

import mujoco

from frog_addon.model.presets import paper_frog
from frog_addon.sim.mjcf import build_model
from frog_addon.sim.physics_checks import check_model, validate_model


def many_muscles(count: int):
    """The paper frog with about `count` muscles (whole copies of its 22)."""
    spec = paper_frog()
    copies = max(1, round(count / len(spec.muscles)))
    muscles = []
    for k in range(copies):
        for muscle in paper_frog().muscles:
            stem, side = muscle.name.rsplit(".", 1)
            name = muscle.name if k == 0 else f"{stem}_{k}.{side}"
            muscles.append(dataclasses.replace(muscle, name=name))
    spec.muscles = muscles
    return spec


def timed(work) -> tuple[float, float]:
    cpu, wall = time.process_time(), time.perf_counter()
    work()
    return time.process_time() - cpu, time.perf_counter() - wall


def fitted_slope(xs, ys) -> float:
    if min(ys) <= 0:  # below the clock's resolution
        return math.nan
    lx, ly = [math.log(x) for x in xs], [math.log(y) for y in ys]
    mx, my = sum(lx) / len(lx), sum(ly) / len(ly)
    return sum((a - mx) * (b - my) for a, b in zip(lx, ly, strict=True)) / sum(
        (a - mx) ** 2 for a in lx)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--counts", default="100,1000,10000",
                        help="muscle counts, comma-separated (default 100,1000,10000)")
    arguments = parser.parse_args()
    counts = [int(c) for c in arguments.counts.split(",")]
    print(f"machine: {os.cpu_count()} cores, load average "
          f"{' '.join(f'{x:.1f}' for x in os.getloadavg())}")
    rows = []
    for count in counts:
        spec = many_muscles(count)
        n = len(spec.muscles)
        problems = []
        validate_cpu, validate_wall = timed(lambda: problems.extend(validate_model(spec)))  # noqa: B023
        assert not [p for p in problems if p.severity == "error"], problems[:3]
        exported = []
        export_cpu, export_wall = timed(
            lambda: (check_model(spec), exported.append(build_model(spec))))  # noqa: B023
        compile_cpu, _ = timed(lambda: mujoco.MjModel.from_xml_string(exported[0].xml))  # noqa: B023
        rows.append((n, validate_cpu, validate_wall, export_cpu, export_wall, compile_cpu))
        print(f"  {n} muscles: validate {validate_cpu:.2f} s CPU ({validate_wall:.2f} s wall), "
              f"export {export_cpu:.2f} s CPU ({export_wall:.2f} s wall), "
              f"one compile {compile_cpu:.3f} s CPU", flush=True)
    print("\n| muscles | validate CPU s | wall s | growth | slope | export CPU s | wall s | "
          "growth | slope | compile CPU s |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for i, (n, vc, vw, ec, ew, cc) in enumerate(rows):
        cells = [str(n)]
        for cpu, wall, column in ((vc, vw, 1), (ec, ew, 3)):
            growth = cpu / rows[0][column]
            slope = "" if i == 0 else (
                f"{math.log(cpu / rows[i - 1][column]) / math.log(n / rows[i - 1][0]):.2f}")
            cells += [f"{cpu:.2f}", f"{wall:.2f}", f"{growth:.1f}x", slope]
        cells.append(f"{cc:.3f}")
        print("| " + " | ".join(cells) + " |")
    if len(rows) > 1:
        ns = [r[0] for r in rows]
        print(f"\nfitted slope of log(CPU time) against log(muscles): validate "
              f"{fitted_slope(ns, [r[1] for r in rows]):.2f}, export "
              f"{fitted_slope(ns, [r[3] for r in rows]):.2f}, MuJoCo's compile "
              f"{fitted_slope(ns, [r[5] for r in rows]):.2f} (1: linear, 2: quadratic)")


if __name__ == "__main__":
    main()
