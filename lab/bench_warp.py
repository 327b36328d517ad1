"""The GPU backend (MuJoCo Warp) against the CPU batch, measured side by side in one run.

  .venv-gpu/bin/python -m lab.bench_warp                    # on a GPU machine, < 10 min
  .venv-gpu/bin/python -m lab.bench_warp --device cpu --worlds 4 8 --steps 5 --repeats 1

For each control mode of the paper frog:

1. control steps per second (networks x control steps / wall time) of the CPU
   backend (evaluation.BatchEvaluator on all of this machine's cores, 100
   networks) and of the warp backend (warp_backend.WarpEvaluator) at each
   --worlds count, over --steps control steps of random networks (Table 2's
   20 hidden units); the warp backend's first call (kernel compilation and
   CUDA graph capture) is reported apart and left out of the medians;
2. a paper-scale generation (100 networks x 200 control steps) on both;
3. with --fidelity (no timing): the figures docs/engine.md quotes for what
   agrees between the backends (the same measurements as tests/gpu): the rest
   pose after 1 s, the all-extensors jump pulse, and 12 controllers' fitness
   and ranks over 30 and 200 control steps.

Timings are medians over --repeats. Prints a markdown table for docs/engine.md,
the device, the CPU's core count and the commit; --json writes the figures.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import time
from pathlib import Path

import numpy as np

from frog_addon.model import presets
from frog_addon.sim import mjcf
from frog_addon.sim.evaluation import BatchEvaluator, default_thread_count
from frog_addon.sim.warp_backend import WarpEvaluator, import_warp, open_loop_on_both

N_HIDDEN = 20
CPU_NETWORKS = 100
PAPER_NETWORKS = 100
PAPER_STEPS = 200


def compiled_frog(mode: str, episode_steps: int):
    spec = presets.paper_frog()
    spec.environment.episode_steps = episode_steps
    return mjcf.build_model(spec, mode=mode)


def random_genomes(evaluator, n: int, seed: int = 0) -> np.ndarray:
    shape = evaluator.network_shape(N_HIDDEN)
    return np.random.default_rng(seed).uniform(-6, 6, (n, shape.n_hidden, shape.genome_length))


def timed(evaluate, genomes, repeats: int) -> list[float]:
    seconds = []
    for _ in range(repeats):
        started = time.perf_counter()
        result = evaluate(genomes)
        seconds.append(time.perf_counter() - started)
        assert result is not None
    return seconds


def commit() -> str:
    try:
        return subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
            cwd=Path(__file__).resolve().parent, check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def extensors(layout) -> list[int]:
    return [
        i for i, name in enumerate(layout.actuator_names)
        if "extensor" in name or "plantaris" in name
    ]


def fidelity(device: str | None) -> None:
    compiled = compiled_frog("muscle", PAPER_STEPS)
    mjm = compiled.model
    steps = round(1.0 / mjm.opt.timestep)
    controls = np.zeros((steps, mjm.nu))
    (cpu_head, _), (warp_head, _) = open_loop_on_both(compiled, controls, device)
    drift_mm = np.abs(cpu_head[-1] - warp_head[-1]).max() * 1e3
    print(f"rest pose after 1 s: head {drift_mm:.3f} mm apart")
    controls[: round(0.2 / mjm.opt.timestep), extensors(compiled.layout)] = 1.0
    (cpu_head, cpu_contacts), (warp_head, warp_contacts) = open_loop_on_both(
        compiled, controls, device
    )
    both = (("CPU", cpu_head, cpu_contacts), ("warp", warp_head, warp_contacts))
    for name, head, contacts in both:
        print(
            f"jump pulse on {name}: flight {(contacts == 0).sum() * mjm.opt.timestep:.3f} s, "
            f"rise {(head[:, 2].max() - head[0, 2]) * 1e3:.1f} mm, "
            f"forward {(head[-1, 0] - head[0, 0]) * 1e3:.0f} mm"
        )
    for episode_steps in (30, 200):
        short = compiled_frog("muscle", episode_steps)
        cpu = BatchEvaluator(short, symmetric=True, nthread=default_thread_count())
        shape = cpu.network_shape(6)
        rng = np.random.default_rng(7)
        genomes = np.linspace(0.2, 6.0, 12)[:, None, None] * rng.uniform(
            -1, 1, (12, shape.n_hidden, shape.genome_length)
        )
        a = cpu.evaluate(genomes).fitness
        b = WarpEvaluator(short, symmetric=True, device=device).evaluate(genomes).fitness
        ranks_a, ranks_b = np.argsort(np.argsort(a)), np.argsort(np.argsort(b))
        print(
            f"12 controllers, {episode_steps} control steps: Spearman "
            f"{np.corrcoef(ranks_a, ranks_b)[0, 1]:.3f}, fitness within "
            f"{(np.abs(a - b) / a).max() * 100:.3f} % (relative)"
        )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--device", help="warp device (default: warp's, the GPU if any)")
    parser.add_argument("--worlds", type=int, nargs="+", default=[100, 1000, 10000])
    parser.add_argument("--steps", type=int, default=50, help="control steps per measurement")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--modes", nargs="+", default=["muscle", "skeleton"])
    parser.add_argument("--no-paper", action="store_true", help="skip the paper-scale generation")
    parser.add_argument("--json", type=Path, help="write the figures here")
    parser.add_argument(
        "--fidelity", action="store_true", help="only the CPU-against-warp agreement figures"
    )
    arguments = parser.parse_args(argv)
    if arguments.fidelity:
        fidelity(arguments.device)
        return 0

    wp, _, _ = import_warp()
    device = wp.get_device(arguments.device)
    cores = default_thread_count()
    print(f"device: {device.alias} ({device.name}); CPU batch on {cores} cores; commit {commit()}")
    rows, figures = [], {"device": device.name, "cores": cores, "commit": commit(), "modes": {}}
    for mode in arguments.modes:
        compiled = compiled_frog(mode, arguments.steps)
        cpu = BatchEvaluator(compiled, symmetric=True, nthread=cores)
        cpu_s = statistics.median(
            timed(cpu.evaluate, random_genomes(cpu, CPU_NETWORKS), arguments.repeats)
        )
        cpu_rate = CPU_NETWORKS * arguments.steps / cpu_s
        mode_figures = {"cpu_steps_per_s": cpu_rate, "warp": {}}
        rows.append((mode, f"CPU batch, {CPU_NETWORKS} networks", f"{cpu_rate:,.0f}", "1.00", "-"))
        warp = WarpEvaluator(compiled, symmetric=True, device=arguments.device)
        for nworld in arguments.worlds:
            genomes = random_genomes(warp, nworld)
            first_s = timed(warp.evaluate, genomes, 1)[0]
            median_s = statistics.median(timed(warp.evaluate, genomes, arguments.repeats))
            rate = nworld * arguments.steps / median_s
            mode_figures["warp"][nworld] = {"steps_per_s": rate, "first_call_s": first_s}
            rows.append((
                mode, f"warp, {nworld} worlds", f"{rate:,.0f}", f"{rate / cpu_rate:.2f}",
                f"{first_s:.1f}",
            ))
        if not arguments.no_paper:
            paper = compiled_frog(mode, PAPER_STEPS)
            cpu_paper = BatchEvaluator(paper, symmetric=True, nthread=cores)
            warp_paper = WarpEvaluator(paper, symmetric=True, device=arguments.device)
            genomes = random_genomes(cpu_paper, PAPER_NETWORKS)
            warp_paper.evaluate(genomes)  # compile and capture outside the timing
            cpu_gen = statistics.median(timed(cpu_paper.evaluate, genomes, arguments.repeats))
            warp_gen = statistics.median(timed(warp_paper.evaluate, genomes, arguments.repeats))
            mode_figures["paper_generation_s"] = {"cpu": cpu_gen, "warp": warp_gen}
            rows.append((
                mode, "paper-scale generation (100 x 200 steps), s",
                f"CPU {cpu_gen:.2f} / warp {warp_gen:.2f}", f"{cpu_gen / warp_gen:.2f}", "-",
            ))
        figures["modes"][mode] = mode_figures

    print("\n| mode | what | control steps/s | x CPU batch | first call, s |")
    print("|---|---|---|---|---|")
    for row in rows:
        print("| " + " | ".join(row) + " |")
    if arguments.json:
        arguments.json.write_text(json.dumps(figures, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
