"""lab/algorithm_comparison.py: the muscle-only reports of two algorithms
become one table and one figure; other reports are refused with an error."""

import csv

import pytest

from frog_addon.cli import main as cli
from lab import algorithm_comparison

TINY = [
    "--seeds", "2", "--generations", "2",
    "--hidden", "3", "--episode-steps", "20", "--threads", "1",
]  # fmt: skip
# ESP's own options: CMA-ES refuses them (it has its own population, no trials)
ESP_TINY = ["--subpop-size", "4", "--trials", "2"]


@pytest.fixture(scope="module")
def reports(tmp_path_factory):
    root = tmp_path_factory.mktemp("algorithms")
    for algorithm in ("esp", "cmaes"):
        esp_options = ESP_TINY if algorithm == "esp" else []
        arguments = ["compare", *TINY, *esp_options, "--mode", "muscle", "--algorithm", algorithm]
        assert cli.main([*arguments, "--out", str(root / algorithm)]) == 0
    return root


def test_two_reports_make_one_row_per_run_and_the_figure(reports, capsys):
    out = reports / "out"
    assert algorithm_comparison.main([str(reports / "esp"), str(reports / "cmaes"),
                                      "--out", str(out)]) == 0
    rows = list(csv.DictReader((out / "table.csv").open()))
    assert [(row["algorithm"], row["seed"]) for row in rows] == [
        ("esp", "1"), ("esp", "2"), ("cmaes", "1"), ("cmaes", "2")
    ]
    for row in rows:
        assert row["gait"] == ("yes" if int(row["jumps"]) >= algorithm_comparison.GAIT_JUMPS
                               else "no")
        # a 20-step episode is not the shipped frog's: no gait level is read from it
        assert row["episodes_to_gait_fitness"] == ""
    # ESP: 4 x 2 networks a generation; CMA-ES: pycma's population,
    # 4 + floor(3 ln n) = 17 for its n weights
    assert {row["algorithm"]: row["episodes"] for row in rows} == {"esp": "16", "cmaes": "34"}
    assert (out / "fitness_curves.png").stat().st_size > 0
    printed = capsys.readouterr().out
    assert "| esp | 2 |" in printed and "| cmaes | 2 |" in printed


def test_the_level_counts_the_episodes_until_the_best_so_far_reaches_it():
    history = [
        {"evaluations": 100, "best_fitness_so_far": 950.0},
        {"evaluations": 200, "best_fitness_so_far": 880.0},
        {"evaluations": 300, "best_fitness_so_far": 800.0},
    ]
    assert algorithm_comparison.episodes_to(history, 880.0) == 200
    assert algorithm_comparison.episodes_to(history, 700.0) is None


def test_a_report_of_both_modes_a_repeated_run_or_no_report_is_an_error(
    reports, tmp_path, capsys
):
    both = tmp_path / "both"
    assert cli.main(["compare", "--seeds", "1", *TINY[2:], *ESP_TINY, "--out", str(both)]) == 0
    capsys.readouterr()
    for arguments, message in (
        ([str(both)], "compare --mode muscle"),
        ([str(reports / "esp"), str(reports / "esp")], "in an earlier report too"),
        ([str(tmp_path / "nothing")], "compare.json: missing"),
    ):
        out = tmp_path / "out"
        assert algorithm_comparison.main([*arguments, "--out", str(out)]) == 2
        assert message in capsys.readouterr().err
        assert not out.exists()
