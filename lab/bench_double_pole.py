"""Double pole balancing without velocities: ESP, CoSyNE and CMA-ES, as published.

The external check of the engine's algorithms on the task as Gomez's and
Stanley's code define it (lab/double_pole.py), reported the way the
literature reports it, with the published figures beside ours:

  .venv-bpy45/bin/python -m lab.bench_double_pole --seeds 50
  .venv-bpy45/bin/python -m lab.bench_double_pole --algorithms esp-paper --fitness steps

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

--task esp3 / cosyne11 runs ESP 3.0's / CoSyNE 1.1's CartPole.C conventions
instead of NEAT's (their input scalings and bias, a minimum force, a
4.0156-degree start, CoSyNE's cart friction: double_pole.ESP3, COSYNE11);
--network fully-recurrent CoSyNE 1.1's fully recurrent network (no output
layer: hidden unit 0 acts; one activation pass per action),
fully-recurrent-2 ESP 3.0's (two passes), instead of the frog's Elman
network. These are options for the check, not defaults.

--protocol originals runs ESP and CoSyNE on the original programs' own
protocol, as their docs run them on double pole balancing without
velocities (`esp-dpole -z 5 -s N -t3 --nm`, `cosyne-dpole -t 3 --nm -s N`):
each on its own program's task and network (esp: --task esp3 --network
fully-recurrent-2; cosyne: --task cosyne11 --network fully-recurrent),
5 hidden units, its default settings (EspSettings.esp3, CosyneSettings),
fitness = steps balanced of one episode of at most 100,000 actions from the
standard start, and the count = the episodes run until the first network
that balances all 100,000, counted at its own place in its generation; every
episode counts, and an ESP lesion test counts one episode more than the
networks it hands out (ESP 3.0 evaluates the unlesioned network once more
first). The run stops at that network (no generalisation criterion); its
champion's generalisation test (the 625 starts, 1,000 actions, on the same
task) is recorded beside, as a separate row. The report prints the original
programs' figures measured on the same seeds' protocol
(docs/results/double_pole_originals.jsonl) beside ours, the ratio of the
medians and an exact two-sided Mann-Whitney test of the counts (a run that
hit the budget enters at the budget, a lower bound).

Every run (each seed of each algorithm) is a generator that yields the
episodes it submits and gets their results back as they end; all runs go on
together in one double_pole.EpisodePool, which steps every running episode as
one batch: numpy's, or where numba is installed (the requirements pin it)
lab/double_pole_compiled.py's loop, which gives the same bits. A
network's result does not depend on what else is in the pool, so the counts
are those of running each seed alone; the runs only share the per-call cost.
Under the damping fitness a run evolves on while its champions are tested
(seed_run): a numpy pool step costs about a millisecond however few
episodes it holds (lab/bench_double_pole_step.py), so a run that waited
for each 100,000-step test would wait 100,000 pool steps each time. The
times printed are CPU seconds of this process (all runs together, then per
run), and the pool steps (what the runs waited for, whatever the machine).

--results FILE keeps each finished run as one JSON line (algorithm, seed, both
counts and the settings that decide them), written as the run ends: a stopped
bench loses only its unfinished runs, and the same command run again (or
with other --first-seed / --seeds, on another machine, and the lines
concatenated) skips the runs the file holds and reports every run in it of
the settings asked for. Lines of other settings are kept and ignored.
--report-only runs nothing and summarises what the file holds, saying how
many of the seeds asked for each algorithm has finished (shards still going).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from collections.abc import Generator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from frog_addon.experiment.statistics import mann_whitney_exact
from frog_addon.optimize.cmaes import Cmaes, CmaesSettings
from frog_addon.optimize.cosyne import Cosyne, CosyneSettings
from frog_addon.optimize.esp import Esp, EspSettings
from lab import double_pole as dp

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
# from Gomez, Schmidhuber & Miikkulainen (2008), JMLR 9, "Accelerated neural
# evolution through cooperatively coevolved synapses" (its table of the
# non-Markov task), quoted at second hand: the paper's text was not reachable
# here to confirm the figures or the fitness they were obtained with.
PUBLISHED = {
    "esp": "7,374",
    "esp-paper": "7,374 (ESP)",
    "cosyne": "1,249",
    "cmaes": "3,521",
}
PUBLISHED_SOURCE = "Gomez, Schmidhuber & Miikkulainen 2008, JMLR 9 (quoted at second hand)"

# What a run yields: the episodes it submits next, each numbered by the run
# (0, 1, ... in the order it submits them) as (number, (genomes (P, H, L),
# max_steps, starts (6, P) or None)); it is sent back {number: (steps,
# jiggle)} of those of its episodes that ended since, whenever any did.
Episodes = tuple[np.ndarray, int, "np.ndarray | None"]
Answer = dict[int, tuple[np.ndarray, np.ndarray]]
Run = Generator[list[tuple[int, Episodes]], Answer, tuple[int | None, int | None]]


def generalisation(genome: np.ndarray) -> Episodes:
    starts = dp.generalisation_starts()
    genomes = np.broadcast_to(genome, (starts.shape[1], *genome.shape))
    return genomes, dp.GENERALISATION_STEPS, starts


class _Episodes:
    """A run's side of the pool: what it submitted, and the results come back."""

    def __init__(self):
        self.submitted = 0
        self.new: list[tuple[int, Episodes]] = []
        self.results: Answer = {}

    def submit(self, episodes: Episodes) -> int:
        self.new.append((self.submitted, episodes))
        self.submitted += 1
        return self.submitted - 1

    def more(self):
        """Hand over what was submitted; take the results of whatever ended."""
        new, self.new = self.new, []
        answer = yield new
        self.results.update(answer)

    def wait(self, number: int):
        while number not in self.results:
            yield from self.more()
        return self.results[number]


