"""The engine's commands: `evolve` and `replay` (hooked into cli/main.py through
`COMMAND_MODULES`).

    python -m frog_addon evolve --preset paper --mode muscle --generations 100 --seed 1 --out runs/x
    python -m frog_addon evolve --resume runs/x          # continue a cancelled run
    python -m frog_addon replay runs/x                   # best network -> trajectory.json/.npz
    python -m frog_addon evolve ... --backend ray --address auto   # on a Ray cluster (docs/ray.md)

`evolve` shows a progress bar (tqdm when installed), checkpoints every
generation into the run folder, and at the end replays the best network into
the folder's trajectory. Ctrl-C cancels cleanly: the folder keeps the last
complete generation and `--resume` continues it bit-identically. Fitness is
the head's distance to the light summed over the episode: lower is better.
"""

from __future__ import annotations

import argparse
import math
import os
import queue
import sys
import time
from dataclasses import replace
from pathlib import Path

from ..evolve.run import EvolutionRun
from ..evolve.run_folder import RunFolderError, check_new_run_folder, read_history, read_run_folder
from ..evolve.run_settings import RunSettings, SessionSettings
from ..experiment.settings import ESP_FIELDS
from ..model import files
from ..model.schema import default_of, setting_of, settings_of
from ..model.spec import FrogSpec
from ..optimize.algorithms import ALGORITHM_NAMES
from .main import (
    EXIT_USER_ERROR,
    UserError,
    add_model_arguments,
    add_setting_argument,
    path_argument,
    progress_bar,
    spec_from_arguments,
    user_error_message,
)

# `evolve`'s exit status when the run ended but (nearly) every simulation diverged.
EXIT_UNSTABLE = 3


def add_subcommands(commands) -> None:
    evolve = commands.add_parser(
        "evolve",
        help="evolve a controller with ESP (checkpointed run folder)",
        description="Evolve a recurrent controller with ESP. Fitness: summed head-to-light "
        "distance, lower is better.",
    )
    add_model_arguments(evolve, mode=True)
    evolve.add_argument("--out", type=path_argument, help="the run folder to create")
    evolve.add_argument(
        "--resume", type=path_argument, metavar="RUN", help="continue the run in RUN"
    )
    # left out (None): a new run's default, or a resumed run's own
    for name in ("generations", "seed", "algorithm", "n_hidden", *ESP_FIELDS):
        add_setting_argument(evolve, RunSettings, name, unset=True)
    add_setting_argument(evolve, RunSettings, "lesion_test")
    evolve.add_argument("--asymmetric", action="store_true", help=asymmetric_help())
    add_setting_argument(evolve, SessionSettings, "threads")
    evolve.add_argument("--no-replay", action="store_true", help="skip the final replay")
    add_backend_arguments(evolve)
    evolve.set_defaults(handler=_evolve)

    replay = commands.add_parser(
        "replay",
        help="replay a run's best network into its folder, or an example run into --out",
        description="Replay a run's best network (trajectory.json/.npz into the run folder), "
        "or an example run (a folder with example.json, e.g. examples/runs/paper-muscle) "
        "into --out, checked against the fitness recorded with it, bit for bit.",
    )
    replay.add_argument("run", type=path_argument, help="the run folder or example run folder")
    replay.add_argument("--out", type=path_argument, help="where an example run's trajectory goes")
    add_setting_argument(replay, SessionSettings, "threads", help=argparse.SUPPRESS)
    replay.set_defaults(handler=_replay)

    example = commands.add_parser(
        "example",
        help="save a finished run's best network as an example run (JSON + npz)",
        description="Write the best network of a finished run, its model and settings and "
        "the fitness recorded for it into --out, a few files that `replay` and Blender's "
        "Load Example Run replay without evolving.",
    )
    example.add_argument("run", type=path_argument, help="the finished run folder")
    example.add_argument(
        "--out", type=path_argument, required=True, help="the example folder to write"
    )
    example.add_argument("--description", required=True, help="one line: what it shows")
    example.add_argument("--commit", default="", help="the commit the run was made with")
    example.add_argument("--command", default="", help="the command that made the run")
    example.set_defaults(handler=_save_example)


