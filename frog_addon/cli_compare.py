"""The `compare` command: skeleton control against muscle control (compare.py),
hooked into cli.py through `cli.COMMAND_MODULES`.

    python -m frog_addon compare --seeds 5 --out reports/x     # Table 2, 100 generations
    python -m frog_addon compare --seeds 5 --out reports/x     # again: resumes
    python -m frog_addon compare --seeds 2 --generations 3 --subpop-size 4 --trials 2 \\
        --hidden 4 --episode-steps 30 --out reports/tiny       # a quick look
    python -m frog_addon compare --seeds 5 --out reports/x --backend ray --address auto

`--seeds N` means seeds 1..N (or `--seed-list 3,7`). One line per
generation goes to stdout; the report is rewritten after every finished run.
Ctrl-C stops it (checkpoints are atomic: the last complete generation is
kept); the same command resumes.
"""

from __future__ import annotations

from pathlib import Path

from .cli import UserError


def add_subcommands(commands) -> None:
    from .compare import CompareSettings

    defaults = CompareSettings()
    parser = commands.add_parser(
        "compare",
        help="evolve skeleton and muscle control on the paper frog and write a report",
        description="Run both control modes with the same seeds and budget (the paper's "
        "Table 2 by default) and write figures, a table and summary.md into --out. "
        "Rerunning the same command resumes unfinished runs.",
    )
    parser.add_argument("--out", type=Path, required=True, help="the report folder")
    parser.add_argument("--seeds", type=int, default=len(defaults.seeds), help="seeds 1..N")
    parser.add_argument("--seed-list", help="comma-separated seeds, instead of --seeds")
    parser.add_argument("--generations", type=int, default=defaults.generations)
    parser.add_argument("--hidden", type=int, default=defaults.n_hidden, help="hidden neurons")
    parser.add_argument("--subpop-size", type=int, default=defaults.subpop_size)
    parser.add_argument("--trials", type=int, default=defaults.trials_per_neuron)
    parser.add_argument("--stagnation", type=int, default=defaults.stagnation_generations)
    parser.add_argument(
        "--episode-steps", type=int, help="control steps per episode (default: the model's, 200)"
    )
    parser.add_argument("--threads", type=int, default=0, help="simulation threads (0: all cores)")
    from .cli_evolve import add_backend_arguments

    add_backend_arguments(parser)
    parser.set_defaults(handler=_compare)


def _seeds(arguments) -> tuple[int, ...]:
    if arguments.seed_list:
        try:
            return tuple(int(part) for part in arguments.seed_list.split(","))
        except ValueError:
            raise UserError(
                f"--seed-list wants integers like 1,2,3, got {arguments.seed_list!r}"
            ) from None
    if arguments.seeds < 1:
        raise UserError(f"--seeds must be >= 1, got {arguments.seeds}")
    return tuple(range(1, arguments.seeds + 1))


def _compare(arguments) -> int:
    from .cli_evolve import backend_from_arguments
    from .compare import CompareError, CompareSettings, Comparison, command_line

    try:
        settings = CompareSettings(
            seeds=_seeds(arguments),
            generations=arguments.generations,
            n_hidden=arguments.hidden,
            subpop_size=arguments.subpop_size,
            trials_per_neuron=arguments.trials,
            stagnation_generations=arguments.stagnation,
            episode_steps=arguments.episode_steps,
        )
        comparison = Comparison(
            arguments.out,
            settings,
            command=command_line(arguments.out, settings),
            nthread=arguments.threads,
            log=lambda text: print(text, flush=True),
            backend=backend_from_arguments(arguments),
        )
        report = comparison.run()
    except CompareError as error:
        raise UserError(str(error)) from None
    print(f"report: {report.folder / 'summary.md'} ({len(report.rows)} runs)")
    if report.missing:
        print(f"not finished: {', '.join(report.missing)}")
    return 0