@dataclass
class _Champion:
    """A generation's champion that balanced its 1,000 training steps, and its tests."""

    evaluations: int  # the run's count when it was found
    genome: np.ndarray
    long: int | None = None  # the number of its 100,000-step episode
    starts: int | None = None  # of its 625 generalisation episodes
    balances: bool | None = None
    generalises: bool | None = None


def _verdict(champions: list[_Champion]):
    """Over the champions in the order found: (first balancer, first
    generaliser) once decided; ("open", first balancer or None) when every
    champion so far is decided and none generalises; None while an undecided
    champion could still change the answer."""
    first = None
    for champion in champions:
        if champion.balances is False:
            continue
        if first is None:
            if champion.balances is None:
                return None
            first = champion.evaluations
        if champion.generalises is None:
            return None
        if champion.generalises:
            if champion.balances is None:
                return None
            return first, champion.evaluations
    return "open", first


def seed_run(
    algorithm: str, seed: int, fitness: str, budget: int, network: str = "elman", optimizer=None
) -> Run:
    """One seed of one algorithm, as a generator of the episodes it needs;
    returns (evaluations to the first 100,000-step network, to the first
    generalising one), None where the budget ran out first. `optimizer`
    replaces the algorithm's own (tests look into it afterwards).

    With the damping fitness a champion's tests do not change what the
    algorithm does next (it was told the generation's fitness already), so
    the run goes on evolving while they run, and its answer is the first
    champion, in the order found, that passes them: the counts are those of
    testing each champion before evolving on, without waiting 100,000 pool
    steps for each test. Generations evolved past the answer are discarded."""
    if optimizer is None:
        length = dp.NETWORK_INPUTS + N_HIDDEN + (1 if network == "elman" else 0)
        optimizer = ALGORITHMS[algorithm](seed, length)
    episodes = _Episodes()
    if fitness == "steps":
        return (yield from _steps_run(optimizer, budget, episodes))
    champions: list[_Champion] = []
    tested: dict[int, tuple[_Champion, str]] = {}  # episode number -> (champion, which test)

    def test(champion: _Champion, which: str) -> None:
        if which == "long":
            champion.long = episodes.submit((champion.genome[None], dp.SOLVED_STEPS, None))
            tested[champion.long] = champion, which
        else:
            champion.starts = episodes.submit(generalisation(champion.genome))
            tested[champion.starts] = champion, which

    def take_test_results() -> None:
        for number in [number for number in tested if number in episodes.results]:
            champion, which = tested.pop(number)
            steps = episodes.results.pop(number)[0]
            if which == "long":
                champion.balances = bool(steps[0] >= dp.SOLVED_STEPS)
                if champion.balances and champion.starts is None:
                    test(champion, "starts")
            else:
                count = dp.generalisation_count(steps)
                champion.generalises = count >= dp.GENERALISATION_NEEDED
                if champion.generalises and champion.long is None:
                    test(champion, "long")

    while True:
        take_test_results()
        verdict = _verdict(champions)
        if verdict is not None and verdict[0] != "open":
            return verdict
        candidate = any(c.generalises and c.balances for c in champions)
        if optimizer.evaluations >= budget or candidate:
            if verdict is not None:  # all decided, none generalises, no budget left
                return verdict[1], None
            yield from episodes.more()  # wait for tests
            continue
        genomes = optimizer.ask().genomes  # (N, H, L); esp's H changes with its lesion test
        number = episodes.submit((genomes, dp.DAMPING_STEPS, None))
        steps, jiggle = yield from episodes.wait(number)
        del episodes.results[number]
        fit = dp.damping_fitness(steps, jiggle)
        optimizer.tell(-fit)
        best = int(np.argmax(fit))
        if steps[best] < dp.DAMPING_STEPS:
            continue
        # The training episode is the 100,000-step test's first 1,000 steps.
        # Until a 100,000-step network is known, a champion is tested for that
        # first; after, on the (cheaper) 625 starts first.
        champion = _Champion(optimizer.evaluations, np.array(genomes[best]))
        champions.append(champion)
        known = any(c.balances for c in champions)
        test(champion, "starts" if known else "long")