def add_backend_arguments(parser) -> None:
    """--backend local|ray|warp and their options (also used by `compare`)."""
    add_setting_argument(parser, SessionSettings, "backend")
    parser.add_argument(
        "--device",
        help="with --backend warp: the warp device, e.g. cuda:0 or cpu (default: the first "
        "GPU, else the CPU)",
    )
    parser.add_argument(
        "--address",
        help="with --backend ray: left out, what ray.init() does ($RAY_ADDRESS, else the "
        "cluster last started on this machine, else a new Ray on this machine for this command); "
        "auto (an existing cluster only), host:port (the head, from a cluster node), "
        "ray://host:10001 (Ray Client) or local (always a new private Ray on this machine)",
    )
    parser.add_argument(
        "--chunk-size", type=int, help="with --backend ray: networks per actor call "
        "(default: one chunk per actor)"
    )
    parser.add_argument(
        "--actors", type=int, help="with --backend ray: evaluation actors (default: one per CPU)"
    )
    parser.add_argument(
        "--ray-timeout",
        type=float,
        help="with --backend ray: seconds without any live actor before the cluster counts "
        "as lost (default 30; below 60, when Ray itself ends the process)",
    )


def backend_from_arguments(arguments):
    """None (the local backend), a connected ray_backend.RayBackend or a
    warp_backend.WarpBackend whose device exists."""
    ray_options = {
        "--address": arguments.address,
        "--chunk-size": arguments.chunk_size,
        "--actors": arguments.actors,
        "--ray-timeout": arguments.ray_timeout,
    }
    if arguments.backend != "ray":
        given = [name for name, value in ray_options.items() if value is not None]
        if given:
            raise UserError(f"{', '.join(given)} only apply to --backend ray")
    if arguments.backend != "warp" and arguments.device is not None:
        raise UserError("--device only applies to --backend warp")
    if arguments.backend == "local":
        return None
    if arguments.backend == "warp":
        return _warp_backend(arguments.device)
    # imported here: `import ray` takes a second, and only this backend needs it
    from ..sim.ray_backend import RayBackend, RayBackendError, connect

    try:
        backend = RayBackend(
            address=arguments.address,
            chunk_size=arguments.chunk_size,
            actors=arguments.actors,
            **({} if arguments.ray_timeout is None else
               {"actor_start_timeout_s": arguments.ray_timeout}),
        )
        connect(backend.address)
    except (RayBackendError, ValueError) as error:
        raise UserError(str(error)) from None
    return backend


def _warp_backend(device):
    # imported here: only this backend needs warp, an optional install
    from ..sim.warp_backend import WarpBackend, WarpUnavailable, import_warp

    try:
        warp, _, _ = import_warp()
        warp.get_device(device)
    except WarpUnavailable as error:
        raise UserError(str(error)) from None
    except (RuntimeError, ValueError) as error:  # warp's word for an unknown device
        raise UserError(
            f"--device {device}: {error}; name one of "
            f"{', '.join(d.alias for d in warp.get_devices())}"
        ) from None
    return WarpBackend(device=device)


def asymmetric_help() -> str:
    """--asymmetric's help: the symmetric setting's, which it turns off."""
    info = setting_of(FrogSpec, "symmetric")
    return f"turn off: {info.help} (left out: the model's, on by default)"


# The options that set a run's RunSettings field, by field (their records'),
# but the two flags (--asymmetric, --lesion-test), which _given_settings reads.
SETTING_OPTIONS = {name: info.option for name, info in settings_of(RunSettings).items()
                   if not isinstance(default_of(RunSettings, name), bool)}


