"""Double pole balancing without velocities: ESP, CoSyNE and CMA-ES, as published.

The external check of the engine's algorithms on the task as Gomez's and
Stanley's code define it (bench/double_pole.py), reported the way the
literature reports it, with the published figures beside ours:

  .venv-bpy45/bin/python -m bench.bench_double_pole --seeds 50
  .venv-bpy45/bin/python -m bench.bench_double_pole --algorithms esp-paper --fitness steps

Per seed and algorithm, two counts of evaluated networks:

- to the first network that balances 100,000 steps from the standard start;
- to the first *generalising* one: it balances 100,000 steps and, from at
  least 200 of the 625 start states of Gruau et al.'s (1996) test, 1,000 steps.

Fitness (--fitness):

- damping (default; Gruau et al. 1996, the protocol of the published DPNV
  comparisons): each network is trained on one episode of at most 1,000 steps
  with f = 0.1 f1 + 0.9 f2 (double_pole.damping_fitness); after each
  generation its champion, if it balanced those 1,000 steps, is tested for
  100,000 steps and for generalisation. The counts are the networks of all
  generations evaluated until then (the tests are not counted, as in the
  literature).
- steps: each network is trained on the 100,000-step episode, fitness = steps
  balanced; a network that balances 100,000 steps is counted at its own place
  in the generation (as if networks were evaluated one at a time), then tested
  for generalisation.

Algorithms: esp (ESP 3.0's choices: EspSettings.esp3, 40 neurons per
subpopulation, stagnation 20, the lesion test), esp-paper (the frog's ESP:
Table 2's choices with 40 neurons per subpopulation, docs/esp.md), cosyne
(CoSyNE 1.1's defaults) and cmaes (pycma, defaults). All start from the same
5-hidden-unit Elman network (4 inputs with the bias, sigmoid units and output;
esp's lesion test adds and removes hidden units).

--task esp3 runs ESP 3.0's CartPole.C conventions instead of NEAT's (inputs
x / 2.4 and a bias of 1, cart friction, a minimum force, a 4.0156-degree
start: double_pole.ESP3); --network fully-recurrent ESP 3.0's and CoSyNE
1.1's fully recurrent network (no output layer: hidden unit 0 acts) instead
of the frog's Elman network. Both are options for the check, not defaults.

Every run (each seed of each algorithm) is a generator that yields the
episodes it needs next and gets their results back; all runs go on together
in one double_pole.EpisodePool, which steps every running episode as one numpy
batch. A network's result does not depend on what else is in the pool, so the
counts are those of running each seed alone; the runs only share numpy's
per-call cost. The times printed are CPU seconds of this process (all runs
together, then per run).

--results FILE keeps each finished run as one JSON line (algorithm, seed, both
counts and the settings that decide them), written as the run ends: a stopped
bench loses only its unfinished runs, and the same command run again (or
with other --first-seed / --seeds, on another machine, and the lines
concatenated) skips the runs the file holds and reports every run in it of
the settings asked for. Lines of other settings are kept and ignored.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from collections.abc import Generator
from pathlib import Path

import numpy as np

from bench import double_pole as dp
from frog_addon.evolve.cmaes import Cmaes, CmaesSettings
from frog_addon.evolve.cosyne import Cosyne, CosyneSettings
from frog_addon.evolve.esp import Esp, EspSettings

N_HIDDEN = 5

# Each makes a run's optimizer from its seed and the neuron genome length
# (4 + 5 + 1 for the Elman network, 4 + 5 for the fully recurrent one).
ALGORITHMS = {
    "esp": lambda seed, length: Esp(
        EspSettings.esp3(N_HIDDEN, length, dp.NETWORK_INPUTS), seed=seed
    ),
    "esp-paper": lambda seed, length: Esp(EspSettings(N_HIDDEN, length, subpop_size=40), seed=seed),
    "cosyne": lambda seed, length: Cosyne(CosyneSettings(N_HIDDEN, length), seed=seed),
    "cmaes": lambda seed, length: Cmaes(CmaesSettings(N_HIDDEN, length), seed=seed),
}

# Mean evaluations to a generalising solution, double pole without velocities,
# as quoted in issue 16 from Gomez, Schmidhuber & Miikkulainen (2008), JMLR 9,
# "Accelerated neural evolution through cooperatively coevolved synapses"
# (its table of the non-Markov task; the paper's text was not reachable here
# to confirm the figures or the fitness they were obtained with).
PUBLISHED = {
    "esp": "7,374",
    "esp-paper": "7,374 (ESP)",
    "cosyne": "1,249",
    "cmaes": "3,521",
}
PUBLISHED_SOURCE = "Gomez, Schmidhuber & Miikkulainen 2008, JMLR 9 (as quoted in issue 16)"

# What a run yields: the episodes it needs next, each (genomes (P, H, L),
# max_steps, starts (6, P) or None); it is sent back their (steps, jiggle).
Episodes = tuple[np.ndarray, int, "np.ndarray | None"]
Run = Generator[list[Episodes], list[tuple[np.ndarray, np.ndarray]], tuple[int | None, int | None]]


def generalisation(genome: np.ndarray) -> Episodes:
    starts = dp.generalisation_starts()
    genomes = np.broadcast_to(genome, (starts.shape[1], *genome.shape))
    return genomes, dp.GENERALISATION_STEPS, starts


def seed_run(
    algorithm: str, seed: int, fitness: str, budget: int, network: str = "elman", optimizer=None
) -> Run:
    """One seed of one algorithm, as a generator of the episodes it needs;
    returns (evaluations to the first 100,000-step network, to the first
    generalising one), None where the budget ran out first. `optimizer`
    replaces the algorithm's own (tests look into it afterwards)."""
    if optimizer is None:
        length = dp.NETWORK_INPUTS + N_HIDDEN + (1 if network == "elman" else 0)
        optimizer = ALGORITHMS[algorithm](seed, length)
    first_balancer = None
    while optimizer.evaluations < budget:
        genomes = optimizer.ask().genomes  # (N, H, L); esp's H changes with its lesion test
        before = optimizer.evaluations
        if fitness == "damping":
            ((steps, jiggle),) = yield [(genomes, dp.DAMPING_STEPS, None)]
            fit = dp.damping_fitness(steps, jiggle)
            optimizer.tell(-fit)
            best = int(np.argmax(fit))
            if steps[best] < dp.DAMPING_STEPS:
                continue
            # The training episode is the 100,000-step test's first 1,000 steps.
            # Both tests decide a solution: the cheaper one first, once a
            # 100,000-step network was found (the long test is the slow one).
            champion = genomes[best]
            if first_balancer is None:
                ((long, _),) = yield [(champion[None], dp.SOLVED_STEPS, None)]
                if long[0] < dp.SOLVED_STEPS:
                    continue
                first_balancer = optimizer.evaluations
            ((starts, _),) = yield [generalisation(champion)]
            if dp.generalisation_count(starts) < dp.GENERALISATION_NEEDED:
                continue
            if first_balancer != optimizer.evaluations:  # not tested for 100,000 steps yet
                ((long, _),) = yield [(champion[None], dp.SOLVED_STEPS, None)]
                if long[0] < dp.SOLVED_STEPS:
                    continue
            return first_balancer, optimizer.evaluations
        ((steps, _),) = yield [(genomes, dp.SOLVED_STEPS, None)]
        optimizer.tell(dp.balance_cost(steps))
        for index in np.flatnonzero(steps >= dp.SOLVED_STEPS):
            first_balancer = first_balancer or before + int(index) + 1
            ((starts, _),) = yield [generalisation(genomes[index])]
            if dp.generalisation_count(starts) >= dp.GENERALISATION_NEEDED:
                return first_balancer, before + int(index) + 1
    return first_balancer, None


