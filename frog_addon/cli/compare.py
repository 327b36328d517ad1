"""The `compare` command: skeleton control against muscle control
(experiment/compare.py), hooked into cli/main.py through `COMMAND_MODULES`.

    python -m frog_addon compare --seeds 5 --out reports/x     # Table 2, 100 generations
    python -m frog_addon compare --seeds 5 --out reports/x     # again: resumes
    python -m frog_addon compare --seeds 2 --generations 3 --subpop-size 4 --trials 2 \\
        --hidden 4 --episode-steps 30 --out reports/tiny       # a quick look
    python -m frog_addon compare --seeds 5 --out reports/x --backend ray --address auto
    python -m frog_addon compare --seeds 5 --out reports/x --backend ray --runs-as-tasks
    python -m frog_addon compare --mode muscle --algorithm cosyne --seeds 5 --out reports/c

`--seeds N` means seeds 1..N (or `--seed-list 3,7`). One line per
generation goes to stdout; the report is rewritten after every finished run.
`--report-only` evolves nothing and writes the report of the finished runs.
Ctrl-C stops it (checkpoints are atomic: the last complete generation is
kept); the same command resumes.
"""

from __future__ import annotations

import sys

from ..evolve.run_settings import SessionSettings
from ..experiment.settings import (
    ESP_FIELDS,
    MODES,
    CompareError,
    CompareSettings,
    command_line,
)
from ..model.schema import bounds, setting_of
from .evolve import (
    add_backend_arguments,
    backend_from_arguments,
    check_session_options,
    refuse_esp_options,
)
from .main import UserError, add_setting_argument, path_argument, progress_bar


def add_subcommands(commands) -> None:
    defaults = CompareSettings()
    parser = commands.add_parser(
        "compare",
        help="evolve skeleton and muscle control on the paper frog and write a report",
        description="Run both control modes with the same seeds and budget (the paper's "
        "Table 2 by default) and write figures, a table and summary.md into --out. "
        "Rerunning the same command resumes unfinished runs.",
    )
    parser.add_argument("--out", type=path_argument, required=True, help="the report folder")
    seeds = setting_of(CompareSettings, "seeds")
    parser.add_argument(seeds.option, type=int, default=len(defaults.seeds),
                        help=f"{seeds.help}: 1..N; default {len(defaults.seeds)}")
    parser.add_argument("--seed-list", help="comma-separated seeds, instead of --seeds")
    for name in ("generations", "algorithm", "n_hidden"):
        add_setting_argument(parser, CompareSettings, name)
    add_setting_argument(parser, CompareSettings, "modes", unset=True, action="append",
                         note="repeatable; left out: both")
    # ESP's options: None when left out, so that another algorithm can refuse them
    for name in (*ESP_FIELDS, "episode_steps"):
        add_setting_argument(parser, CompareSettings, name, unset=True)
    from ..sim.variants import PRESETS

    add_setting_argument(parser, CompareSettings, "preset", choices=list(PRESETS))
    add_setting_argument(parser, SessionSettings, "threads")
    parser.add_argument(
        "--report-only",
        action="store_true",
        help="evolve nothing: write the report of the runs finished so far",
    )
    add_backend_arguments(parser)
    parser.add_argument(
        "--runs-as-tasks",
        action="store_true",
        help="with --backend ray: every run (seed x mode) one Ray task evolving it on a "
        "worker, all at once; --threads is then each run's threads (default 1). The report "
        "folder must be on a filesystem every node shares (docs/ray.md)",
    )
    parser.set_defaults(handler=_compare)


def _run_tasks(arguments):
    """A connected experiment.ray_tasks.RayRunTasks for --runs-as-tasks, else None."""
    if not arguments.runs_as_tasks:
        return None
    if arguments.backend != "ray":
        raise UserError("--runs-as-tasks needs --backend ray")
    chunk_options = {
        "--chunk-size": arguments.chunk_size,
        "--actors": arguments.actors,
        "--ray-timeout": arguments.ray_timeout,
    }
    given = [name for name, value in chunk_options.items() if value is not None]
    if given:
        raise UserError(
            f"{', '.join(given)} set the per-generation actors, which --runs-as-tasks does not "
            "use (each run evaluates on its own worker): leave them out, or drop --runs-as-tasks"
        )
    # imported here: `import ray` takes a second, and only this backend needs it
    from ..experiment.ray_tasks import RayBackendError, RayRunTasks, connect

    try:
        run_tasks = RayRunTasks(
            address=arguments.address, threads_per_run=arguments.threads or 1
        )
        connect(run_tasks.address)
    except (RayBackendError, ValueError) as error:
        raise UserError(str(error)) from None
    return run_tasks


