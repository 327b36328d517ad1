"""The Fig.-3-style head paths (side view, one panel per control mode) of any
finished run folders, e.g. the ablations' (lab/ablations.py):

    .venv-bpy45/bin/python -m lab.head_paths_figure --out docs/results/x.png \\
        reports/knee-lever/muscle-knee-lever-seed* reports/knee-lever/skeleton-*-seed*

Each folder's mode and seed come from its run.json, its path from its replayed
trajectory.json (frog_addon.experiment.compare.finished_run); the figure is the
comparison's (frog_addon/experiment/plots.py).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from frog_addon.experiment.compare import finished_run
from frog_addon.experiment.plots import plot_head_trajectories
from frog_addon.experiment.settings import CompareError


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path, help="finished run folders")
    parser.add_argument("--out", type=Path, required=True, help="the PNG to write")
    arguments = parser.parse_args(argv)
    trajectories, rows = {}, []
    for folder in arguments.runs:
        try:
            row, trajectory = finished_run(folder)
        except CompareError as error:
            parser.error(str(error))
        if (row.mode, row.seed) in trajectories:
            parser.error(f"{folder}: a second {row.mode} run with seed {row.seed}")
        trajectories[(row.mode, row.seed)] = trajectory
        rows.append(row)
    plot_head_trajectories(trajectories, rows, arguments.out)
    print(f"wrote {arguments.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
