"""Does the physics setting change what evolution finds? The paper frog
evolved with the paper's Table 2 settings (as `evolve`) under a physics
candidate of lab/physics_candidates.py, seed by seed:

- `default`: the shipped per-mode settings (frog_addon/sim/mjcf.py: PHYSICS,
  DEFAULT_SUBSTEPS), i.e. what `evolve` runs: its best fitness equals an
  `evolve` run's of the same seed, bit for bit;
- `v1`: the settings of every exported frog up to commit 8722dd5 (10
  substeps, implicitfast), under which docs/results.md's knee-lever
  hypothesis test found the jumping gait.

    python -m lab.physics_ablation v1 --mode muscle --seeds 3,4,5 --out reports/physics-v1
    python -m lab.physics_ablation replay --mode muscle \
        reports/physics-v1/v1-muscle-seed3.npz reports/paper10/runs/muscle-seed3

    python -m lab.physics_ablation example reports/physics-v1/v1-muscle-seed3.npz \
        --commit d344828 --out examples/runs/paper-muscle-gait

    python -m lab.physics_ablation replay --every-candidate --mode muscle \
        docs/results/physics-v1/v1-muscle-seed3.npz \
        docs/results/physics-v1/v1-muscle-seed4.npz docs/results/physics-v1/v1-muscle-seed5.npz

`replay` runs evolved networks (a .npz written here, or the best of a run
folder of today's physics) under the default, v1 and the converged reference
of lab/guards.py (40 substeps, implicitfast, tolerance 1e-12), to
tell which physics a gait evolved under survives the converged physics;
`--every-candidate` under every candidate of lab/physics_candidates.py,
with the gait bound of docs/model.md ("Physics settings"): each network that
jumps GAIT_JUMPS times or more under the reference does so under the
candidate. `example` ships such a network
as an example run (evolve/example_runs.py: `save_network_example`), recorded
with its replay's fitness on the shipped physics.

No run folder is made (a run folder's model is always the default physics):
each seed writes --out/CANDIDATE-MODE-seedS.json (best fitness, the best
network's episode metrics, the per-generation best) and .npz (the best
network), and the table is printed at the end. Rerunning a finished seed
reads its file instead of evolving it again.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np

from frog_addon.evolve.run_settings import RunSettings
from frog_addon.model import files
from frog_addon.model.spec import FrogSpec
from frog_addon.sim import mjcf
from frog_addon.sim.evaluation import BatchEvaluator
from frog_addon.sim.metrics import GAIT_JUMPS, episode_metrics
from frog_addon.sim.trajectory import replay
from frog_addon.sim.variants import preset
from lab.physics_candidates import CANDIDATES, REFERENCE, V1, Candidate

# The physics candidates by a short key (c0, c1, ...: their index in
# lab/physics_candidates.CANDIDATES), with their descriptions.
CANDIDATE_NAMES = {f"c{index}": candidate.name for index, candidate in enumerate(CANDIDATES)}


def build(candidate: str, spec: FrogSpec, mode: str) -> mjcf.CompiledFrog:
    """The frog compiled under `candidate`: "default", "v1", "reference" or a
    CANDIDATE_NAMES key."""
    if candidate == "default":
        return mjcf.build_model(spec, mode)
    if candidate in CANDIDATE_NAMES:
        return CANDIDATES[int(candidate[1:])].build(spec, mode)
    chosen: Candidate = {"v1": V1, "reference": REFERENCE}[candidate]
    return chosen.build(spec, mode)


def evolve(compiled: mjcf.CompiledFrog, settings: RunSettings, nthread: int = 0) -> dict:
    """`settings.generations` generations of the run's algorithm on `compiled`,
    as EvolutionRun evolves them (ask, evaluate, tell); the best network, its
    fitness and each generation's best."""
    evaluator = BatchEvaluator(compiled, symmetric=settings.symmetric, nthread=nthread)
    shape = evaluator.network_shape(settings.n_hidden)
    optimizer = settings.make_optimizer(shape.genome_length, shape.n_inputs)
    history = []
    while optimizer.generation < settings.generations:
        generation = optimizer.ask()
        result = evaluator.evaluate(generation.genomes)
        history.append(float(optimizer.tell(result.fitness).best_fitness))
        print(f"  generation {optimizer.generation}/{settings.generations}: best so far "
              f"{optimizer.best_fitness:.3f}", flush=True)
    return {"best_fitness": float(optimizer.best_fitness), "best_genome": optimizer.best_genome,
            "generation_best": history}