def _steps_run(optimizer, budget: int, episodes: _Episodes):
    """The steps fitness: each network trained on the 100,000-step episode; a
    network that balances it is counted at its own place in the generation."""
    first_balancer = None
    while optimizer.evaluations < budget:
        genomes = optimizer.ask().genomes
        before = optimizer.evaluations
        steps, _ = yield from episodes.wait(episodes.submit((genomes, dp.SOLVED_STEPS, None)))
        optimizer.tell(dp.balance_cost(steps))
        for index in np.flatnonzero(steps >= dp.SOLVED_STEPS):
            first_balancer = first_balancer or before + int(index) + 1
            starts, _ = yield from episodes.wait(episodes.submit(generalisation(genomes[index])))
            if dp.generalisation_count(starts) >= dp.GENERALISATION_NEEDED:
                return first_balancer, before + int(index) + 1
    return first_balancer, None


# --protocol originals: each algorithm on its original program's task and
# network (double_pole.ESP3 / COSYNE11), and where the program's figures are.
ORIGINAL_SETUPS = {
    "esp": ("esp3", "fully-recurrent-2"),
    "cosyne": ("cosyne11", "fully-recurrent"),
}
ORIGINAL_PROGRAMS = {"esp": "ESP 3.0", "cosyne": "CoSyNE 1.1"}
ORIGINALS_FILE = Path(__file__).resolve().parents[1] / "docs/results/double_pole_originals.jsonl"
TARGET_MEDIAN_RATIO = 1.25


def original_run(algorithm: str, seed: int, budget: int, optimizer=None):
    """One seed on the original programs' protocol (module docstring), as a
    generator of the episodes it needs; returns (episodes to the first
    100,000-step network or None where the budget ran out first, of the 625
    generalisation starts its champion holds or None)."""
    if optimizer is None:
        network = ORIGINAL_SETUPS[algorithm][1]
        length = dp.NETWORK_INPUTS + N_HIDDEN + (1 if network == "elman" else 0)
        optimizer = ALGORITHMS[algorithm](seed, length)
    episodes = _Episodes()
    count = 0
    while count < budget:
        generation = optimizer.ask()
        genomes = generation.genomes
        if isinstance(optimizer, Esp) and generation.neuron_indices is None:
            count += 1  # a lesion test: ESP 3.0 runs the unlesioned network first
        steps, _ = yield from episodes.wait(episodes.submit((genomes, dp.SOLVED_STEPS, None)))
        solved = np.flatnonzero(steps >= dp.SOLVED_STEPS)
        if solved.size:
            champion = genomes[int(solved[0])]
            starts, _ = yield from episodes.wait(episodes.submit(generalisation(champion)))
            return count + int(solved[0]) + 1, int((starts >= dp.GENERALISATION_STEPS).sum())
        count += len(genomes)
        optimizer.tell(dp.balance_cost(steps))
    return None, None


