"""Overhead of the Ray backend against the local one, side by side, and the
chunk size that keeps it low; an estimate of the speed-up on N machines.

    .venv-bpy45/bin/python -m lab.bench_ray                 # the paper's generation
    .venv-bpy45/bin/python -m lab.bench_ray --repeats 5 --chunk-sizes 50,25,10

One generation of the paper's size: 100 networks (13-20-11, muscle mode, the
paper frog) for 200 control steps, genomes drawn as ESP draws its first
generation. In one process, repeat after repeat, the local backend
(BatchEvaluator, all cores) and the Ray backend (a private Ray instance on
this machine, one single-threaded actor per core) at each chunk size, so both
see the same machine load; medians over the repeats. Every Ray result is
checked to equal the local one bit for bit.

The estimate for N machines (c cores each, one actor per core) uses the
measured per-chunk round trip t(s) (driver submit -> fitnesses back, so it
includes the transfer) at chunk size s: a generation of n networks is
ceil(n / s) chunks in ceil(ceil(n / s) / (N c)) waves, plus the driver's own
per-generation work d (the measured generation time less its waves on this
machine):

    T(N) = d + ceil(ceil(n / s) / (N c)) * t(s),   speed-up(N) = T_local / T(N)

It assumes the other machines are like this one and the network adds no
queueing; take it as an upper bound. Sharp edge: this machine is shared, so
absolute times are noisy; the ratio, measured side by side, is the figure.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import statistics
import sys
import time
from dataclasses import replace

import numpy as np

from frog_addon.model import presets
from frog_addon.sim import mjcf
from frog_addon.sim.evaluation import BatchEvaluator, default_thread_count
from frog_addon.sim.ray_backend import RayBackend, connect


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--networks", type=int, default=100)
    parser.add_argument("--hidden", type=int, default=20)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--chunk-sizes", default="50,25,10", help="comma-separated")
    parser.add_argument("--machines", default="1,2,4,8,16", help="N for the estimate")
    arguments = parser.parse_args()
    sizes = [int(size) for size in arguments.chunk_sizes.split(",")]
    cores = default_thread_count()

    spec = presets.paper_frog()
    compiled = mjcf.build_model(spec, "muscle")
    local = BatchEvaluator(compiled, symmetric=True, nthread=cores)
    shape = local.network_shape(arguments.hidden)
    genomes = np.random.default_rng(1).uniform(
        -6, 6, (arguments.networks, arguments.hidden, shape.genome_length)
    )
    started = time.perf_counter()
    connect("local", num_cpus=cores)
    print(f"Ray started in {time.perf_counter() - started:.1f} s")
    # One set of actors (one per core) for every chunk size: each actor holds a
    # CPU, so a second set would wait for the first to go.
    remote = RayBackend("local").make_evaluator(spec, compiled, True, 0)
    remote.wait_for_actors()
    for size in sizes:  # actors started, and a batch built per chunk size
        remote.backend = replace(remote.backend, chunk_size=size)
        remote.evaluate(genomes)
    expected = local.evaluate(genomes)  # warm-up, and the reference fitnesses

    local_s: list[float] = []
    ray_s: dict[int, list[float]] = {size: [] for size in sizes}
    chunk_s: dict[int, list[float]] = {size: [] for size in sizes}
    load = []
    for repeat in range(arguments.repeats):
        load.append(os.getloadavg()[0])
        started = time.perf_counter()
        local.evaluate(genomes)
        local_s.append(time.perf_counter() - started)
        for size in sizes:
            remote.backend = replace(remote.backend, chunk_size=size)
            remote.statistics.chunk_seconds.clear()
            started = time.perf_counter()
            result = remote.evaluate(genomes)
            ray_s[size].append(time.perf_counter() - started)
            chunk_s[size] += remote.statistics.chunk_seconds
            np.testing.assert_array_equal(result.fitness, expected.fitness)
        print(f"repeat {repeat + 1}/{arguments.repeats} done", flush=True)

    print()
    print(
        f"machine: {platform.machine()}, {cores} cores (shared; load average "
        f"{min(load):.1f}..{max(load):.1f}), Python {platform.python_version()}, "
        f"numpy {np.__version__}, mujoco {__import__('mujoco').__version__}, "
        f"ray {__import__('ray').__version__}"
    )
    print(
        f"generation: {arguments.networks} networks {shape.n_inputs}-{shape.n_hidden}-"
        f"{shape.n_outputs}, {compiled.layout.episode_steps} steps; medians of "
        f"{arguments.repeats} repeats; every Ray fitness equal to the local one bit for bit"
    )
    local_median = statistics.median(local_s)
    print("\n| backend | chunk size | chunks | generation s | ratio to local | chunk s |")
    print("|---|---|---|---|---|---|")
    print(f"| local ({cores} threads) | - | - | {local_median:.2f} | 1.00 | - |")
    chunk_median = {}
    for size in sizes:
        n_chunks = math.ceil(arguments.networks / size)
        chunk_median[size] = statistics.median(chunk_s[size])
        median = statistics.median(ray_s[size])
        print(
            f"| ray ({remote.n_actors} actors x 1 thread) | {size} | {n_chunks} | {median:.2f} "
            f"| {median / local_median:.2f} | {chunk_median[size]:.2f} |"
        )

    machines = [int(n) for n in arguments.machines.split(",")]
    print(f"\nestimate on N machines of {cores} cores (one actor per core), speed-up vs local:")
    print("| chunk size | " + " | ".join(f"N={n}" for n in machines) + " |")
    print("|---|" + "---|" * len(machines))
    for size in sizes:
        n_chunks = math.ceil(arguments.networks / size)
        waves_here = math.ceil(n_chunks / (remote.n_actors))
        driver_s = max(0.0, statistics.median(ray_s[size]) - waves_here * chunk_median[size])
        cells = []
        for n in machines:
            waves = math.ceil(n_chunks / (n * cores))
            cells.append(f"{local_median / (driver_s + waves * chunk_median[size]):.1f}x")
        print(f"| {size} | " + " | ".join(cells) + f" |   (driver {driver_s:.2f} s/generation)")
    remote.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
