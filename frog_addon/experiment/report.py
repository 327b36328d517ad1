"""The comparison's report: one table row per finished run (the metrics of its
best network, replayed), the table as CSV and markdown, the per-mode means and
summary.md. Functions of the rows and settings; compare.Comparison collects the
rows and writes the files."""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..optimize.algorithms import ALGORITHM_NAMES
from ..optimize.cosyne import CosyneSettings
from ..sim.metrics import GAIT_JUMPS, JumpRule, episode_metrics
from .settings import MODES, CompareSettings
from .statistics import (
    bootstrap_interval,
    cliffs_delta_batch,
    fisher_exact,
    mann_whitney_exact,
    median_difference_batch,
)

TABLE_COLUMNS = (
    "mode",
    "seed",
    "generations",
    "evaluations",
    "cumulative_distance_m",
    "forward_distance_m",
    "jumps",
    "max_head_height_m",
    "airborne_time_s",
    "evolution_s",
)


@dataclass(frozen=True)
class RunRow:
    """One run's line of the table (metrics of its best network, replayed)."""

    mode: str
    seed: int
    generations: int
    evaluations: int
    cumulative_distance_m: float
    forward_distance_m: float
    jumps: int
    max_head_height_m: float
    airborne_time_s: float
    evolution_s: float
    """Wall time of the run's generations (summed over sessions)."""


@dataclass
class Report:
    folder: Path
    rows: list[RunRow]
    missing: list[str] = field(default_factory=list)
    """Runs not finished yet ("muscle-seed3"), absent from the rows."""
    files: list[Path] = field(default_factory=list)


def run_row(mode: str, seed: int, history: list[dict], trajectory,
            rule: JumpRule | None = None) -> RunRow:
    """The table line of a finished run from its history and replayed best."""
    metrics = episode_metrics(trajectory, JumpRule() if rule is None else rule)
    return RunRow(
        mode=mode,
        seed=seed,
        generations=len(history),
        evaluations=int(history[-1]["evaluations"]),
        cumulative_distance_m=metrics.cumulative_distance_m,
        forward_distance_m=metrics.forward_distance_m,
        jumps=metrics.jumps,
        max_head_height_m=metrics.max_head_height_m,
        airborne_time_s=metrics.airborne_time_s,
        evolution_s=float(sum(entry["seconds"] for entry in history)),
    )


def table_csv(rows: list[RunRow]) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(TABLE_COLUMNS)
    for row in rows:
        writer.writerow(_formatted(row))
    return buffer.getvalue()


def _formatted(row: RunRow) -> list[str]:
    return [
        row.mode,
        str(row.seed),
        str(row.generations),
        str(row.evaluations),
        f"{row.cumulative_distance_m:.3f}",
        f"{row.forward_distance_m:.3f}",
        str(row.jumps),
        f"{row.max_head_height_m:.3f}",
        f"{row.airborne_time_s:.3f}",
        f"{row.evolution_s:.0f}",
    ]


def table_markdown(rows: list[RunRow]) -> str:
    header = (
        "| mode | seed | generations | evaluations | final cumulative distance (m) | "
        "forward distance (m) | jumps | max head height (m) | airborne (s) | evolution (s) |"
    )
    lines = [header, "|" + "---|" * len(TABLE_COLUMNS)]
    lines += ["| " + " | ".join(_formatted(row)) + " |" for row in rows]
    return "\n".join(lines)


def mode_means_markdown(rows: list[RunRow], modes) -> str:
    lines = [
        "| mode | runs | cumulative distance (m), mean ± sd | forward (m) | jumps | "
        "max head height (m) |",
        "|---|---|---|---|---|---|",
    ]
    for mode in modes:
        chosen = [row for row in rows if row.mode == mode]
        if not chosen:
            continue

        def stat(key, digits=2, chosen=chosen):
            values = np.array([getattr(row, key) for row in chosen], dtype=float)
            spread = values.std(ddof=1) if len(values) > 1 else 0.0
            return f"{values.mean():.{digits}f} ± {spread:.{digits}f}"

        lines.append(
            f"| {mode} | {len(chosen)} | {stat('cumulative_distance_m', 1)} | "
            f"{stat('forward_distance_m')} | {stat('jumps', 1)} | {stat('max_head_height_m', 3)} |"
        )
    return "\n".join(lines)


def mode_test_markdown(rows: list[RunRow]) -> str:
    """The two modes compared (empty until both have a finished run): the seed
    pairs in which muscle control is better, the exact two-sided Mann-Whitney
    U test of the final fitness, the effect sizes (difference in medians,
    Cliff's delta) with 95 % bootstrap intervals, and Fisher's exact test of
    the gait rates."""
    fitness = {
        mode: {row.seed: row.cumulative_distance_m for row in rows if row.mode == mode}
        for mode in MODES
    }
    skeleton, muscle = fitness["skeleton"], fitness["muscle"]
    if not skeleton or not muscle:
        return ""
    pairs = sorted(skeleton.keys() & muscle.keys())
    muscle_better = sum(muscle[seed] < skeleton[seed] for seed in pairs)
    test = mann_whitney_exact(list(skeleton.values()), list(muscle.values()))
    difference = bootstrap_interval(list(muscle.values()), list(skeleton.values()),
                                    median_difference_batch)
    delta = bootstrap_interval(list(muscle.values()), list(skeleton.values()),
                               cliffs_delta_batch)
    gaits = {mode: sum(row.jumps >= GAIT_JUMPS for row in rows if row.mode == mode)
             for mode in MODES}
    gait_p = fisher_exact(gaits["muscle"], len(muscle) - gaits["muscle"],
                          gaits["skeleton"], len(skeleton) - gaits["skeleton"])
    return (
        f"Muscle control better (lower fitness) in {muscle_better} of {len(pairs)} seed pairs. "
        f"Exact two-sided Mann-Whitney U test on the final fitness ({test.n_first} skeleton "
        f"against {test.n_second} muscle runs, frog_addon/experiment/statistics.py): "
        f"U = {test.u:g} of {test.n_first * test.n_second}, p = {test.p_two_sided:.3g}.\n\n"
        f"Effect sizes, muscle against skeleton (negative: muscle lower, better), with 95 % "
        f"bootstrap intervals ({difference.resamples:,} resamples of each mode's runs): "
        f"difference in median fitness {interval_text(difference, '.1f')} m; Cliff's delta "
        f"{interval_text(delta, '.2f')}.\n\n"
        f"The gait (at least {GAIT_JUMPS} jumps): muscle {gaits['muscle']} of {len(muscle)}, "
        f"skeleton {gaits['skeleton']} of {len(skeleton)}; Fisher's exact two-sided "
        f"p = {gait_p:.3g}."
    )