def _genome(source: Path) -> np.ndarray:
    from frog_addon.evolve.run import EvolutionRun

    if source.is_dir():
        return EvolutionRun.resume(source, nthread=1).best_genome
    with np.load(source, allow_pickle=False) as arrays:
        return arrays["genome"]


def replay_metrics(mode: str, preset_name: str, sources: list[Path],
                   candidates: list[str], joint_limits=None) -> dict[str, list]:
    """Each candidate's episode metrics of each source's network, on the
    preset with `joint_limits` (a spec.JointLimits; None: the mode's default)."""
    spec = preset(preset_name, control_mode=mode)
    if joint_limits is not None:
        spec = replace(spec, environment=replace(spec.environment, joint_limits=joint_limits))
    genomes = [_genome(source) for source in sources]
    table = {}
    for name in candidates:
        frog = build(name, spec, mode)
        table[name] = [episode_metrics(replay(frog, genome, True)) for genome in genomes]
    return table


def gait_kept(metrics: list, reference: list) -> bool:
    """The gait bound (docs/model.md, "Physics settings"): every network that
    jumps GAIT_JUMPS times or more under the converged reference does so here."""
    return all(m.jumps >= GAIT_JUMPS for m, r in zip(metrics, reference, strict=True)
               if r.jumps >= GAIT_JUMPS)


def replay_table(mode: str, preset_name: str, sources: list[Path],
                 every_candidate: bool = False) -> list[str]:
    """Markdown rows: each network's metrics under default, v1 and reference
    physics, or (`every_candidate`) one row per physics candidate of
    lab/physics_candidates.py with every network's
    fitness / forward / jumps and the gait bound's verdict."""
    if not every_candidate:
        table = replay_metrics(mode, preset_name, sources, ["default", "v1", "reference"])
        rows = ["| network | physics | cumulative distance (m) | forward (m) | jumps |",
                "|---|---|---|---|---|"]
        for index, source in enumerate(sources):
            for name, metrics in table.items():
                m = metrics[index]
                rows.append(f"| {source.name} | {name} | {m.cumulative_distance_m:.3f} | "
                            f"{m.forward_distance_m:.3f} | {m.jumps} |")
        return rows
    names = ["default", *CANDIDATE_NAMES, "reference"]
    table = replay_metrics(mode, preset_name, sources, names)
    reference = table["reference"]
    rows = ["| physics | " + " | ".join(source.stem for source in sources)
            + f" | mean |fitness - reference's| | gait kept (>= {GAIT_JUMPS} jumps) |",
            "|---|" + "---|" * (len(sources) + 2)]
    for name, metrics in table.items():
        cells = [f"{m.cumulative_distance_m:.1f} / {m.forward_distance_m:.2f} / {m.jumps}"
                 for m in metrics]
        gap = np.mean([abs(m.cumulative_distance_m - r.cumulative_distance_m)
                       for m, r in zip(metrics, reference, strict=True)])
        label = CANDIDATE_NAMES.get(name, name)
        rows.append(f"| {label} | " + " | ".join(cells) + f" | {gap:.1f} | "
                    f"{'yes' if gait_kept(metrics, reference) else 'no'} |")
    return rows


