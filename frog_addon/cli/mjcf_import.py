"""`python -m frog_addon import-mjcf FILE -o spec.json [--strict]`: a MuJoCo
model as the add-on's model (sim/mjcf_import/), with what it could not hold
listed.

    python -m frog_addon import-mjcf hopper.xml -o hopper.json
    python -m frog_addon import-mjcf hopper.xml -o hopper.json --strict  # refuse to drop anything
"""

from __future__ import annotations

import sys
from pathlib import Path

from ..model.spec import save_spec


def add_subcommands(commands) -> None:
    parser = commands.add_parser(
        "import-mjcf", help="read a MuJoCo MJCF file into a model JSON to edit and export"
    )
    parser.add_argument("file", type=Path, help="the MJCF .xml to read")
    parser.add_argument("-o", "--output", type=Path, required=True, help="the .json to write")
    parser.add_argument(
        "--strict", action="store_true",
        help="refuse (exit 2) if the file has anything the add-on cannot hold",
    )
    parser.set_defaults(handler=_import_mjcf)


def _import_mjcf(arguments) -> int:
    from ..sim.mjcf_import import MJCFImportError, import_mjcf
    from .main import UserError

    try:
        spec, report = import_mjcf(arguments.file, strict=arguments.strict)
    except MJCFImportError as error:
        raise UserError(str(error)) from None
    save_spec(spec, arguments.output)
    print(report.message(), file=sys.stderr)
    print(
        f"wrote {arguments.output} ({spec.control_mode} mode): {len(spec.bodies)} bodies,"
        f" {len(spec.joints)} hinges, {len(spec.muscles)} muscles;"
        f" {len(report.unsupported)} element(s) not imported"
    )
    return 0