def interval_text(interval, digits: str) -> str:
    """'-12.3 [-40.1, 8.0]': an estimate and its interval."""
    return (f"{interval.estimate:{digits}} [{interval.low:{digits}}, "
            f"{interval.high:{digits}}]")


def algorithm_settings_text(settings: CompareSettings) -> str:
    """What the algorithm ran with: the ESP options are ESP's alone; CoSyNE
    and CMA-ES keep their own defaults (docs/algorithms.md)."""
    if settings.algorithm == "esp":
        return (
            f"ESP with {settings.n_hidden} subpopulations of {settings.subpop_size} neurons, "
            f"{settings.trials_per_neuron} trials per neuron "
            f"({settings.subpop_size * settings.trials_per_neuron} networks per generation), "
            f"burst mutation after {settings.stagnation_generations} generations without "
            "improvement"
        )
    if settings.algorithm == "cosyne":
        # the frog's CoSyNE is CosyneSettings' defaults (optimize/algorithms.py)
        cosyne = CosyneSettings(settings.n_hidden, genome_length=1)
        return (
            f"CoSyNE 1.1's defaults: {cosyne.population_size} networks, "
            f"{cosyne.networks_per_generation - cosyne.population_size} children a generation "
            f"({cosyne.population_size} networks evaluated in the first generation, "
            f"{cosyne.networks_per_generation} after), burst mutation when a phase of "
            f"{cosyne.stagnation_generations} generations brought no improvement"
        )
    return (
        "CMA-ES from pycma, its defaults: population 4 + floor(3 ln n) for n weights, "
        "mean 0, sigma 1"
    )


def summary_markdown(settings: CompareSettings, rule: JumpRule, invocations: list[dict],
                     rows, missing, best_runs: dict[str, str]) -> str:
    """summary.md: the settings, the commands (`invocations`, from compare.json)
    that made the report, the runs' table and per-mode means, the files;
    `best_runs`: each mode's best run folder, relative to the report's."""
    title = (
        "Skeleton control against muscle control"
        if len(settings.modes) > 1
        else f"{settings.modes[0].capitalize()} control"
    )
    lines = [
        f"# {title}, evolved by {ALGORITHM_NAMES[settings.algorithm]}",
        "",
        "Fitness = the head's distance to the light summed over the episode's control "
        "steps (m); lower is better. Every number below is what the runs produced.",
        "",
        "## Settings",
        "",
        f"- seeds {list(settings.seeds)}, modes {list(settings.modes)}, symmetric I/O",
        f"- {settings.generations} generations, {settings.n_hidden} hidden neurons, "
        + algorithm_settings_text(settings),
        "- episode: "
        + (
            f"{settings.episode_steps} control steps"
            if settings.episode_steps is not None
            else "the model's (paper frog: 200 control steps of 1/60 s)"
        ),
        f"- a jump: no frog geom touching the floor for at least {rule.min_flight_s} s, "
        f"with the head rising at least {rule.min_head_rise_m * 100:.0f} cm above its "
        "take-off height (frog_addon/sim/metrics.py)",
        "",
        "## Commands that produced this report",
        "",
    ]
    for invocation in invocations:
        command = invocation["command"] or "(from Python: Comparison.run())"
        only = " (report only: evolved nothing)" if invocation.get("report_only") else ""
        lines.append(
            f"- `{command}`{only} — started {invocation['started_utc']}, "
            f"on {invocation['machine']}"
        )
    lines += ["", "## Runs", ""]
    if missing:
        lines += [
            f"**Not finished yet ({len(missing)}):** {', '.join(missing)}. Rerun the same "
            "command to resume them.",
            "",
        ]
    lines += [table_markdown(rows), "", "Per mode:", "", mode_means_markdown(rows, settings.modes)]
    test = mode_test_markdown(rows)
    if test:
        lines += ["", test]
    lines += ["", "## Files", ""]
    if rows:
        lines += [
            "- `fitness_curves.png`: best-so-far and generation-mean fitness per "
            "generation, mean over seeds with the range (min-max) shaded",
            "- `head_trajectories.png`: the head's path, side view (x forward, z up), every "
            "run thin, each mode's best run thick",
        ]
    lines.append("- `table.csv`: the table above")
    for mode, run in best_runs.items():
        lines.append(
            f"- `best/{mode}/trajectory.json` + `.npz`: the best {mode} frog "
            f"(`{run}`), for the Blender bake"
        )
    lines.append("- `runs/<mode>-seed<seed>/`: each run's folder (checkpoints, trajectory)")
    return "\n".join(lines) + "\n"
