"""lab/reproduction.py: compare reports become one table and the statistics'
tables; an algorithm's runs may come from several reports of one budget; a run
given twice or another budget is refused with an error."""

import csv

import numpy as np
import pytest

from frog_addon.cli import main as cli
from frog_addon.experiment.report import RunRow
from lab import reproduction

TINY = ["--seeds", "2", "--generations", "2", "--hidden", "3", "--episode-steps", "20",
        "--threads", "1"]  # fmt: skip
ESP_TINY = ["--subpop-size", "4", "--trials", "2"]


@pytest.fixture(scope="module")
def reports(tmp_path_factory):
    root = tmp_path_factory.mktemp("reproduction")
    assert cli.main(["compare", *TINY, *ESP_TINY, "--out", str(root / "esp")]) == 0
    assert cli.main(["compare", *TINY, "--algorithm", "cosyne", "--out",
                     str(root / "cosyne")]) == 0
    return root


def test_two_reports_make_one_row_per_run_and_every_table(reports, capsys):
    out = reports / "out"
    assert reproduction.main([str(reports / "esp"), str(reports / "cosyne"),
                              "--out", str(out)]) == 0
    rows = list(csv.DictReader((out / "table.csv").open()))
    assert [(row["algorithm"], row["mode"], row["seed"]) for row in rows] == [
        (algorithm, mode, seed) for algorithm in ("esp", "cosyne") for seed in ("1", "2")
        for mode in ("skeleton", "muscle")
    ]
    for row in rows:
        assert row["gait"] == ("yes" if int(row["jumps"]) >= reproduction.GAIT_JUMPS else "no")
        assert row["episodes_to_gait_level"] == ""  # not the shipped frog's 200-step episode
        assert float(row["root_turns"]) >= 0
    printed = capsys.readouterr().out
    for line in ("| esp | muscle | 2 |", "| cosyne | skeleton | 2 |", "| esp | 2 + 2 |",
                 "| cosyne | 2 + 2 |", "| muscle | esp ", "| skeleton | esp "):
        assert line in printed


def about(axis, angles_rad):
    """(frames, 4) quaternions wxyz of rotations about a unit axis."""
    half = np.asarray(angles_rad) / 2
    return np.column_stack([np.cos(half), *(np.sin(half)[None, :] * np.array(axis)[:, None])])


def test_root_turns_count_somersaults_not_yaw_or_rocking():
    angles = np.linspace(0, 4 * np.pi, 201)  # two whole turns over 200 frames
    assert reproduction.root_turns(about((0, 1, 0), angles)) == pytest.approx(2.0)
    assert reproduction.root_turns(about((0, 1, 0), -angles)) == pytest.approx(2.0)  # backwards
    assert reproduction.root_turns(about((0, 0, 1), angles)) == pytest.approx(0.0, abs=1e-9)
    rocking = 0.6 * np.sin(np.linspace(0, 12 * np.pi, 201))  # pitching up and down, 34 degrees
    assert reproduction.root_turns(about((0, 1, 0), rocking)) < 0.01


def run(fitness, jumps, history_best):
    row = RunRow("muscle", 1, 3, 300, fitness, 0.0, jumps, 0.0, 0.0, 0.0)
    history = [{"evaluations": 100 * (i + 1), "best_fitness_so_far": best}
               for i, best in enumerate(history_best)]
    return row, history


def test_the_episodes_to_the_gait_are_read_only_where_the_level_separates_the_gait():
    gait, stuck = run(780.0, 11, [950.0, 870.0, 780.0]), run(910.0, 1, [950.0, 930.0, 910.0])
    assert reproduction.level_separates([gait, stuck], 880.0)
    assert reproduction.mode_line("esp", "muscle", [gait, stuck], 880.0, [0.1, 2.0]).endswith(
        "| 1 of 2 | 1 of 2 | 200 (1 runs) |")
    low_without_gait = run(800.0, 1, [950.0, 800.0, 800.0])
    assert not reproduction.level_separates([gait, low_without_gait], 880.0)
    assert "not readable" in reproduction.mode_line("esp", "muscle",
                                                    [gait, low_without_gait], 880.0, [0.0, 0.0])


def test_more_seeds_of_one_mode_from_a_later_report_join_their_algorithms_runs(
    reports, tmp_path, capsys
):
    more = tmp_path / "more-muscle"
    assert cli.main(["compare", *TINY, *ESP_TINY, "--mode", "muscle", "--seed-list", "3",
                     "--out", str(more)]) == 0
    capsys.readouterr()
    out = tmp_path / "out"
    assert reproduction.main([str(reports / "esp"), str(more), "--out", str(out)]) == 0
    rows = list(csv.DictReader((out / "table.csv").open()))
    assert [(row["mode"], row["seed"]) for row in rows] == [
        ("skeleton", "1"), ("muscle", "1"), ("skeleton", "2"), ("muscle", "2"), ("muscle", "3")]
    printed = capsys.readouterr().out
    assert "| esp | muscle | 3 |" in printed and "| esp | skeleton | 2 |" in printed
    assert "| esp | 3 + 2 |" in printed


def test_a_run_given_twice_another_budget_or_no_report_is_an_error(reports, tmp_path, capsys):
    longer = tmp_path / "longer"
    assert cli.main(["compare", *TINY[:2], "--generations", "3", *TINY[4:], *ESP_TINY,
                     "--mode", "muscle", "--seed-list", "3", "--out", str(longer)]) == 0
    capsys.readouterr()
    for arguments, message in (
        ([str(reports / "esp"), str(reports / "esp")], "esp muscle seed 1 is in an earlier"),
        ([str(reports / "esp"), str(longer)], "made with other settings"),
        ([str(tmp_path / "nothing")], "compare.json: missing"),
    ):
        out = tmp_path / "out"
        assert reproduction.main([*arguments, "--out", str(out)]) == 2
        assert message in capsys.readouterr().err
        assert not out.exists()
