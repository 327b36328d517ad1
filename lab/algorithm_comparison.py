"""The algorithm comparison of docs/algorithms.md: ESP, CoSyNE and CMA-ES on
the muscle frog, from one muscle-only `compare` report per algorithm (made
with the same seeds and about the same number of episodes):

    python -m frog_addon compare --mode muscle --algorithm esp --generations 100 \\
        --seeds 5 --out reports/alg-esp
    python -m frog_addon compare --mode muscle --algorithm cosyne --generations 167 \\
        --seeds 5 --out reports/alg-cosyne
    python -m frog_addon compare --mode muscle --algorithm cmaes --generations 417 \\
        --seeds 5 --out reports/alg-cmaes
    python -m lab.algorithm_comparison reports/alg-esp reports/alg-cosyne \\
        reports/alg-cmaes --out docs/algorithms

writes OUT/fitness_curves.png (best network so far against episodes, per
algorithm the mean over its seeds with the min-max range), OUT/table.csv (one
row per run) and prints the markdown tables of docs/algorithms.md. Only
finished runs count; the unfinished ones are named.

"The jumping gait": the replayed best network jumps at least GAIT_JUMPS times
(frog_addon/sim/metrics.py's jump rule). When it was found is read from the
fitness: the episode after which the best network so far first scored at or
below GAIT_FITNESS_M. In the 10-seed reproduction (docs/results.md) every ESP
muscle frog at or below it jumps 9-11 times and every one above it 1-2 times;
the table checks the reading against each run's final jumps.
"""

from __future__ import annotations

import argparse
import csv
import io
import statistics
import sys
from pathlib import Path

import numpy as np

from frog_addon.experiment.compare import COMPARE_FILE, Comparison, read_compare_file
from frog_addon.experiment.plots import import_pyplot, save_figure
from frog_addon.experiment.settings import CompareError, CompareSettings
from frog_addon.model import files
from frog_addon.sim.metrics import GAIT_JUMPS

GAIT_FITNESS_M = 880.0
MODE = "muscle"
ALGORITHM_COLOURS = {"esp": "tab:red", "cosyne": "tab:green", "cmaes": "tab:purple"}
COLUMNS = (
    "algorithm", "seed", "generations", "episodes", "cumulative_distance_m",
    "forward_distance_m", "jumps", "gait", "episodes_to_gait_fitness", "evolution_s",
)  # fmt: skip


def load(folder: Path):
    """(settings, rows, histories, missing) of one muscle-only report folder."""
    document = read_compare_file(folder / COMPARE_FILE)
    settings = CompareSettings.from_json(document["settings"])
    if settings.modes != (MODE,):
        raise CompareError(f"{folder}: made with modes {settings.modes}; compare --mode muscle")
    rows, histories, _, missing = Comparison(folder, settings, log=lambda _: None).collect()
    return settings, rows, histories, missing


def episodes_to(history: list[dict], level: float) -> int | None:
    """Episodes evaluated when the best network so far first scored <= level."""
    for entry in history:
        if entry["best_fitness_so_far"] <= level:
            return int(entry["evaluations"])
    return None


def gait_runs(rows) -> int:
    """How many of the runs' best networks have the gait."""
    return sum(row.jumps >= GAIT_JUMPS for row in rows)


def fitness_spread(fitness: list[float]) -> float:
    """The sample standard deviation (0 for one run)."""
    return statistics.stdev(fitness) if len(fitness) > 1 else 0.0


def median_episodes_text(found: list[int]) -> str:
    """'2,400 (13 runs)': the median episodes to the gait's level of the runs
    that reached it, or 'never'."""
    return f"{statistics.median(found):,.0f} ({len(found)} runs)" if found else "never"


def summary_line(algorithm: str, runs: list) -> str:
    """The markdown row of one algorithm's runs [(RunRow, level, episodes to it)]."""
    rows = [row for row, _, _ in runs]
    fitness = [row.cumulative_distance_m for row in rows]
    gaits = gait_runs(rows)
    found = [count for _, level, count in runs if level is not None and count is not None]
    if any(level is None for _, level, _ in runs):
        reached = "n/a (not the shipped frog's episode)"
    else:
        reached = median_episodes_text(found)
    spread = fitness_spread(fitness)
    return (
        f"| {algorithm} | {len(rows)} | {statistics.mean(fitness):.1f} ± {spread:.1f} | "
        f"{statistics.mean(row.jumps for row in rows):.1f} | {gaits} of {len(rows)} | "
        f"{reached} | {statistics.median(row.evolution_s for row in rows):.0f} |"
    )


