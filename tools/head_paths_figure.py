"""The Fig.-3-style head paths (side view, one panel per control mode) of any
finished run folders, e.g. the ablations' (tools/ablations.py):

    .venv-bpy45/bin/python tools/head_paths_figure.py --out docs/results/x.png \\
        reports/knee-lever/muscle-knee-lever-seed* reports/knee-lever/skeleton-*-seed*

Each folder's mode and seed come from its run.json, its path from its replayed
trajectory.json; the figure is compare's (frog_addon.compare).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from frog_addon.compare import RunRow, plot_head_trajectories  # noqa: E402
from frog_addon.metrics import episode_metrics  # noqa: E402
from frog_addon.trajectory import load_trajectory  # noqa: E402


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path, help="finished run folders")
    parser.add_argument("--out", type=Path, required=True, help="the PNG to write")
    arguments = parser.parse_args(argv)
    trajectories, rows = {}, []
    for folder in arguments.runs:
        trajectory_path = folder / "trajectory.json"
        if not trajectory_path.exists():
            parser.error(f"{folder}: no trajectory.json (is the run finished and replayed?)")
        settings = json.loads((folder / "run.json").read_text())["settings"]
        mode, seed = settings["mode"], settings["seed"]
        if (mode, seed) in trajectories:
            parser.error(f"{folder}: a second {mode} run with seed {seed}")
        trajectory = load_trajectory(trajectory_path)
        metrics = episode_metrics(trajectory)
        trajectories[(mode, seed)] = trajectory
        rows.append(RunRow(mode, seed, settings["generations"], 0, metrics.cumulative_distance_m,
                           metrics.forward_distance_m, metrics.jumps, metrics.max_head_height_m,
                           metrics.airborne_time_s, 0.0))
    plot_head_trajectories(trajectories, rows, arguments.out)
    print(f"wrote {arguments.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
