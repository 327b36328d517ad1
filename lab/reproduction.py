"""The paper's question over many seeds: skeleton against muscle control, for
each algorithm, from `compare` reports (the same budget in episodes):

    python -m frog_addon compare --seeds 20 --generations 100 --out reports/esp20
    python -m frog_addon compare --algorithm cosyne --seeds 10 --generations 167 \\
        --out reports/cosyne10
    python -m lab.reproduction reports/esp20 reports/cosyne10 --out docs/results/paper20

An algorithm's runs may come from several reports, of one mode or both, made
with the same settings but for their seeds and modes (more seeds of one mode,
run later: `compare --mode muscle --seed-list 11,12,...`); a run given twice
is an error.

writes OUT/table.csv (one row per finished run: algorithm, mode, seed, final
fitness, forward distance, jumps, the gait, the torso's turns (root_turns),
episodes to the gait's level) and
prints the markdown of docs/results.md: per algorithm and mode the final
fitness, forward distance, jumps, the gait rate and the episodes to the gait;
per algorithm the modes compared (exact Mann-Whitney p, the difference in
median fitness and Cliff's delta with 95 % bootstrap intervals, Fisher's
exact test of the gait rates); per mode the algorithms' gait rates compared
(Fisher). Only finished runs count; the unfinished ones are named.

"Episodes to the gait" is read from the fitness, as in
lab/algorithm_comparison.py: the episode after which the best network so far
first scored at or below the gait's level. The reading holds for a set of
runs only if the level separates them by their final jumps (every run at or
below it has the gait, every run above it has not); where it does not, the
row says so instead of a number.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
from pathlib import Path

import numpy as np

from frog_addon.experiment.compare import COMPARE_FILE, Comparison, read_compare_file
from frog_addon.experiment.report import interval_text
from frog_addon.experiment.settings import MODES, CompareError, CompareSettings
from frog_addon.experiment.statistics import (
    bootstrap_interval,
    cliffs_delta_batch,
    fisher_exact,
    mann_whitney_exact,
    median_difference_batch,
)
from frog_addon.sim.metrics import GAIT_JUMPS
from lab.algorithm_comparison import (
    GAIT_FITNESS_M,
    episodes_to,
    fitness_spread,
    gait_runs,
    median_episodes_text,
    write_table,
)

COLUMNS = (
    "algorithm", "mode", "seed", "generations", "episodes", "cumulative_distance_m",
    "forward_distance_m", "jumps", "gait", "root_turns", "episodes_to_gait_level", "evolution_s",
)  # fmt: skip


def root_turns(quaternions_wxyz) -> float:
    """How many whole turns the root body (the frog's torso) rolled over
    forwards or backwards in an episode: its net rotation about the world's
    lateral (y) axis, from its (frames, 4) orientations, in turns (360
    degrees). A frog that jumps or bounds stays upright (well under 1); one
    that tumbles end over end turns once per somersault."""
    w, x, y, z = np.asarray(quaternions_wxyz, dtype=float).T
    forward_x, forward_z = 1 - 2 * (y * y + z * z), 2 * (x * z - w * y)  # the body's x axis
    pitch = np.unwrap(np.arctan2(-forward_z, forward_x))
    return float(abs(pitch[-1] - pitch[0]) / (2 * np.pi))


def load(folder: Path):
    """(settings, [(RunRow, history)], missing, {(mode, seed): root turns}) of
    one report."""
    document = read_compare_file(folder / COMPARE_FILE)
    settings = CompareSettings.from_json(document["settings"])
    rows, histories, trajectories, missing = Comparison(
        folder, settings, log=lambda _: None).collect()
    turns = {key: root_turns(trajectory.body_quaternion_wxyz[:, 0])
             for key, trajectory in trajectories.items()}
    return settings, [(row, histories[(row.mode, row.seed)]) for row in rows], missing, turns


def level_separates(runs: list, level: float) -> bool:
    """Whether the final fitness at or below `level` is exactly the gait."""
    return all((row.cumulative_distance_m <= level) == (row.jumps >= GAIT_JUMPS)
               for row, _ in runs)


def mode_line(algorithm: str, mode: str, runs: list, level: float | None,
              turns: list[float]) -> str:
    """The markdown row of one algorithm's runs of one mode; `turns`, each
    run's root turns."""
    rows = [row for row, _ in runs]
    fitness = [row.cumulative_distance_m for row in rows]
    gaits = gait_runs(rows)
    if level is None:
        reached = "n/a (not the shipped frog's episode)"
    elif not level_separates(runs, level):
        reached = f"not readable ({level:g} m does not separate the gait)"
    else:
        found = [count for _, history in runs
                 if (count := episodes_to(history, level)) is not None]
        reached = median_episodes_text(found)
    spread = fitness_spread(fitness)
    return (
        f"| {algorithm} | {mode} | {len(rows)} | {statistics.median(fitness):.1f} | "
        f"{statistics.mean(fitness):.1f} ± {spread:.1f} | "
        f"{statistics.mean(row.forward_distance_m for row in rows):.2f} | "
        f"{statistics.mean(row.jumps for row in rows):.1f} | {gaits} of {len(rows)} | "
        f"{sum(turn >= 1 for turn in turns)} of {len(rows)} | {reached} |"
    )


def gait_counts(runs: list) -> tuple[int, int]:
    """(with the gait, without) of runs."""
    gaits = gait_runs(row for row, _ in runs)
    return gaits, len(runs) - gaits


def modes_line(algorithm: str, by_mode: dict) -> str:
    """The markdown row of one algorithm's muscle runs against its skeleton runs."""
    muscle = [row.cumulative_distance_m for row, _ in by_mode["muscle"]]
    skeleton = [row.cumulative_distance_m for row, _ in by_mode["skeleton"]]
    test = mann_whitney_exact(skeleton, muscle)
    difference = bootstrap_interval(muscle, skeleton, median_difference_batch)
    delta = bootstrap_interval(muscle, skeleton, cliffs_delta_batch)
    gait_p = fisher_exact(*gait_counts(by_mode["muscle"]), *gait_counts(by_mode["skeleton"]))
    return (
        f"| {algorithm} | {len(muscle)} + {len(skeleton)} | {test.p_two_sided:.3g} | "
        f"{interval_text(difference, '.1f')} | {interval_text(delta, '.2f')} | {gait_p:.3g} |"
    )


def algorithms_line(mode: str, first: str, second: str, runs: dict) -> str:
    """The markdown row of two algorithms' gait rates and fitness on one mode."""
    a, b = runs[first][mode], runs[second][mode]
    test = mann_whitney_exact([row.cumulative_distance_m for row, _ in a],
                              [row.cumulative_distance_m for row, _ in b])
    (gait_a, _), (gait_b, _) = gait_counts(a), gait_counts(b)
    return (
        f"| {mode} | {first} {gait_a} of {len(a)}, {second} {gait_b} of {len(b)} | "
        f"{fisher_exact(*gait_counts(a), *gait_counts(b)):.3g} | {test.p_two_sided:.3g} |"
    )


def table_row(algorithm: str, level: float | None, row, history, turns: float) -> dict:
    to_level = None if level is None else episodes_to(history, level)
    return {
        "algorithm": algorithm, "mode": row.mode, "seed": row.seed,
        "generations": row.generations, "episodes": row.evaluations,
        "cumulative_distance_m": f"{row.cumulative_distance_m:.3f}",
        "forward_distance_m": f"{row.forward_distance_m:.3f}", "jumps": row.jumps,
        "gait": "yes" if row.jumps >= GAIT_JUMPS else "no", "root_turns": f"{turns:.1f}",
        "episodes_to_gait_level": "" if level is None else "never" if to_level is None
        else to_level,
        "evolution_s": f"{row.evolution_s:.0f}",
    }  # fmt: skip


def budget(settings: CompareSettings) -> CompareSettings:
    """What the reports of one algorithm must share: all but seeds and modes."""
    return dataclasses.replace(settings, seeds=(1,), modes=MODES)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("reports", type=Path, nargs="+", help="compare folders")
    parser.add_argument("--out", type=Path, required=True, help="where table.csv goes")
    parser.add_argument("--gait-level", type=float, default=GAIT_FITNESS_M,
                        help=f"the gait's fitness level in m (default {GAIT_FITNESS_M:g})")
    arguments = parser.parse_args(argv)

    table, runs = [], {}  # runs: {algorithm: {mode: [(RunRow, history)]}}
    levels, turns, budgets = {}, {}, {}  # turns: {algorithm: {(mode, seed): root turns}}
    for folder in arguments.reports:
        try:
            settings, finished, missing, run_turns = load(folder)
        except CompareError as error:
            print(f"error: {error}", file=sys.stderr)
            return 2
        algorithm = settings.algorithm
        if budgets.setdefault(algorithm, budget(settings)) != budget(settings):
            print(f"error: {folder}: its {algorithm} runs were made with other settings than "
                  f"the first {algorithm} report's; give reports of one budget", file=sys.stderr)
            return 2
        known = turns.setdefault(algorithm, {})
        if twice := sorted(set(known) & set(run_turns)):
            print(f"error: {folder}: {algorithm} {twice[0][0]} seed {twice[0][1]} is in an "
                  "earlier report too; give each run once", file=sys.stderr)
            return 2
        if missing:
            print(f"{folder}: not finished, left out: {', '.join(missing)}", file=sys.stderr)
        # the level is the shipped frog's over its 200-step episode
        shipped = (settings.preset, settings.episode_steps) == ("paper", None)
        level = levels[algorithm] = arguments.gait_level if shipped else None
        by_mode = runs.setdefault(algorithm, {mode: [] for mode in MODES})
        known.update(run_turns)
        for row, history in finished:
            by_mode[row.mode].append((row, history))
            table.append(table_row(settings.algorithm, level, row, history,
                                   run_turns[(row.mode, row.seed)]))
    if not table:
        print("error: no finished run in the reports given; run compare first", file=sys.stderr)
        return 2

    write_table(table, COLUMNS, arguments.out)

    print(f"| algorithm | mode | runs | final fitness (m), median | mean ± sd | forward (m), "
          f"mean | jumps, mean | the gait (>= {GAIT_JUMPS} jumps) | rolled over (root turned "
          ">= once) | episodes to the gait's level, median |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for algorithm, by_mode in runs.items():
        for mode in ("muscle", "skeleton"):
            if by_mode[mode]:
                mode_turns = [turns[algorithm][(mode, row.seed)] for row, _ in by_mode[mode]]
                print(mode_line(algorithm, mode, by_mode[mode], levels[algorithm], mode_turns))
    print()
    print("| algorithm | runs, muscle + skeleton | Mann-Whitney p | difference in median "
          "fitness (m), muscle - skeleton [95 % CI] | Cliff's delta [95 % CI] | "
          "Fisher p, gait rates |")
    print("|---|---|---|---|---|---|")
    for algorithm, by_mode in runs.items():
        if by_mode["muscle"] and by_mode["skeleton"]:
            print(modes_line(algorithm, by_mode))
    algorithms = list(runs)
    if len(algorithms) == 2:
        first, second = algorithms
        print()
        print("| mode | the gait | Fisher p | Mann-Whitney p, final fitness |")
        print("|---|---|---|---|")
        for mode in ("muscle", "skeleton"):
            if runs[first][mode] and runs[second][mode]:
                print(algorithms_line(mode, first, second, runs))
    print(f"\nwritten: {arguments.out / 'table.csv'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
