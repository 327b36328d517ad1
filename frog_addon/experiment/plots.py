"""The comparison's figures (matplotlib, Agg, imported only when drawing): the
fitness curves of both modes and the best frogs' head paths, side view like the
paper's Fig. 3."""

from __future__ import annotations

import io
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..evolve.history import history_fitness
from ..model import files
from .settings import MODES, CompareError

if TYPE_CHECKING:
    from .report import RunRow

# Fixed colours so that every figure tells the modes apart the same way.
MODE_COLOURS = {"skeleton": "tab:blue", "muscle": "tab:red"}


def import_pyplot():
    """matplotlib.pyplot on the headless Agg backend; a CompareError naming
    the package to install where matplotlib is missing."""
    try:
        import matplotlib
    except ImportError:
        raise CompareError(
            "the report's figures need matplotlib: pip install matplotlib "
            "(into the Python that runs frog_addon)"
        ) from None
    matplotlib.use("Agg")  # headless; set before pyplot is imported
    import matplotlib.pyplot as pyplot

    return pyplot


def plot_fitness_curves(histories: dict, path: Path, algorithm: str) -> None:
    """Two panels: best-so-far and generation-mean fitness per generation; per
    mode the mean over seeds, the min-max range shaded; `algorithm`, the name
    of the one that evolved them ("ESP"), in the title."""
    pyplot = import_pyplot()
    figure, axes = pyplot.subplots(1, 2, figsize=(11, 4.2), sharey=False)
    for mode in MODES:
        runs = [history for (m, _), history in sorted(histories.items()) if m == mode]
        if not runs:
            continue
        length = min(len(history) for history in runs)
        for axis, key, title in (
            (axes[0], "best_fitness_so_far", "best network so far"),
            (axes[1], "mean_fitness", "mean of the generation's networks"),
        ):
            values = np.array([history_fitness(history[:length], key) for history in runs])
            values[~np.isfinite(values)] = np.nan  # a diverged generation mean
            generations = np.arange(1, length + 1)
            mean = np.nanmean(values, axis=0)
            axis.plot(
                generations, mean, color=MODE_COLOURS[mode], label=f"{mode} ({len(runs)} seeds)"
            )
            axis.fill_between(
                generations,
                np.nanmin(values, axis=0),
                np.nanmax(values, axis=0),
                color=MODE_COLOURS[mode],
                alpha=0.2,
                linewidth=0,
            )
            axis.set_title(title)
            axis.set_xlabel("generation")
            axis.set_ylabel("summed head-to-light distance (m)")
            axis.grid(alpha=0.3)
    axes[0].legend()
    title = (f"{algorithm} fitness (lower is better): mean over seeds (line), "
             "min-max over seeds (shaded)")
    figure.suptitle(title)
    figure.tight_layout()
    save_figure(figure, path, pyplot, title)


def plot_head_trajectories(trajectories: dict, rows: list[RunRow], path: Path) -> None:
    """Side view of the head (x forward, z up) like the paper's Fig. 3: one
    panel per mode, every seed thin, the mode's best run thick."""
    pyplot = import_pyplot()
    modes = [mode for mode in MODES if any(row.mode == mode for row in rows)]
    figure, axes = pyplot.subplots(
        len(modes), 1, figsize=(11, 2.6 * len(modes) + 0.6), squeeze=False
    )
    x_max = max(float(t.head_position_m[:, 0].max()) for t in trajectories.values())
    x_min = min(float(t.head_position_m[:, 0].min()) for t in trajectories.values())
    z_max = max(float(t.head_position_m[:, 2].max()) for t in trajectories.values())
    for axis, mode in zip(axes[:, 0], modes, strict=True):
        chosen = [row for row in rows if row.mode == mode]
        best = min(chosen, key=lambda row: row.cumulative_distance_m)
        for row in chosen:
            head = trajectories[(mode, row.seed)].head_position_m
            is_best = row is best
            axis.plot(
                head[:, 0],
                head[:, 2],
                color=MODE_COLOURS[mode],
                linewidth=2.0 if is_best else 0.7,
                alpha=1.0 if is_best else 0.45,
                label=(
                    f"best: seed {row.seed}, fitness {row.cumulative_distance_m:.1f}, "
                    f"{row.jumps} jump(s)"
                    if is_best
                    else None
                ),
            )
        axis.set_title(f"{mode} control: head path, side view")
        axis.set_xlim(x_min - 0.05, x_max + 0.05)
        axis.set_ylim(0.0, z_max * 1.1 + 0.01)
        axis.set_xlabel("x: forward towards the light (m)")
        axis.set_ylabel("z: height (m)")
        axis.grid(alpha=0.3)
        axis.legend(loc="upper left")
    figure.tight_layout()
    save_figure(figure, path, pyplot)


def save_figure(figure, path: Path, pyplot, title: str | None = None) -> None:
    """Write `figure` atomically (files.py), in the format its suffix names, and
    close it; `title` also goes into the file's metadata."""
    image = io.BytesIO()
    figure.savefig(image, format=Path(path).suffix.lstrip(".") or "png", dpi=110,
                   metadata={"Title": title} if title else None)
    pyplot.close(figure)
    files.make_parent_folder(path)
    files.write_bytes(path, image.getvalue())
