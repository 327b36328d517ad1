"""The command line: `python -m frog_addon <command> ...`.

    python -m frog_addon export --preset paper --mode muscle -o frog.xml
    python -m frog_addon export --spec frog.json --mode skeleton -o frog.xml
    python -m frog_addon spec --preset paper -o frog.json     # a model to edit
    python -m frog_addon validate frog.json
    python -m frog_addon moment-arms --preset paper --plot arms.png --csv arms.csv
    python -m frog_addon import-mjcf hopper.xml -o hopper.json   # a MuJoCo model to edit

Every failure the user can do something about (a mistake in a model or an
option, a damaged run folder, a full disk, a missing permission) prints one
``error: <what>, <where>; <what to do>`` message and exits with status 2,
leaving the user's files as they were; a traceback means a bug. Warnings of a
model are printed and do not stop it. Other modules add their commands
through `COMMAND_MODULES`.
"""

from __future__ import annotations

import argparse
import errno
import importlib
import sys
from pathlib import Path

from ..model.files import FileFormatError
from ..model.messages import problem_lines, shortened
from ..model.schema import (
    choice_ids,
    choices_help,
    default_of,
    option_help,
    setting_of,
    with_unit,
)
from ..model.spec import FrogSpec, SpecFormatError, load_spec, save_spec
from ..model.validation import ModelError, errors

# Modules that add subcommands: each has add_subcommands(subparsers).
COMMAND_MODULES: tuple[str, ...] = (".evolve", ".compare", ".analysis", ".mjcf_import")

EXIT_USER_ERROR = 2
# An error message longer than this is cut in the middle (a value quoted from a
# huge file must not flood the terminal).
MAX_MESSAGE_CHARACTERS = 4000


class UserError(Exception):
    """A mistake the person running the command can fix; printed, no traceback."""


def path_argument(text: str) -> Path:
    """An option's path; an empty one (which would mean the current folder) is refused."""
    if not text.strip():
        raise argparse.ArgumentTypeError("an empty path; give a file or folder name")
    return Path(text)


def preset_spec(name: str, mode: str | None = None):
    from ..sim.variants import preset

    try:
        return preset(name, control_mode=mode or "muscle")
    except ValueError as error:
        raise UserError(str(error)) from None


def spec_from_arguments(arguments):
    """The model named by --preset or --spec (exactly one)."""
    if bool(arguments.preset) == bool(arguments.spec):
        raise UserError("give exactly one of --preset NAME or --spec FILE.json")
    if arguments.preset:
        return preset_spec(arguments.preset, getattr(arguments, "mode", None))
    spec = load_spec(arguments.spec)
    return spec


def add_setting_argument(parser, cls, name: str, unset: bool = False, note: str = "", **extra):
    """The option of `cls`'s setting `name` (its record's `option`): its help
    the record's with the live default (and `note`), its choices the record's,
    its default the field's, or None with `unset` (left out: the model's own,
    a resumed run's, or refused for another algorithm)."""
    info, default = setting_of(cls, name), default_of(cls, name)
    if info.choices:
        options = {"choices": choice_ids(cls, name), "help": choices_help(cls, name)}
    elif isinstance(default, bool):
        options = {"action": "store_true", "help": option_help(cls, name)}
    elif isinstance(default, str):
        options = {"help": option_help(cls, name)}
    else:  # an integer, None where unset
        options = {"type": int, "help": option_help(cls, name) if default is not None
                   else with_unit(info)}
    if not unset and not isinstance(default, bool):
        options["default"] = default
    if note:
        options["help"] += f"; {note}"
    parser.add_argument(info.option, **{**options, **extra})


