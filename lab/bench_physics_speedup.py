"""A paper-scale generation with today's physics settings against those of
commit 8722dd5, side by side in one run.

  nice -n 10 .venv-bpy45/bin/python -m lab.bench_physics_speedup --repeats 7

Both frogs are built from the same preset by today's mjcf.py: one with the
MJCF defaults, one with physics_candidates.V1 (10 substeps and 8722dd5's
`<option>`; at 10 substeps today's mjcf.py gives 8722dd5's model, bit for
bit). Each round times one BatchEvaluator.evaluate of 100 networks x 200
control steps per mode and setting, alternating; the figures are medians
over rounds, wall clock and, beside it, the process's CPU time (all
threads), which a loaded machine disturbs less. Two sets of networks: the
100 evolved ones of physics_candidates' last generation, and 100 random
genomes.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import mujoco
import numpy as np

from frog_addon.sim.evaluation import BatchEvaluator, default_thread_count
from frog_addon.sim.mjcf import build_model
from lab.physics_candidates import MODES, N_HIDDEN, V1, default_spec, evolved_controllers


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--preset", default="paper")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--threads", type=int, default=0, help="0: all cores")
    parser.add_argument("--modes", nargs="+", default=list(MODES))
    args = parser.parse_args()
    nthread = args.threads or default_thread_count()
    spec = default_spec(args.preset)
    print(
        f"{os.cpu_count()} cores, {nthread} simulation threads, preset {args.preset!r}, "
        f"repeats {args.repeats}, mujoco {mujoco.__version__}, load average "
        f"{', '.join(f'{x:.1f}' for x in os.getloadavg())} at the start"
    )
    for mode in args.modes:
        evaluators = {
            "8722dd5": BatchEvaluator(V1.build(spec, mode), symmetric=True, nthread=nthread),
            "today": BatchEvaluator(build_model(spec, mode), symmetric=True, nthread=nthread),
        }
        print(
            f"{mode}: today {evaluators['today'].layout.substeps} substeps, "
            f"{mujoco.mjtIntegrator(evaluators['today'].model.opt.integrator).name}"
        )
        length = evaluators["today"].network_shape(N_HIDDEN).genome_length
        networks = {
            "evolved": evolved_controllers(spec, mode).generation,
            "random": np.random.default_rng(0).uniform(-6, 6, (100, N_HIDDEN, length)),
        }
        times = {(n, s): [] for n in networks for s in evaluators}
        cpu = {key: [] for key in times}
        for _ in range(args.repeats):
            for (name, setting), record in times.items():
                start, start_cpu = time.perf_counter(), time.process_time()
                evaluators[setting].evaluate(networks[name])
                record.append(time.perf_counter() - start)
                cpu[(name, setting)].append(time.process_time() - start_cpu)
        for name in networks:
            old = statistics.median(times[(name, "8722dd5")])
            new = statistics.median(times[(name, "today")])
            old_cpu = statistics.median(cpu[(name, "8722dd5")])
            new_cpu = statistics.median(cpu[(name, "today")])
            print(
                f"ratio {mode:8s} {name:7s} networks: generation {old:.2f} s at 8722dd5, "
                f"{new:.2f} s today: {old / new:.2f}x faster; CPU {old_cpu:.2f} s against "
                f"{new_cpu:.2f} s: {old_cpu / new_cpu:.2f}x"
            )
    print(f"load average {', '.join(f'{x:.1f}' for x in os.getloadavg())} at the end")


if __name__ == "__main__":
    main()
