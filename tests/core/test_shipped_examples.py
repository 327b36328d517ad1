"""The example runs the add-on ships (examples/runs/): the muscle and the
skeleton frog of the seeds that were each mode's best in docs/results.md's
10-seed reproduction on MuJoCo's own joint limits (docs/results/paper10/),
evolved again with the same command on the joints
that hold their limits (docs/model.md, "Joint limits"); and the jumping
muscle frog of docs/results.md's physics test (evolved under the 8722dd5
physics), which jumps repeatedly on the shipped physics too. Each replays to
the fitness recorded with it bit for bit, on today's preset and physics, and
every frame of every one of them holds each joint within 2 degrees of its
range."""

import csv
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from frog_addon.evolve.example_runs import load_example, shipped_examples
from frog_addon.model.spec import spec_to_json
from frog_addon.sim.metrics import RANGE_EXCESS_BOUND_RAD, beyond_range, episode_metrics
from frog_addon.sim.physics_options import joint_limits, substeps
from frog_addon.sim.variants import preset

TABLE = Path(__file__).resolve().parents[2] / "docs" / "results" / "paper10" / "table.csv"
EXPECTED = {"paper-muscle": "muscle", "paper-skeleton": "skeleton"}


def shipped_preset(mode: str):
    """Today's preset with today's physics step and joint limits written out,
    as an example's spec.json holds them (example_runs._write_example)."""
    spec = preset("paper", control_mode=mode)
    return replace(spec, environment=replace(spec.environment, substeps=substeps(spec, mode),
                                             joint_limits=joint_limits(spec, mode)))


def table_rows():
    with TABLE.open(newline="", encoding="utf-8") as file:
        return list(csv.DictReader(file))


def test_the_shipped_examples_are_the_two_modes_best_and_the_jumping_gait():
    assert {folder.name for folder in shipped_examples()} == {*EXPECTED, "paper-muscle-gait"}


def test_the_jumping_gait_example_jumps_repeatedly_on_the_shipped_physics():
    folder = next(folder for folder in shipped_examples() if folder.name == "paper-muscle-gait")
    example = load_example(folder)
    assert example.source["evolved_under"] == "v1" and example.settings.mode == "muscle"
    # today's preset at today's physics: what Create Paper Frog builds
    assert spec_to_json(example.spec) == spec_to_json(shipped_preset("muscle"))
    metrics = episode_metrics(example.replay())
    assert metrics.jumps >= 5 and metrics.forward_distance_m > 1.5


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_a_shipped_example_replays_as_recorded_and_is_its_modes_best_seed_evolved_again(name):
    folder = next(folder for folder in shipped_examples() if folder.name == name)
    example = load_example(folder)
    mode = EXPECTED[name]
    assert example.settings.mode == mode
    assert (example.source["generation"], example.source["evaluations"]) == (100, 10_000)
    # the model is today's preset (what Create Paper Frog builds) at today's
    # physics step and joint limits, which its spec.json records
    assert spec_to_json(example.spec) == spec_to_json(shipped_preset(mode))
    trajectory = example.replay()  # refuses a replay that is not the recorded fitness
    assert trajectory.fitness == example.fitness
    # the seed of the mode's best row of the reproduction, by its command
    rows = [row for row in table_rows() if row["mode"] == mode]
    assert len(rows) == 10, "the table holds seeds 1-10 per mode (docs/results/paper10)"
    best = min(rows, key=lambda row: float(row["cumulative_distance_m"]))
    seed = example.settings.seed
    assert int(best["seed"]) == seed
    assert example.source["command"].startswith(
        f"python -m frog_addon evolve --preset paper --mode {mode} --seed {seed} "
        "--generations 100 --threads 1 --out ")


@pytest.mark.parametrize("name", [*sorted(EXPECTED), "paper-muscle-gait"])
def test_every_frame_of_a_shipped_example_holds_its_joints_within_2_degrees_of_their_ranges(
    name,
):
    folder = next(folder for folder in shipped_examples() if folder.name == name)
    example = load_example(folder)
    trajectory = example.replay()
    ranges = np.array([example.spec.joint(joint).range_rad for joint in trajectory.joint_names])
    excess = beyond_range(trajectory.joint_angle_rad, ranges)  # (frames, joints)
    assert excess.shape == (trajectory.n_frames, len(example.spec.joints))
    frame, joint = np.unravel_index(int(np.argmax(excess)), excess.shape)
    assert excess[frame, joint] <= RANGE_EXCESS_BOUND_RAD, (
        f"{name}: {trajectory.joint_names[joint]} {math.degrees(excess[frame, joint]):.2f} "
        f"deg past its range at frame {frame}")
