"""The example runs the add-on ships (examples/runs/): the best muscle and the
best skeleton frog of docs/results.md's reproduction (seeds 1-10), each replaying
to the fitness recorded with it bit for bit, on today's preset, and matching
its row of docs/results/table.csv to the printed digit (issue 11); and the
jumping muscle frog of docs/results.md's physics test (evolved under the
8722dd5 physics), which jumps repeatedly on the shipped physics too."""

import csv
from dataclasses import replace
from pathlib import Path

import pytest

from frog_addon.evolve.example_runs import load_example, shipped_examples
from frog_addon.model.spec import spec_to_json
from frog_addon.sim.metrics import episode_metrics
from frog_addon.sim.mjcf import MUJOCO_JOINT_LIMITS, substeps
from frog_addon.sim.variants import preset

TABLE = Path(__file__).resolve().parents[2] / "docs" / "results" / "table.csv"
EXPECTED = {"paper-muscle": "muscle", "paper-skeleton": "skeleton"}


def shipped_preset_stepped(mode: str, steps: int | None, limits=None):
    """Today's preset with `steps` physics substeps and the joint limits
    `limits` written out, as an example's spec.json holds them
    (example_runs._write_example; None: the mode's default)."""
    spec = preset("paper", control_mode=mode)
    return replace(spec, environment=replace(spec.environment, substeps=steps,
                                             joint_limits=limits))


def table_rows():
    with TABLE.open(newline="", encoding="utf-8") as file:
        return list(csv.DictReader(file))


def test_the_shipped_examples_are_the_two_modes_best_and_the_jumping_gait():
    assert {folder.name for folder in shipped_examples()} == {*EXPECTED, "paper-muscle-gait"}


def test_the_jumping_gait_example_jumps_repeatedly_on_the_shipped_physics():
    folder = next(folder for folder in shipped_examples() if folder.name == "paper-muscle-gait")
    example = load_example(folder)
    assert example.source["evolved_under"] == "v1" and example.settings.mode == "muscle"
    # today's preset at today's physics step: what Create Paper Frog builds
    today = substeps(preset("paper", control_mode="muscle"), "muscle")
    assert example.spec.environment.substeps == today
    # made before examples recorded their joint limits: MuJoCo's own
    assert spec_to_json(example.spec) == spec_to_json(
        shipped_preset_stepped("muscle", today, MUJOCO_JOINT_LIMITS))
    metrics = episode_metrics(example.replay())
    # docs/model.md: 7 jumps, 1.80 m forward at 10 substeps
    assert metrics.jumps >= 5 and metrics.forward_distance_m > 1.5


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_a_shipped_example_replays_as_recorded_and_is_its_modes_best_row(name):
    folder = next(folder for folder in shipped_examples() if folder.name == name)
    example = load_example(folder)
    mode = EXPECTED[name]
    assert example.settings.mode == mode
    assert (example.source["generation"], example.source["evaluations"]) == (100, 10_000)
    # the model is today's preset (what Create Paper Frog builds) at today's
    # physics step, which its spec.json records
    steps = example.spec.environment.substeps
    assert steps == substeps(preset("paper", control_mode=mode), mode), "today's physics step"
    assert spec_to_json(example.spec) == spec_to_json(
        shipped_preset_stepped(mode, steps, MUJOCO_JOINT_LIMITS))
    trajectory = example.replay()  # refuses a replay that is not the recorded fitness
    assert trajectory.fitness == example.fitness

    rows = [row for row in table_rows() if row["mode"] == mode]
    assert len(rows) == 10, "the table holds seeds 1-10 per mode (docs/results.md)"
    best = min(rows, key=lambda row: float(row["cumulative_distance_m"]))
    assert int(best["seed"]) == example.settings.seed, "the shipped run is the mode's best"
    metrics = episode_metrics(trajectory)
    for column, value in (
        ("cumulative_distance_m", metrics.cumulative_distance_m),
        ("forward_distance_m", metrics.forward_distance_m),
        ("max_head_height_m", metrics.max_head_height_m),
        ("airborne_time_s", metrics.airborne_time_s),
    ):
        decimals = len(best[column].split(".")[1])
        assert f"{value:.{decimals}f}" == best[column], column
    assert metrics.jumps == int(best["jumps"])