def add_model_arguments(parser: argparse.ArgumentParser, mode: bool = False,
                        mode_note: str = "the model's when left out") -> None:
    """--preset or --spec, the model; with `mode`, --mode, its control mode."""
    from ..sim.variants import PRESETS

    parser.add_argument(
        "--preset", choices=list(PRESETS),
        help="a built-in model: paper (the shipped frog) or paper-v1 (the first model; "
        "docs/model.md)",
    )
    parser.add_argument("--spec", type=path_argument, help="a model saved as JSON")
    if mode:
        add_setting_argument(parser, FrogSpec, "control_mode", unset=True, note=mode_note)


# A model with this many muscles takes seconds to check and export (about a
# second per thousand muscles on 2 cores, lab/bench_scaling_muscles.py): a
# progress bar on stderr says so.
LONG_CHECK_MUSCLES = 1000


def progress_bar(**options):
    """A tqdm bar made with tqdm's `options`, or None where tqdm (an optional
    library) is not installed: the one place the command line imports it."""
    try:
        from tqdm import tqdm
    except ImportError:
        return None
    return tqdm(**options)


class _CheckProgress:
    """The moment-arm checks' progress (one step a joint or joint pair) as a
    tqdm bar, or a line a step where tqdm is missing; nothing for a small model."""

    def __init__(self, spec, what: str):
        self.bar = self.what = None
        if len(spec.muscles) < LONG_CHECK_MUSCLES:
            return
        self.what = f"{what} ({len(spec.muscles)} muscles)"
        self.bar = progress_bar(desc=self.what, unit="sweep", file=sys.stderr)

    def __call__(self, done: int, total: int) -> None:
        if self.bar is not None:
            self.bar.total = total
            self.bar.update(done - self.bar.n)
        elif self.what is not None:
            print(f"{self.what}: {done}/{total} sweeps", file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _export(arguments) -> int:
    from ..sim.mjcf import build_model, write_mjcf
    from ..sim.physics_checks import check_model

    spec = spec_from_arguments(arguments)
    progress = _CheckProgress(spec, "checking")
    try:
        warnings = check_model(spec, progress)
    finally:
        progress.close()
    for warning in warnings:
        print(f"  - {warning}", file=sys.stderr)
    if len(spec.muscles) >= LONG_CHECK_MUSCLES:
        print(f"writing and compiling the MJCF of {len(spec.muscles)} muscles",
              file=sys.stderr, flush=True)
    compiled = build_model(spec, arguments.mode)
    path = write_mjcf(compiled, arguments.output)
    model = compiled.model
    print(
        f"wrote {path} ({compiled.layout.mode} mode): {len(spec.bodies)} bodies,"
        f" {len(spec.joints)} hinges, {model.nu} actuators, {model.ntendon} tendons,"
        f" {model.nsensor} sensors, mass {model.body_subtreemass[1]:.3f} kg,"
        f" timestep {model.opt.timestep * 1000:.3f} ms"
    )
    print(f"view it: python -m mujoco.viewer --mjcf={path}")
    return 0


def _spec(arguments) -> int:
    spec = spec_from_arguments(arguments)
    save_spec(spec, arguments.output)
    print(f"wrote {arguments.output}")
    return 0


def _validate(arguments) -> int:
    from ..sim.physics_checks import validate_model

    spec = load_spec(arguments.file)
    progress = _CheckProgress(spec, "validating")
    try:
        problems = validate_model(spec, progress)
    finally:
        progress.close()
    if problems:
        print(f"{arguments.file}: {len(problems)} problem(s):", file=sys.stderr)
        print(problem_lines(problems), file=sys.stderr)
    if errors(problems):
        return EXIT_USER_ERROR
    warned = f", {len(problems)} warning(s)" if problems else ""
    print(
        f"{arguments.file}: valid ({len(spec.bodies)} bodies, {len(spec.joints)} hinges,"
        f" {len(spec.muscles)} muscles{warned})"
    )
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m frog_addon",
        description="Model, export and evolve an artificial frog on MuJoCo.",
    )
    commands = parser.add_subparsers(dest="command", required=True)

    export = commands.add_parser("export", help="write a model as MuJoCo MJCF")
    add_model_arguments(export, mode=True)
    export.add_argument(
        "-o", "--output", type=path_argument, required=True, help="the .xml to write"
    )
    export.set_defaults(handler=_export)

    spec = commands.add_parser("spec", help="write a model as JSON, to edit or import")
    add_model_arguments(spec)
    spec.add_argument(
        "-o", "--output", type=path_argument, required=True, help="the .json to write"
    )
    spec.set_defaults(handler=_spec)

    check = commands.add_parser("validate", help="list every problem of a model file")
    check.add_argument("file", type=path_argument, help="a model saved as JSON")
    check.set_defaults(handler=_validate)

    for module_name in COMMAND_MODULES:
        importlib.import_module(module_name, __package__).add_subcommands(commands)
    return parser