def _given_settings(arguments) -> dict:
    """The RunSettings fields the command line sets (the options given)."""
    given = {
        name: getattr(arguments, option.removeprefix("--").replace("-", "_"))
        for name, option in SETTING_OPTIONS.items()
    }
    given = {name: value for name, value in given.items() if value is not None}
    if arguments.asymmetric:
        given["symmetric"] = False
    if arguments.lesion_test:
        given["lesion_test"] = True
    return given


def _settings_error(error: ValueError, options: dict = SETTING_OPTIONS) -> UserError:
    """A RunSettings/EspSettings (or SessionSettings) refusal, naming the
    option to change (`options`: the option of each field)."""
    text = str(error)
    for name, option in options.items():
        if f".{name} " in text:
            return UserError(f"{option}: {text}; give another {option}")
    return UserError(text)


def check_session_options(arguments) -> SessionSettings:
    """The SessionSettings of --threads and --backend; UserError naming the
    option its record refuses."""
    try:
        return SessionSettings(threads=arguments.threads, backend=arguments.backend)
    except ValueError as error:
        raise _settings_error(error, {name: info.option for name, info in
                                      settings_of(SessionSettings).items()}) from None


def _open_run(arguments) -> EvolutionRun:
    check_session_options(arguments)
    given = _given_settings(arguments)
    if arguments.resume is not None:
        if arguments.out is not None or arguments.preset or arguments.spec:
            raise UserError("--resume RUN continues a run: leave out --out, --preset and --spec")
        saved, _ = read_run_folder(arguments.resume)
        flags = {"symmetric": "--asymmetric (the run is symmetric)",
                 "lesion_test": "--lesion-test (the run has none)"}
        contradicting = [
            flags[name] if name in flags else
            f"{SETTING_OPTIONS[name]} {value} (the run has {getattr(saved, name)!r})"
            for name, value in given.items()
            if name != "generations" and getattr(saved, name) != value
        ]
        if contradicting:
            raise UserError(
                f"{arguments.resume}: --resume continues the run with its own settings; "
                f"leave out {', '.join(contradicting)} (only --generations, --threads and the "
                "backend may change), or start a new run with --out"
            )
        if "generations" in given:
            _check_settings(replace, saved, generations=given["generations"])
            done = len(read_history(arguments.resume))
            if given["generations"] < done:
                raise UserError(
                    f"{arguments.resume}: --generations {given['generations']}: the run has "
                    f"evaluated {done} generations already; give {done} or more"
                )
        return EvolutionRun.resume(
            arguments.resume,
            generations=arguments.generations,
            nthread=arguments.threads,
            backend=backend_from_arguments(arguments),
        )
    if arguments.out is None:
        raise UserError("give --out FOLDER for a new run (or --resume FOLDER)")
    refuse_esp_options(given.get("algorithm", RunSettings.algorithm), given)
    check_new_run_folder(arguments.out)  # before any work (create checks again)
    spec = spec_from_arguments(arguments)
    settings = _check_settings(
        RunSettings, **{"mode": spec.control_mode, "symmetric": spec.symmetric, **given}
    )
    from ..sim.physics_checks import check_model

    for warning in check_model(spec):  # an error (a moment arm that flips) stops here
        print(f"  - {warning}", file=sys.stderr)
    return EvolutionRun.create(
        arguments.out, spec, settings, nthread=arguments.threads,
        backend=backend_from_arguments(arguments),
    )


def refuse_esp_options(algorithm: str, given: dict) -> None:
    """UserError when ESP's options are given for another algorithm, which
    would ignore them (its own defaults apply: docs/algorithms.md)."""
    if algorithm == "esp":
        return
    named = [SETTING_OPTIONS[name] for name in ESP_FIELDS if given.get(name) is not None]
    if named:
        raise UserError(
            f"{', '.join(named)}: ESP's options, which --algorithm {algorithm} does not use "
            "(it has its own population and no trials); leave them out"
        )


def _check_settings(make, *arguments, **fields) -> RunSettings:
    try:
        return make(*arguments, **fields)
    except ValueError as error:
        raise _settings_error(error) from None