def write_table(table: list[dict], columns, out: Path) -> None:
    """The rows as out/table.csv, the folder made if missing."""
    out.mkdir(parents=True, exist_ok=True)
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=columns, lineterminator="\n")
    writer.writeheader()
    writer.writerows(table)
    files.write_text(out / "table.csv", text.getvalue())


def plot(curves: dict, path: Path) -> None:
    """curves: {algorithm: [(episodes (G,), best so far (G,)) per seed]}."""
    pyplot = import_pyplot()
    figure, axis = pyplot.subplots(figsize=(7.5, 4.5))
    for algorithm, runs in curves.items():
        # the runs of one algorithm share their generations' sizes, so their
        # episode counts line up; cut to the shortest
        length = min(len(episodes) for episodes, _ in runs)
        episodes = runs[0][0][:length]
        values = np.array([best[:length] for _, best in runs])
        colour = ALGORITHM_COLOURS.get(algorithm)
        axis.plot(episodes, values.mean(axis=0), color=colour,
                  label=f"{algorithm} ({len(runs)} seeds)")
        axis.fill_between(episodes, values.min(axis=0), values.max(axis=0), color=colour,
                          alpha=0.18, linewidth=0)
    axis.axhline(GAIT_FITNESS_M, color="grey", linestyle=":", linewidth=1,
                 label=f"{GAIT_FITNESS_M:g} m (the gait's level)")
    axis.set_xlabel("episodes evaluated")
    axis.set_ylabel("summed head-to-light distance (m)")
    axis.set_title("Muscle frog, best network so far (lower is better):\n"
                   "mean over seeds (line), min-max over seeds (shaded)")
    axis.grid(alpha=0.3)
    axis.legend()
    figure.tight_layout()
    save_figure(figure, path, pyplot)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("reports", type=Path, nargs="+", help="compare --mode muscle folders")
    parser.add_argument("--out", type=Path, required=True, help="where the figure and table go")
    arguments = parser.parse_args(argv)

    table, curves, by_algorithm = [], {}, {}
    for folder in arguments.reports:
        try:
            settings, rows, histories, missing = load(folder)
        except CompareError as error:
            print(f"error: {error}", file=sys.stderr)
            return 2
        if missing:
            print(f"{folder}: not finished, left out: {', '.join(missing)}", file=sys.stderr)
        algorithm = settings.algorithm
        # the level is the shipped frog's over its 200-step episode
        shipped = (settings.preset, settings.episode_steps) == ("paper", None)
        level = GAIT_FITNESS_M if shipped else None
        seen = {row.seed for row, _, _ in by_algorithm.get(algorithm, [])}
        repeated = sorted(seen & {row.seed for row in rows})
        if repeated:
            print(f"error: {folder}: {algorithm} seeds {repeated} are in an earlier report "
                  "too; give each run once", file=sys.stderr)
            return 2
        for row in rows:
            history = histories[(MODE, row.seed)]
            to_level = None if level is None else episodes_to(history, level)
            curves.setdefault(algorithm, []).append((
                np.array([entry["evaluations"] for entry in history]),
                np.array([entry["best_fitness_so_far"] for entry in history]),
            ))
            by_algorithm.setdefault(algorithm, []).append((row, level, to_level))
            table.append({
                "algorithm": algorithm, "seed": row.seed, "generations": row.generations,
                "episodes": row.evaluations,
                "cumulative_distance_m": f"{row.cumulative_distance_m:.3f}",
                "forward_distance_m": f"{row.forward_distance_m:.3f}", "jumps": row.jumps,
                "gait": "yes" if row.jumps >= GAIT_JUMPS else "no",
                "episodes_to_gait_fitness": (
                    "" if level is None else "never" if to_level is None else to_level
                ),
                "evolution_s": f"{row.evolution_s:.0f}",
            })  # fmt: skip
    summaries = [summary_line(algorithm, runs) for algorithm, runs in by_algorithm.items()]
    if not table:
        print("error: no finished run in the reports given; run compare first", file=sys.stderr)
        return 2

    write_table(table, COLUMNS, arguments.out)
    plot(curves, arguments.out / "fitness_curves.png")

    print("| algorithm | runs | final fitness (m), mean ± sd | jumps, mean | "
          f"the gait (>= {GAIT_JUMPS} jumps) | episodes to <= {GAIT_FITNESS_M:g} m, median | "
          "evolution (s), median |")
    print("|---|---|---|---|---|---|---|")
    print("\n".join(summaries))
    print()
    print("| " + " | ".join(COLUMNS) + " |")
    print("|" + "---|" * len(COLUMNS))
    for row in table:
        print("| " + " | ".join(str(row[column]) for column in COLUMNS) + " |")
    print(f"\nwritten: {arguments.out / 'table.csv'}, {arguments.out / 'fitness_curves.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