def run_together(runs: dict, on_result=None, **pool_options) -> dict:
    """Drive the generators `runs` ({key: seed_run(...)}) over one pool
    (pool_options: EpisodePool's task and network) until each returns;
    {key: its return value}. on_result(key, value) is called as each run
    ends; the episodes it still had running are cancelled."""
    pool = dp.EpisodePool(**pool_options)
    owner: dict[int, tuple] = {}  # pool request -> (run key, the run's episode number)
    results: dict = {}

    def advance(key, answer):
        try:
            submitted = runs[key].send(answer)
        except StopIteration as stop:
            results[key] = stop.value
            for request in [r for r, (k, _) in owner.items() if k == key]:
                pool.cancel(request)
                del owner[request]
            if on_result is not None:
                on_result(key, stop.value)
            return
        for number, (genomes, steps, starts) in submitted:
            owner[pool.submit(genomes, steps, starts)] = key, number
        if not any(k == key for k, _ in owner.values()):
            raise RuntimeError(f"run {key} waits with no episode running")

    for key in runs:
        advance(key, None)
    run_together.pool_steps = 0
    while owner:
        pool.step()
        run_together.pool_steps += 1
        if not pool.finished:
            continue
        answers: dict = {}
        for request in pool.finished:
            key, number = owner.pop(request)
            answers.setdefault(key, {})[number] = pool.pop(request)
        pool.finished.clear()
        for key, answer in answers.items():
            advance(key, answer)
    run_together.slot_steps = pool.slot_steps
    return results


def result_lines(path: Path, read) -> dict:
    """{(algorithm, seed): value} of the JSON lines of `path` (none if it is
    missing): `read(entry)` gives the line's (key, value), or None to skip it;
    a line it cannot read ends the bench with an error naming the line."""
    results = {}
    if not path.exists():
        return results
    for number, line in enumerate(path.read_text().splitlines(), 1):
        if not line.strip():
            continue
        try:
            found = read(json.loads(line))
        except (ValueError, KeyError, TypeError) as error:
            raise SystemExit(
                f"error: {path} line {number} is not a result line of this bench ({error}); "
                "give another --results file"
            ) from None
        if found is not None:
            key, value = found
            results[key] = value
    return results