class _Progress:
    """A tqdm bar when tqdm is installed, one line per generation otherwise."""

    def __init__(self, run: EvolutionRun):
        status = run.poll()
        self.bar = progress_bar(total=status.generations, initial=status.generation, unit="gen")

    def update(self, event) -> None:
        text = (
            f"best {event.best_fitness:.2f} mean {event.mean_fitness:.2f} "
            f"{event.evaluations_per_s:.0f} evals/s"
            + (" burst" if event.burst_mutation else "")
            + (f" diverged {event.n_diverged}" if event.n_diverged else "")
        )
        if self.bar is None:
            eta = f", ETA {event.eta_s:.0f} s" if math.isfinite(event.eta_s) else ""
            print(f"generation {event.generation}/{event.generations}: {text}{eta}", flush=True)
        else:
            self.bar.set_postfix_str(text, refresh=False)
            self.bar.update(1)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _evolve(arguments) -> int:
    try:
        run = _open_run(arguments)
    except RunFolderError as error:
        raise UserError(str(error)) from None
    settings = run.settings
    print(
        f"run {run.folder}: {settings.mode} mode, "
        f"{'symmetric' if settings.symmetric else 'asymmetric'} I/O, network "
        f"{run.shape.n_inputs}-{run.shape.n_hidden}-{run.shape.n_outputs}, "
        f"{ALGORITHM_NAMES[settings.algorithm]} with "
        f"{run.optimizer.settings.networks_per_generation} networks per generation, "
        f"{run.evaluator.description}, generation {run.optimizer.generation}/{settings.generations}"
    )
    started = time.perf_counter()
    run.start()
    progress = _Progress(run)
    final = None
    try:
        while final is None:
            try:
                event = run.events.get(timeout=0.5)
            except queue.Empty:
                continue
            if event.kind == "generation":
                progress.update(event)
            else:
                final = event
    except KeyboardInterrupt:
        run.cancel()
        run.join()
        progress.close()
        print(f"cancelled; continue with: python -m frog_addon evolve --resume {run.folder}")
        return 130
    run.join()
    progress.close()
    if final.kind == "failed":
        failure = run.failure
        message = None if failure is None else user_error_message(failure)
        print(
            f"error: {message or 'the run failed: ' + final.message}\nThe run folder keeps "
            f"the last complete generation ({run.saved_generation}); continue it with "
            f"`python -m frog_addon evolve "
            f"--resume {run.folder}` (add --backend ray --address ... for a cluster)",
            file=sys.stderr,
        )
        if getattr(run.evaluator, "cluster_lost", False):
            # Ray's exit handler would wait 60 s for the lost head, then end
            # the process itself; the checkpoint is already on disk.
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(1)
        return 1 if message is None else EXIT_USER_ERROR
    diverged = sum(entry["n_diverged"] for entry in run.history)
    best = (f"best fitness {final.best_fitness:.3f} (summed head-to-light distance, m; lower is "
            "better)" if math.isfinite(final.best_fitness)
            else "no best fitness (every simulation diverged)")
    print(
        f"{final.kind}: {final.generation}/{final.generations} generations, "
        f"{final.evaluations} evaluations in {time.perf_counter() - started:.1f} s this session; "
        f"{best}; {diverged} diverged simulations"
    )
    unstable = run.unstable_message()
    if unstable is not None:
        print(f"error: {unstable}; {run.folder} holds no trajectory", file=sys.stderr)
        return EXIT_UNSTABLE
    if final.kind == "finished" and not arguments.no_replay:
        _write_replay(run)
    return 0


