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
per joint: the moment arms in mm, coloured as the Blender panel colours them
(`model.colours`: extensors red, flexors blue, a flip yellow, angle by angle),
each muscle with its own marker so that equal curves stay visible; the
joint's most torque each way in N m on the right axis (dashed, in the
legend), both axes with their zero at the same height; the initial angle
marked; a joint no muscle crosses says so. Every
moment-arm problem is printed; exit status 2 if one is an error.
"""

from __future__ import annotations

import csv
import io
import math
import sys
from pathlib import Path

import numpy as np

from ..model.files import make_parent_folder, write_text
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
# One per muscle of a joint, so that identical curves stay told apart.
MARKERS = ("o", "s", "^", "v", "D", "x", "P", "*")
# The figure formats written (matplotlib's Agg and vector backends).
PLOT_SUFFIXES = (".png", ".pdf", ".svg")


def add_subcommands(commands) -> None:
    parser = commands.add_parser(
        "moment-arms",
        help="moment arms, lengths and joint strength over each joint's range",
        description="Sweep every hinge (or --joint) over its range in MuJoCo and write each"
        " crossing muscle's moment arm, length, maximum isometric pull and torque.",
    )
    add_model_arguments(parser, mode=True,
                        mode_note="the model's when left out; skeleton adds servo caps")
    parser.add_argument("--joint", action="append", help="only this joint (repeatable)")
    parser.add_argument("--plot", type=path_argument, help="the figure to write (.png)")
    parser.add_argument("--csv", type=path_argument, help="the table to write (.csv)")
    parser.set_defaults(handler=_moment_arms)


def _moment_arms(arguments) -> int:
    from ..sim.analysis import analyse
    from ..sim.physics_checks import physics_problems

    if not (arguments.plot or arguments.csv):
        raise UserError("give --plot FILE.png and/or --csv FILE.csv to write")
    if arguments.plot and arguments.plot.suffix.lower() not in PLOT_SUFFIXES:
        raise UserError(
            f"--plot {arguments.plot}: a figure is written as {', '.join(PLOT_SUFFIXES)}; give "
            "a path ending in one of them"
        )
    spec = spec_from_arguments(arguments)
    if not spec.joints:
        raise UserError(f"{arguments.spec or arguments.preset}: the model has no hinge, so no "
                        "moment arm to sweep; add a joint")
    if arguments.spec and arguments.mode:
        spec.control_mode = arguments.mode
    known = {j.name for j in spec.joints}
    unknown = [name for name in arguments.joint or () if name not in known]
    if unknown:
        raise UserError(
            f"no joint named {', '.join(unknown)}; the model's joints: {', '.join(sorted(known))}"
        )
    # each joint once, in the order asked
    analysis = analyse(spec, list(dict.fromkeys(arguments.joint)) if arguments.joint else None)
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
    """One panel per joint (`figure`), written to `path`."""
    from ..experiment.plots import import_pyplot, save_figure
    from ..experiment.settings import CompareError

    try:
        pyplot = import_pyplot()
    except CompareError as error:
        raise UserError(str(error)) from None
    save_figure(figure(analysis, pyplot), path, pyplot)


def figure(analysis, pyplot):
    """One panel per joint: moment arms (mm, left) and torque each way (N m,
    right, dashed) against the joint angle (degrees)."""
    from ..model.colours import EXTENSOR, FLEXOR, arm_colour
    from ..sim.analysis import MIN_MOMENT_ARM_M

    count = len(analysis.joints)
    columns = min(4, count)
    rows = math.ceil(count / columns)
    drawn, axes = pyplot.subplots(
        rows, columns, figsize=(4.2 * columns, 3.2 * rows), squeeze=False
    )
    for axis, curves in zip(axes.flat, analysis.joints, strict=False):
        degrees = np.degrees(curves.angles_rad)
        every = max(1, len(degrees) // 8)
        for row, muscle in enumerate(curves.muscles):
            arms = curves.moment_arms_m[row] * 1000
            marker = MARKERS[row % len(MARKERS)]
            # segment by segment in the colour of its sign, as the panel draws it
            for i in range(len(degrees) - 1):
                colour = arm_colour(0.5 * (arms[i] + arms[i + 1]) / 1000, curves.flexes_towards,
                                    MIN_MOMENT_ARM_M)
                axis.plot(degrees[i:i + 2], arms[i:i + 2], color=colour, lw=1.4)
            # markers, staggered per muscle, in the colour of the muscle's action
            offset = (row * every) // max(1, len(curves.muscles))
            colour = arm_colour(float(np.interp(curves.initial_angle_rad, curves.angles_rad,
                                                curves.moment_arms_m[row])),
                                curves.flexes_towards, MIN_MOMENT_ARM_M)
            axis.plot(degrees[offset::every], arms[offset::every], ls="none", marker=marker,
                      ms=4, mfc="none", color=colour,
                      label=f"{muscle} ({curves.action(muscle)})")
        axis.axhline(0.0, color="0.6", lw=0.8)
        axis.axvline(math.degrees(curves.initial_angle_rad), color="0.3", lw=0.8, ls=":")
        axis.set_title(curves.joint, fontsize=10)
        axis.set_xlabel("angle (deg)", fontsize=8)
        axis.set_ylabel("moment arm (mm)", fontsize=8)
        axis.tick_params(labelsize=7)
        torque = axis.twinx()
        torque.plot(degrees, curves.extending_torque_nm, color=EXTENSOR, ls="--", lw=1.0,
                    label="most extending torque (N m)")
        torque.plot(degrees, curves.flexing_torque_nm, color=FLEXOR, ls="--", lw=1.0,
                    label="most flexing torque (N m)")
        torque.set_ylabel("most torque each way (N m, dashed)", fontsize=7)
        torque.tick_params(labelsize=7)
        if not curves.muscles:
            axis.text(0.5, 0.5, "no muscle crosses this joint", transform=axis.transAxes,
                      ha="center", va="center", fontsize=8, color="0.3")
        same_zero(axis, torque)
        handles, labels = axis.get_legend_handles_labels()
        more, more_labels = torque.get_legend_handles_labels()
        axis.legend(handles + more, labels + more_labels, fontsize=6, loc="best")
    for axis in list(axes.flat)[count:]:
        axis.set_visible(False)
    drawn.suptitle(
        f"{analysis.spec_name} ({analysis.mode} mode): moment arm r = -dl/dtheta"
        " (> 0 turns the joint to larger angles); dotted: initial angle",
        fontsize=10,
    )
    drawn.tight_layout()
    return drawn


def same_zero(left, right) -> None:
    """Set both y axes' limits so that their zeros are at the same height
    (each range widened, never cut)."""
    limits = []
    for axis in (left, right):
        low, high = axis.get_ylim()
        limits.append((min(low, 0.0), max(high, 0.0)))
    below = max(-low / (high - low) if high > low else 0.0 for low, high in limits)
    below = min(below, 0.95)  # an all-negative axis keeps a sliver above zero
    for axis, (low, high) in zip((left, right), limits, strict=True):
        if high <= low:
            high = 1.0
        # the zero `below` of the way up: widen whichever side is short
        if -low / (high - low) < below:
            low = -below * high / (1.0 - below)
        else:
            high = -low * (1.0 - below) / below if below > 0 else high
        axis.set_ylim(low, high)
