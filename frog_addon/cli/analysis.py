"""The `moment-arms` command: each joint's muscles over its range
(sim/analysis.py), as a CSV table and a figure, hooked into cli/main.py
through `COMMAND_MODULES`.

    python -m frog_addon moment-arms --preset paper --plot arms.png --csv arms.csv
    python -m frog_addon moment-arms --spec frog.json --joint knee.L --plot knee.png
    python -m frog_addon moment-arms --preset paper --mode skeleton --csv servos.csv

The CSV has one row per joint, angle and crossing muscle, in SI units: the
muscle's moment arm r = -dl/dtheta, length, maximum isometric pull and torque
r F, and the joint's most torque each way at that angle (the muscles', or in
skeleton mode the servo's cap). The figure (matplotlib, Agg) has one panel
per joint: the moment arms in mm (flexors red, extensors blue), the joint's
torque each way in N m on the right axis, the initial angle marked. Every
moment-arm problem is printed; exit status 2 if one is an error.
"""

from __future__ import annotations

import csv
import io
import math
import sys
from pathlib import Path

import numpy as np

from ..model.spec import CONTROL_MODES
from .main import (
    EXIT_USER_ERROR,
    UserError,
    add_model_arguments,
    path_argument,
    spec_from_arguments,
)

CSV_COLUMNS = (
    "joint", "angle_rad", "muscle", "action", "moment_arm_m", "length_m", "max_pull_n",
    "torque_nm", "joint_flexing_torque_nm", "joint_extending_torque_nm",
)
FLEXOR_COLOUR = "#d7301f"
EXTENSOR_COLOUR = "#2b62d9"


def add_subcommands(commands) -> None:
    parser = commands.add_parser(
        "moment-arms",
        help="moment arms, lengths and joint strength over each joint's range",
        description="Sweep every hinge (or --joint) over its range in MuJoCo and write each"
        " crossing muscle's moment arm, length, maximum isometric pull and torque.",
    )
    add_model_arguments(parser)
    parser.add_argument("--mode", choices=CONTROL_MODES,
                        help="control mode (default: the model's); skeleton adds servo caps")
    parser.add_argument("--joint", action="append", help="only this joint (repeatable)")
    parser.add_argument("--plot", type=path_argument, help="the figure to write (.png)")
    parser.add_argument("--csv", type=path_argument, help="the table to write (.csv)")
    parser.set_defaults(handler=_moment_arms)


def _moment_arms(arguments) -> int:
    from ..model.files import make_parent_folder, write_text
    from ..sim.analysis import analyse, physics_problems

    if not (arguments.plot or arguments.csv):
        raise UserError("give --plot FILE.png and/or --csv FILE.csv to write")
    spec = spec_from_arguments(arguments)
    if arguments.spec and arguments.mode:
        spec.control_mode = arguments.mode
    known = {j.name for j in spec.joints}
    unknown = [name for name in arguments.joint or () if name not in known]
    if unknown:
        raise UserError(
            f"no joint named {', '.join(unknown)}; the model's joints: {', '.join(sorted(known))}"
        )
    analysis = analyse(spec, arguments.joint)
    if arguments.csv:
        make_parent_folder(arguments.csv)
        write_text(arguments.csv, csv_text(analysis))
        print(f"wrote {arguments.csv}")
    if arguments.plot:
        plot(analysis, arguments.plot)
        print(f"wrote {arguments.plot}")
    problems = physics_problems(spec, analysis)
    for problem in problems:
        print(f"  - {problem}", file=sys.stderr)
    return EXIT_USER_ERROR if any(p.severity == "error" for p in problems) else 0


def csv_text(analysis) -> str:
    stream = io.StringIO()
    writer = csv.writer(stream, lineterminator="\n")
    writer.writerow(CSV_COLUMNS)
    for curves in analysis.joints:
        flexing, extending = curves.flexing_torque_nm, curves.extending_torque_nm
        for row, muscle in enumerate(curves.muscles):
            action = curves.action(muscle)
            for column, angle in enumerate(curves.angles_rad):
                writer.writerow(
                    [curves.joint, f"{angle:.9g}", muscle, action]
                    + [
                        f"{value:.9g}"
                        for value in (
                            curves.moment_arms_m[row, column],
                            curves.lengths_m[row, column],
                            curves.pulls_n[row, column],
                            curves.torques_nm[row, column],
                            flexing[column],
                            extending[column],
                        )
                    ]
                )
    return stream.getvalue()


def plot(analysis, path: Path) -> None:
    """One panel per joint: moment arms (mm, left) and torque each way (N m,
    right) against the joint angle (degrees)."""
    from ..experiment.plots import import_pyplot, save_figure
    from ..experiment.settings import CompareError

    try:
        pyplot = import_pyplot()
    except CompareError as error:
        raise UserError(str(error)) from None
    count = len(analysis.joints)
    columns = min(4, count)
    rows = math.ceil(count / columns)
    figure, axes = pyplot.subplots(
        rows, columns, figsize=(4.2 * columns, 3.2 * rows), squeeze=False
    )
    for axis, curves in zip(axes.flat, analysis.joints, strict=False):
        degrees = np.degrees(curves.angles_rad)
        for row, muscle in enumerate(curves.muscles):
            action = curves.action(muscle)
            colour = FLEXOR_COLOUR if action in ("flexor", "+") else EXTENSOR_COLOUR
            axis.plot(degrees, curves.moment_arms_m[row] * 1000, color=colour, lw=1.4,
                      label=f"{muscle} ({action})")
        axis.axhline(0.0, color="0.6", lw=0.8)
        axis.axvline(math.degrees(curves.initial_angle_rad), color="0.3", lw=0.8, ls=":")
        axis.set_title(curves.joint, fontsize=10)
        axis.set_xlabel("angle (deg)", fontsize=8)
        axis.set_ylabel("moment arm (mm)", fontsize=8)
        axis.tick_params(labelsize=7)
        torque = axis.twinx()
        torque.plot(degrees, curves.flexing_torque_nm, color=FLEXOR_COLOUR, ls="--", lw=1.0)
        torque.plot(degrees, curves.extending_torque_nm, color=EXTENSOR_COLOUR, ls="--", lw=1.0)
        torque.set_ylabel("most torque each way (N m, dashed)", fontsize=7)
        torque.tick_params(labelsize=7)
        if curves.muscles:
            axis.legend(fontsize=6, loc="best")
    for axis in list(axes.flat)[count:]:
        axis.set_visible(False)
    figure.suptitle(
        f"{analysis.spec_name} ({analysis.mode} mode): moment arm r = -dl/dtheta"
        " (> 0 turns the joint to larger angles); dotted: initial angle",
        fontsize=10,
    )
    figure.tight_layout()
    save_figure(figure, path, pyplot)