def _write_replay(run: EvolutionRun) -> None:
    trajectory, json_path = run.replay_best()
    head = trajectory.head_position_m
    print(
        f"replayed the best network: {json_path} ({trajectory.n_frames} frames), fitness "
        f"{trajectory.fitness:.3f}; head moved {head[-1, 0] - head[0, 0]:+.3f} m forward (x), "
        f"highest {head[:, 2].max():.3f} m"
    )
    from ..sim.metrics import implausible_speed_message

    too_fast = implausible_speed_message(trajectory, run.spec)
    if too_fast is not None:
        print(f"warning: {too_fast}", file=sys.stderr)
    if not getattr(run.evaluator, "replays_exactly_on_cpu", True):
        print(
            f"note: the replay is MuJoCo's on the CPU (float64); {run.evaluator.description} "
            f"evaluated this network at {run.best_fitness:.3f} (docs/engine.md, the GPU backend)"
        )


def _replay(arguments) -> int:
    from ..evolve.example_runs import is_example

    if is_example(arguments.run):
        return _replay_example(arguments)
    if arguments.out is not None:
        raise UserError(
            f"{arguments.run} is a run folder: its replay goes into it; leave out --out"
        )
    try:
        run = EvolutionRun.resume(arguments.run, nthread=1)
    except RunFolderError as error:
        raise UserError(str(error)) from None
    if run.optimizer.generation == 0:
        raise UserError(f"{arguments.run}: no generation evaluated yet; nothing to replay")
    unstable = run.unstable_message()
    if unstable is not None:
        raise UserError(f"{arguments.run}: nothing worth replaying: {unstable}")
    with files.FolderLock(run.folder, "run"):  # not while another process works on it
        _write_replay(run)
    return 0


def _replay_example(arguments) -> int:
    from ..evolve.example_runs import ExampleError, load_example
    from ..sim.metrics import episode_metrics
    from ..sim.trajectory import save_trajectory

    if arguments.out is None:
        raise UserError(f"{arguments.run} is an example run: give --out FOLDER for its replay")
    _check_replay_folder(arguments.out)
    try:
        example = load_example(arguments.run)
        trajectory = example.replay()
    except ExampleError as error:
        raise UserError(str(error)) from None
    json_path, _ = save_trajectory(trajectory, arguments.out)
    metrics = episode_metrics(trajectory)
    print(
        f"{example.name}: {example.description}\n"
        f"replayed into {json_path} ({trajectory.n_frames} frames): fitness "
        f"{trajectory.fitness:.3f}, the recorded one bit for bit; {metrics.jumps} jumps, head "
        f"{metrics.forward_distance_m:+.3f} m forward"
    )
    return 0


def _holds_only_a_trajectory(folder: Path) -> bool:
    """A folder an example's replay went into before: its trajectory, and no
    run, example or report whose own trajectory (or files) a replay would replace."""
    from ..sim.trajectory import TrajectoryFormatError, read_trajectory_meta

    if any((folder / name).exists() for name in OWNERS_OF_A_TRAJECTORY):
        return False
    try:
        read_trajectory_meta(folder)
    except TrajectoryFormatError:
        return False
    return True


# Files that make a folder a run's, an example's or a report's.
OWNERS_OF_A_TRAJECTORY = ("run.json", "example.json", "compare.json")


def _check_replay_folder(out: Path) -> None:
    folder = out.parent if out.suffix in (".json", ".npz") and not out.is_dir() else out
    owner = next((name for name in OWNERS_OF_A_TRAJECTORY if (folder / name).exists()), None)
    if owner is not None:
        raise UserError(
            f"{folder}: holds {owner} (a run, an example or a report), whose files an example's "
            "replay must not replace; give a new or empty folder as --out"
        )
    if folder is not out:
        return
    # its FileFormatError is the user's: main prints it
    files.check_output_folder(out, _holds_only_a_trajectory, "the replay",
                              "a replayed trajectory's")


def _save_example(arguments) -> int:
    from ..evolve.example_runs import ExampleError, save_example

    source = {"commit": arguments.commit, "command": arguments.command}
    try:
        folder = save_example(arguments.run, arguments.out, arguments.description, source)
    except (ExampleError, RunFolderError) as error:
        raise UserError(str(error)) from None
    size = sum(path.stat().st_size for path in folder.iterdir())
    print(f"wrote the example run {folder} ({size / 1000:.1f} kB)")
    return 0