def read_results(path: Path, settings: dict) -> dict:
    """{(algorithm, seed): (to 100,000 steps, to generalising)} of the lines
    of `path` made with `settings` (budget, fitness, task, network)."""

    def read(entry):
        key = (entry["algorithm"], int(entry["seed"]))
        counts = (entry["to_100000_steps"], entry["to_generalising"])
        same = entry.get("protocol") is None and all(  # not an originals-protocol line
            entry.get(name) == value for name, value in settings.items()
        )
        return (key, counts) if same else None

    return result_lines(path, read)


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
        "--algorithms", help=f"comma-separated, of {list(ALGORITHMS)} (default esp,cosyne,cmaes; "
        "esp,cosyne with --protocol originals)",
    )
    parser.add_argument(
        "--protocol", choices=("published", "originals"), default="published",
        help="published: the literature's criteria (default); originals: the original "
        "programs' own (their task and network, steps fitness, stop at 100,000 steps)",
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
    parser.add_argument(
        "--report-only", action="store_true",
        help="run nothing: summarise the runs the --results file holds (shards still running)",
    )
    args = parser.parse_args()
    if args.report_only and args.results is None:
        parser.error("--report-only reports a --results file; give --results FILE")
    originals = args.protocol == "originals"
    known = ORIGINAL_SETUPS if originals else ALGORITHMS
    algorithms = (args.algorithms or ("esp,cosyne" if originals else "esp,cosyne,cmaes")).split(",")
    unknown = sorted(set(algorithms) - set(known))
    if unknown:
        parser.error(f"unknown algorithms {unknown} for --protocol {args.protocol}; "
                     f"choose from {list(known)}")
    if originals:
        main_originals(args, algorithms)
        return

    seeds = range(args.first_seed, args.first_seed + args.seeds)
    print(
        f"double pole without velocities, {args.task} task, {args.fitness} fitness, "
        f"{args.network} network of {N_HIDDEN} hidden units, "
        f"seeds {seeds.start}..{seeds.stop - 1}, budget {args.budget:,} evaluations per seed, "
        f"runs of {args.results} only" if args.report_only
        else f"{os.cpu_count()} cores, all runs in one pool",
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

    if args.report_only:
        report_finished(algorithms, seeds, done)
        return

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
        f"wall, {run_together.pool_steps:,} pool steps, "
        f"{run_together.slot_steps:,} network-actions simulated"
    )
    report_finished(algorithms, seeds, results)


def report_finished(algorithms: list[str], seeds: range, results: dict) -> None:
    """Per algorithm, both counts over those of `seeds` it has a result for."""
    for algorithm in algorithms:
        finished = [seed for seed in seeds if (algorithm, seed) in results]
        balancers = [results[algorithm, seed][0] for seed in finished]
        generalisers = [results[algorithm, seed][1] for seed in finished]
        print(f"{algorithm}" + ("" if len(finished) == len(seeds) else
                                f" ({len(finished)} of the {len(seeds)} seeds finished)"))
        print(f"  to 100,000 steps:        {summary(balancers, len(finished))}")
        print(f"  to a generalising one:   {summary(generalisers, len(finished))}")
        print(f"  published (generalising): {PUBLISHED[algorithm]}, {PUBLISHED_SOURCE}")


def original_settings(algorithm: str, budget: int) -> dict:
    task, network = ORIGINAL_SETUPS[algorithm]
    return {"protocol": "originals", "budget": budget, "fitness": "steps", "task": task,
            "network": network}


def read_original_results(path: Path, budget: int) -> dict:
    """{(algorithm, seed): (episodes to 100,000 steps or None, the champion's
    generalisation starts held or None)} of the originals-protocol lines of
    `path` with this budget."""

    def read(entry):
        algorithm = entry["algorithm"]
        if entry.get("protocol") != "originals" or algorithm not in ORIGINAL_SETUPS:
            return None
        if any(entry.get(name) != value
               for name, value in original_settings(algorithm, budget).items()):
            return None
        return ((algorithm, int(entry["seed"])),
                (entry["to_100000_steps"], entry["champion_generalisation"]))

    return result_lines(path, read)


def read_programs(seeds: range | None = None, path: Path = ORIGINALS_FILE) -> dict:
    """{algorithm: [evaluations to solve per seed, None where unsolved]} of the
    original programs' runs (docs/results/double_pole_originals.jsonl) of
    `seeds` (their own seeds; all where None)."""
    programs: dict[str, list] = {}
    for line in path.read_text().splitlines():
        if line.strip():
            entry = json.loads(line)
            if seeds is not None and entry["seed"] not in seeds:
                continue
            programs.setdefault(entry["algorithm"], []).append(
                entry["evaluations"] if entry["solved"] else None)
    return programs


def spread(counts: list[int | None], seeds: int) -> str:
    found = [count for count in counts if count is not None]
    if not found:
        return f"success 0/{seeds}"
    return (f"success {len(found)}/{seeds}, mean {statistics.mean(found):,.0f}, "
            f"median {statistics.median(found):,.0f} (min {min(found):,}, max {max(found):,})")


def report_originals(algorithms: list[str], seeds: range, results: dict, budget: int) -> None:
    """The original programs' figures and ours side by side, per algorithm
    (the programs' runs of the same seed numbers, which are their own seeds)."""
    programs = read_programs(seeds)
    for algorithm in algorithms:
        task, network = ORIGINAL_SETUPS[algorithm]
        theirs = programs.get(algorithm, [])
        finished = [seed for seed in seeds if (algorithm, seed) in results]
        ours = [results[algorithm, seed][0] for seed in finished]
        print(f"\n{algorithm}: {ORIGINAL_PROGRAMS[algorithm]}'s protocol ({task} task, {network} "
              f"network of {N_HIDDEN} units); episodes to the first 100,000-step network")
        span = f"seeds {seeds.start}..{seeds.stop - 1}"
        program = ORIGINAL_PROGRAMS[algorithm]
        print(f"  {program} (the program, {span}): {spread(theirs, len(theirs))}")
        note = ("" if len(finished) == len(seeds)
                else f" ({len(finished)} of {len(seeds)} seeds finished)")
        print(f"  ours{note}: {spread(ours, len(finished))}")
        found = [count for count in ours if count is not None]
        solved = [count for count in theirs if count is not None]
        if found and solved:
            ratio = statistics.median(found) / statistics.median(solved)
            met = ratio <= TARGET_MEDIAN_RATIO and len(found) == len(ours)
            verdict = "met" if met else "NOT met"
            # an unsolved run enters at the budget: a lower bound of its count
            test = mann_whitney_exact([budget if c is None else c for c in ours],
                                      [budget if c is None else c for c in theirs])
            print(f"  median ours / program: {ratio:.2f} (target <= {TARGET_MEDIAN_RATIO}: "
                  f"{verdict}); exact two-sided Mann-Whitney p = {test.p_two_sided:.3g} "
                  f"(U = {test.u:g} of {test.n_first} x {test.n_second})")
        held = [results[algorithm, seed][1] for seed in finished if results[algorithm, seed][0]]
        if held:
            generalising = sum(h >= dp.GENERALISATION_NEEDED for h in held)
            print(f"  a separate row, our champions' generalisation test (625 starts, 1,000 "
                  f"actions): >= {dp.GENERALISATION_NEEDED} held in {generalising} of "
                  f"{len(held)}; median held {statistics.median(held):.0f}")


def main_originals(args, algorithms: list[str]) -> None:
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    print(
        f"double pole without velocities, the original programs' protocol, "
        f"seeds {seeds.start}..{seeds.stop - 1}, budget {args.budget:,} episodes per seed, "
        + (f"runs of {args.results} only" if args.report_only
           else f"{os.cpu_count()} cores, one pool per algorithm"),
        flush=True,
    )
    done = read_original_results(args.results, args.budget) if args.results else {}
    wanted = [(algorithm, seed) for algorithm in algorithms for seed in seeds]
    if done:
        print(f"{args.results}: {sum(key in done for key in wanted)} of these runs already done",
              flush=True)
    results = {key: done[key] for key in wanted if key in done}
    if not args.report_only:
        started = time.process_time()

        def report(key, value):
            if args.results:
                entry = {"algorithm": key[0], "seed": key[1],
                         **original_settings(key[0], args.budget),
                         "to_100000_steps": value[0], "to_generalising": None,
                         "champion_generalisation": value[1]}
                with args.results.open("a") as file:
                    file.write(json.dumps(entry) + "\n")
                    file.flush()
                    os.fsync(file.fileno())
            print(f"{key[0]:7s} seed {key[1]:3d}: 100,000 steps after {value[0]} episodes, "
                  f"champion holds {value[1]} of 625 starts "
                  f"(done at {time.process_time() - started:.0f} CPU s)", flush=True)

        for algorithm in algorithms:
            task, network = ORIGINAL_SETUPS[algorithm]
            runs = {key: original_run(*key, args.budget) for key in wanted
                    if key[0] == algorithm and key not in done}
            if runs:
                results.update(run_together(runs, report, task=dp.TASKS[task], network=network))
    report_originals(algorithms, seeds, results, args.budget)


if __name__ == "__main__":
    main()