# More runs than this in one report is a mistake (each run is a folder and
# hours of work), not an experiment.
MAX_SEEDS = 10_000


def _seeds(arguments) -> tuple[int, ...]:
    if arguments.seed_list is not None:
        try:
            seeds = tuple(int(part) for part in arguments.seed_list.split(","))
        except ValueError:
            raise UserError(
                f"--seed-list wants integers like 1,2,3, got {arguments.seed_list!r}"
            ) from None
        low = bounds(CompareSettings, "seeds")[0]
        if any(seed < low for seed in seeds):
            raise UserError(f"--seed-list wants seeds >= {low}, got {arguments.seed_list!r}")
    else:
        if not 1 <= arguments.seeds <= MAX_SEEDS:
            raise UserError(f"--seeds must be in 1..{MAX_SEEDS}, got {arguments.seeds}")
        seeds = tuple(range(1, arguments.seeds + 1))
    if len(seeds) > MAX_SEEDS:
        raise UserError(f"--seed-list: at most {MAX_SEEDS} seeds, got {len(seeds)}")
    return seeds


def _esp_options(arguments) -> dict:
    """The CompareSettings fields of ESP's options, refused for another algorithm."""

    given = {"subpop_size": arguments.subpop_size, "trials_per_neuron": arguments.trials,
             "stagnation_generations": arguments.stagnation}
    refuse_esp_options(arguments.algorithm, given)
    return {name: getattr(CompareSettings, name) if value is None else value
            for name, value in given.items()}


def _modes(arguments) -> tuple[str, ...]:
    """The modes in MODES' order (skeleton, muscle), each once."""
    if not arguments.mode:
        return MODES
    return tuple(mode for mode in MODES if mode in arguments.mode)


class _ComparisonBar:
    """One tqdm bar over every generation of the comparison (its ETA is the
    whole comparison's), the log's lines printed above it; plain lines where
    tqdm is missing or no bar is opened (run tasks evolve on their workers)."""

    def __init__(self):
        self.bar = None

    def open(self, done: int, total: int) -> None:
        self.bar = progress_bar(total=total, initial=done, unit="gen", desc="compare")

    def write(self, text: str) -> None:
        if self.bar is None:
            print(text, flush=True)
        else:
            self.bar.write(text)

    def update(self, name: str, event) -> None:
        if self.bar is not None:
            self.bar.set_postfix_str(f"{name} best {event.best_fitness:.2f}", refresh=False)
            self.bar.update(1)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _compare(arguments) -> int:
    from ..experiment.compare import Comparison

    check_session_options(arguments)
    try:
        settings = CompareSettings(
            seeds=_seeds(arguments),
            generations=arguments.generations,
            algorithm=arguments.algorithm,
            n_hidden=arguments.hidden,
            **_esp_options(arguments),
            episode_steps=arguments.episode_steps,
            preset=arguments.preset,
            modes=_modes(arguments),
        )
        bar = _ComparisonBar()
        comparison = Comparison(
            arguments.out,
            settings,
            command=command_line(arguments.out, settings, arguments.report_only),
            nthread=arguments.threads,
            log=bar.write,
            progress=bar.update,
            **(
                {"run_tasks": _run_tasks(arguments)}
                if arguments.runs_as_tasks
                else {"backend": backend_from_arguments(arguments)}
            ),
        )
        comparison.check_feasible()  # before the bar shows
        if not (arguments.runs_as_tasks or arguments.report_only):
            bar.open(*comparison.generations_done())
        try:
            report = comparison.run(report_only=arguments.report_only)
        finally:
            bar.close()
    except CompareError as error:
        raise UserError(str(error)) from None
    except KeyboardInterrupt:
        if not (arguments.out / "compare.json").is_file():
            raise  # still starting: main says so
        print(
            "cancelled; every run keeps its last complete generation: the same command resumes",
            file=sys.stderr,
        )
        return 130
    print(f"report: {report.folder / 'summary.md'} ({len(report.rows)} runs)")
    if report.missing:
        print(f"not finished: {', '.join(report.missing)}")
    return 0