def _example(argv) -> int:
    from frog_addon.evolve.example_runs import save_network_example

    parser = argparse.ArgumentParser(description="ship a network of this tool as an example run")
    parser.add_argument("network", type=Path, help="a .npz written by this tool")
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--commit", required=True, help="the commit it was evolved with")
    arguments = parser.parse_args(argv)
    document = files.read_json(arguments.network.with_suffix(".json"), "a physics-ablation result")
    settings = RunSettings.from_json(document["settings"])
    with np.load(arguments.network, allow_pickle=False) as arrays:
        genome = arrays["genome"]
    candidate = document["candidate"]
    metrics = document["metrics"]
    save_network_example(
        arguments.out, preset(document["preset"], control_mode=settings.mode), settings, genome,
        f"{settings.mode} frog, seed {settings.seed}, evolved 100 generations under the "
        f"{candidate} physics (lab/physics_ablation.py; there {metrics['jumps']} jumps, "
        f"fitness {metrics['cumulative_distance_m']:.3f}), replayed on the shipped physics",
        {"commit": arguments.commit, "generation": settings.generations,
         "evaluations": settings.generations * settings.subpop_size
         * settings.trials_per_neuron,
         "evolved_under": candidate,
         "command": f"python -m lab.physics_ablation {candidate} --mode {settings.mode} "
                    f"--seeds {settings.seed} --out reports/physics-{candidate}"},
    )
    print(f"wrote the example run {arguments.out}")
    return 0


def main(argv=None) -> int:
    if argv is None:
        argv = sys.argv[1:]
    if argv[:1] == ["example"]:
        return _example(argv[1:])
    if argv[:1] == ["replay"]:
        parser = argparse.ArgumentParser(description="replay evolved networks under each physics")
        parser.add_argument("--mode", choices=mjcf.CONTROL_MODES, default="muscle")
        parser.add_argument("--preset", default="paper")
        parser.add_argument("--every-candidate", action="store_true",
                            help="one row per physics candidate, with the gait bound")
        parser.add_argument("sources", type=Path, nargs="+", help=".npz files or run folders")
        arguments = parser.parse_args(argv[1:])
        print("\n".join(replay_table(arguments.mode, arguments.preset, arguments.sources,
                                     arguments.every_candidate)))
        return 0
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("candidate", choices=("default", "v1"))
    parser.add_argument("--mode", choices=mjcf.CONTROL_MODES, default="muscle")
    parser.add_argument("--preset", default="paper")
    parser.add_argument("--seeds", default="1", help="comma-separated seeds")
    parser.add_argument("--generations", type=int, default=RunSettings().generations)
    parser.add_argument("--threads", type=int, default=0, help="0: all cores")
    parser.add_argument("--out", type=Path, required=True)
    arguments = parser.parse_args(argv)
    seeds = [int(seed) for seed in arguments.seeds.split(",")]
    spec = preset(arguments.preset, control_mode=arguments.mode)
    compiled = build(arguments.candidate, spec, arguments.mode)
    arguments.out.mkdir(parents=True, exist_ok=True)
    rows = []
    for seed in seeds:
        stem = arguments.out / f"{arguments.candidate}-{arguments.mode}-seed{seed}"
        settings = RunSettings(mode=arguments.mode, seed=seed, generations=arguments.generations)
        if not stem.with_suffix(".json").exists():
            print(f"{stem.name}: evolving {settings.generations} generations", flush=True)
            result = evolve(compiled, settings, arguments.threads)
            metrics = episode_metrics(replay(compiled, result["best_genome"], settings.symmetric))
            assert metrics.cumulative_distance_m == result["best_fitness"]  # replay is exact
            files.write_npz(stem.with_suffix(".npz"), {"genome": result["best_genome"]})
            document = {"candidate": arguments.candidate, "preset": arguments.preset,
                        "settings": asdict(settings), "metrics": asdict(metrics),
                        "generation_best": result["generation_best"]}
            files.write_json(stem.with_suffix(".json"), document)
        document = files.read_json(stem.with_suffix(".json"), "a physics-ablation result")
        rows.append((seed, document["metrics"]))
    print(f"\n{arguments.candidate} physics, {arguments.preset} frog, {arguments.mode} mode, "
          f"{arguments.generations} generations:")
    print("| seed | final cumulative distance (m) | forward (m) | jumps |")
    print("|---|---|---|---|")
    for seed, metrics in rows:
        print(f"| {seed} | {metrics['cumulative_distance_m']:.3f} | "
              f"{metrics['forward_distance_m']:.3f} | {metrics['jumps']} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