def run_together(runs: dict, on_result=None, **pool_options) -> dict:
    """Drive the generators `runs` ({key: seed_run(...)}) over one pool
    (pool_options: EpisodePool's task and network) until each returns;
    {key: its return value}. on_result(key, value) is called as each run ends."""
    pool = dp.EpisodePool(**pool_options)
    waiting: dict = {}  # key -> the pool requests it waits for
    results: dict = {}

    def advance(key, answer):
        try:
            episodes = runs[key].send(answer)
        except StopIteration as stop:
            results[key] = stop.value
            if on_result is not None:
                on_result(key, stop.value)
            return
        waiting[key] = [pool.submit(g, steps, starts) for g, steps, starts in episodes]

    for key in runs:
        advance(key, None)
    while waiting:
        pool.step()
        if not pool.finished:
            continue
        pool.finished.clear()
        for key, requests in list(waiting.items()):
            if all(pool.done(request) for request in requests):
                del waiting[key]
                advance(key, [pool.pop(request) for request in requests])
    run_together.slot_steps = pool.slot_steps
    return results


def read_results(path: Path, settings: dict) -> dict:
    """{(algorithm, seed): (to 100,000 steps, to generalising)} of the lines
    of `path` made with `settings` (budget, fitness, task, network)."""
    results = {}
    if not path.exists():
        return results
    for number, line in enumerate(path.read_text().splitlines(), 1):
        if not line.strip():
            continue
        try:
            entry = json.loads(line)
            key = (entry["algorithm"], int(entry["seed"]))
            counts = (entry["to_100000_steps"], entry["to_generalising"])
            same = all(entry[name] == value for name, value in settings.items())
        except (ValueError, KeyError, TypeError) as error:
            raise SystemExit(
                f"error: {path} line {number} is not a result line of this bench ({error}); "
                "give another --results file"
            ) from None
        if same:
            results[key] = counts
    return results