# What to do about a failure of the file system, by errno.
_OS_ADVICE = {
    errno.ENOSPC: "free some disk space and run the command again (a run goes on with "
    "evolve --resume)",
    errno.EDQUOT: "free some of your disk quota and run the command again",
    errno.EACCES: "check the permissions there, or choose another path",
    errno.EPERM: "check the permissions there, or choose another path",
    errno.EROFS: "the disk is read-only; choose another path",
    errno.ENOENT: "check the path",
    errno.ENOTDIR: "a part of the path is a file, not a folder; check the path",
    errno.EISDIR: "it is a folder; give a file's path",
}


def os_error_message(error: OSError) -> str:
    """One line for a failed file operation: what failed, where, what to do."""
    if error.errno is None:  # raised by this package with its own message
        return str(error)
    where = f"{error.filename}" if error.filename is not None else "a file"
    advice = _OS_ADVICE.get(error.errno, "check the path and run the command again")
    return f"{error.strerror or error}, {where}; {advice}"


def interrupted_while_starting(error: BaseException) -> bool:
    """Whether `error` is a Ctrl-C that came while a module was imported: a
    compiled module then reports "ImportError: initialization failed" caused
    by the KeyboardInterrupt."""
    seen = set()
    while error is not None and id(error) not in seen:
        if isinstance(error, KeyboardInterrupt):
            return True
        seen.add(id(error))
        error = error.__cause__ or error.__context__
    return False


INTERRUPTED_WHILE_STARTING = (
    "interrupted (Ctrl-C) before the command got to work (files are written whole or not at "
    "all); run it again"
)


def user_error_message(error: BaseException) -> str | None:
    """The one line for a failure of the user's input (a mistake in a model, an
    option or a file, a full disk, settings too big for the machine), or None
    for a bug, which keeps its traceback. The one place the command line maps
    exceptions to messages."""
    from ..evolve.resources import ResourceError

    if isinstance(error, UserError | SpecFormatError | ModelError | FileFormatError
                  | ResourceError):
        return str(error)
    if isinstance(error, OSError):
        return os_error_message(error)
    if isinstance(error, MemoryError):
        return ("out of memory: what was asked for (--hidden, --subpop-size, --trials, "
                "--seeds, --episode-steps, the model's size) needs more than this machine has; "
                "ask for less")
    if isinstance(error, OverflowError):
        return f"a number too large to use ({error}); give smaller values"
    if isinstance(error, ImportError) and interrupted_while_starting(error):
        return INTERRUPTED_WHILE_STARTING
    return None


def main(argv: list[str] | None = None) -> int:
    try:
        arguments = build_parser().parse_args(argv)
        return arguments.handler(arguments)
    except KeyboardInterrupt:
        # the commands that work long (evolve, compare) catch Ctrl-C
        # themselves and say how to go on; one that reaches here was starting
        print(f"error: {INTERRUPTED_WHILE_STARTING}", file=sys.stderr)
        return EXIT_USER_ERROR
    except Exception as error:
        message = user_error_message(error)
        if message is None:
            raise
        print(f"error: {shortened(message, MAX_MESSAGE_CHARACTERS)}", file=sys.stderr)
        return EXIT_USER_ERROR