def append_result(path: Path, settings: dict, key, value) -> None:
    """One finished run as a JSON line, flushed at once."""
    algorithm, seed = key
    entry = {"algorithm": algorithm, "seed": seed, **settings,
             "to_100000_steps": value[0], "to_generalising": value[1]}
    with path.open("a") as file:
        file.write(json.dumps(entry) + "\n")
        file.flush()
        os.fsync(file.fileno())


def summary(counts: list[int | None], seeds: int) -> str:
    found = [count for count in counts if count is not None]
    if not found:
        return f"success 0/{seeds}"
    return (
        f"success {len(found)}/{seeds}, mean {statistics.mean(found):,.0f}, "
        f"median {statistics.median(found):,.0f} (successful seeds)"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=50)
    parser.add_argument("--first-seed", type=int, default=0)
    parser.add_argument(
        "--algorithms", default="esp,cosyne,cmaes", help=f"comma-separated, of {list(ALGORITHMS)}"
    )
    parser.add_argument("--fitness", choices=("damping", "steps"), default="damping")
    parser.add_argument("--budget", type=int, default=100_000, help="evaluations per seed")
    parser.add_argument(
        "--task", choices=sorted(dp.TASKS), default="neat",
        help="the task's conventions: NEAT's pole2 code (default) or ESP 3.0's CartPole.C",
    )
    parser.add_argument(
        "--network", choices=dp.NETWORKS, default="elman",
        help="the frog's Elman network (default) or ESP 3.0's / CoSyNE 1.1's fully recurrent one",
    )
    parser.add_argument(
        "--results", type=Path,
        help="a JSON-lines file: each finished run is appended; runs already in it are skipped",
    )
    args = parser.parse_args()
    algorithms = args.algorithms.split(",")
    unknown = sorted(set(algorithms) - set(ALGORITHMS))
    if unknown:
        parser.error(f"unknown algorithms {unknown}; choose from {list(ALGORITHMS)}")

    seeds = range(args.first_seed, args.first_seed + args.seeds)
    print(
        f"double pole without velocities, {args.task} task, {args.fitness} fitness, "
        f"{args.network} network of {N_HIDDEN} hidden units, "
        f"seeds {seeds.start}..{seeds.stop - 1}, budget {args.budget:,} evaluations per seed, "
        f"{os.cpu_count()} cores, all runs in one pool",
        flush=True,
    )
    started, wall = time.process_time(), time.perf_counter()

    settings = {
        "budget": args.budget, "fitness": args.fitness, "task": args.task,
        "network": args.network,
    }  # fmt: skip
    done = read_results(args.results, settings) if args.results else {}
    wanted = [(algorithm, seed) for algorithm in algorithms for seed in seeds]
    if done:
        print(f"{args.results}: {sum(key in done for key in wanted)} of these runs already done",
              flush=True)

    def report(key, value):
        if args.results:
            append_result(args.results, settings, key, value)
        algorithm, seed = key
        print(
            f"{algorithm:9s} seed {seed:3d}: 100,000 steps after {value[0]}, "
            f"generalising after {value[1]} evaluations "
            f"(done at {time.process_time() - started:.0f} CPU s)",
            flush=True,
        )

    runs = {
        (algorithm, seed): seed_run(algorithm, seed, args.fitness, args.budget, args.network)
        for algorithm, seed in wanted
        if (algorithm, seed) not in done
    }
    results = run_together(runs, report, task=dp.TASKS[args.task], network=args.network)
    results.update({key: done[key] for key in wanted if key in done})
    cpu, elapsed = time.process_time() - started, time.perf_counter() - wall
    print(
        f"\n{len(runs)} runs here: {cpu:.0f} CPU s ({cpu / max(len(runs), 1):.1f} per run), "
        f"{elapsed:.0f} s "
        f"wall, {run_together.slot_steps:,} network-actions simulated"
    )
    for algorithm in algorithms:
        balancers = [results[algorithm, seed][0] for seed in seeds]
        generalisers = [results[algorithm, seed][1] for seed in seeds]
        print(f"{algorithm}")
        print(f"  to 100,000 steps:        {summary(balancers, args.seeds)}")
        print(f"  to a generalising one:   {summary(generalisers, args.seeds)}")
        print(f"  published (generalising): {PUBLISHED[algorithm]}, {PUBLISHED_SOURCE}")


if __name__ == "__main__":
    main()
