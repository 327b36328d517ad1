"""`compare` on a tiny budget writes every file of the report; rerunning
resumes; other settings are refused; a missing matplotlib is named."""

import csv
import dataclasses
import json
import sys

import pytest
from frogs import comparable

from frog_addon.cli import main as cli
from frog_addon.evolve.run import EvolutionRun
from frog_addon.experiment.compare import Comparison, default_spec
from frog_addon.experiment.report import RunRow, mode_test_markdown
from frog_addon.experiment.settings import CompareError, CompareSettings
from frog_addon.experiment.statistics import mann_whitney_exact
from frog_addon.model import files
from frog_addon.sim.trajectory import load_trajectory

TINY = [
    "--seeds", "2", "--generations", "2", "--subpop-size", "4", "--trials", "2",
    "--hidden", "3", "--episode-steps", "20", "--threads", "1",
]  # fmt: skip
# TINY's budget for CoSyNE and CMA-ES, which refuse ESP's options
WITHOUT_ESP_OPTIONS = ["--generations", "2", "--hidden", "3", "--episode-steps", "20",
                       "--threads", "1"]
REPORT_FILES = (
    "compare.json",
    "summary.md",
    "table.csv",
    "fitness_curves.png",
    "head_trajectories.png",
    "best/skeleton/trajectory.json",
    "best/skeleton/trajectory.npz",
    "best/muscle/trajectory.json",
    "best/muscle/trajectory.npz",
)


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    folder = tmp_path_factory.mktemp("report")
    assert cli.main(["compare", *TINY, "--out", str(folder)]) == 0
    return folder


def test_compare_writes_every_file_of_the_report(report):
    for name in REPORT_FILES:
        path = report / name
        assert path.is_file() and path.stat().st_size > 0, name
    for name in ("fitness_curves.png", "head_trajectories.png"):
        assert (report / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for mode in ("skeleton", "muscle"):
        for seed in (1, 2):
            run = report / "runs" / f"{mode}-seed{seed}"
            trajectory = load_trajectory(run)
            assert trajectory.mode == mode and trajectory.n_frames == 21
            assert trajectory.floor_contact is not None
    assert not (report / files.LOCK_NAME).exists()


def test_the_table_has_one_row_per_seed_and_mode_with_the_same_budget(report):
    with open(report / "table.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert sorted((row["mode"], row["seed"]) for row in rows) == [
        ("muscle", "1"), ("muscle", "2"), ("skeleton", "1"), ("skeleton", "2"),
    ]  # fmt: skip
    # the same evaluation budget: 2 generations of 4 * 2 networks, both modes
    assert {row["evaluations"] for row in rows} == {"16"}
    for row in rows:
        trajectory = load_trajectory(report / "runs" / f"{row['mode']}-seed{row['seed']}")
        assert float(row["cumulative_distance_m"]) == pytest.approx(trajectory.fitness, abs=5e-4)
        head = trajectory.head_position_m
        assert float(row["forward_distance_m"]) == pytest.approx(head[-1, 0] - head[0, 0], abs=5e-4)
        assert float(row["max_head_height_m"]) == pytest.approx(head[:, 2].max(), abs=5e-4)
        assert int(row["jumps"]) >= 0


def test_the_summary_names_the_command_the_machine_and_every_run(report):
    summary = (report / "summary.md").read_text()
    assert "python -m frog_addon compare --seeds 2 --generations 2" in summary
    assert "cores" in summary
    assert summary.startswith("# Skeleton control against muscle control, evolved by ESP")
    assert "ESP with 3 subpopulations of 4 neurons, 2 trials per neuron (8 networks" in summary
    for mode in ("skeleton", "muscle"):
        for seed in (1, 2):
            assert f"| {mode} | {seed} | 2 | 16 |" in summary
    assert "Not finished" not in summary
    best = json.loads((report / "best" / "muscle" / "source.json").read_text())
    assert best["run"] in summary
    # the modes' test, from the table's own fitness values
    rows = list(csv.DictReader((report / "table.csv").open()))
    fitness = {(r["mode"], int(r["seed"])): float(r["cumulative_distance_m"]) for r in rows}
    test = mann_whitney_exact([fitness["skeleton", s] for s in (1, 2)],
                              [fitness["muscle", s] for s in (1, 2)])
    better = sum(fitness["muscle", s] < fitness["skeleton", s] for s in (1, 2))
    assert (f"better (lower fitness) in {better} of 2 seed pairs" in summary
            and f"U = {test.u:g} of 4, p = {test.p_two_sided:.3g}." in summary)


def test_the_modes_test_is_written_once_both_modes_have_runs():
    def row(mode, seed, fitness):
        return RunRow(mode, seed, 100, 10_000, fitness, 0.0, 0, 0.0, 0.0, 0.0)

    rows = [row("skeleton", s, 900.0 + s) for s in (1, 2, 3)]
    assert mode_test_markdown(rows) == ""
    rows += [row("muscle", s, 800.0 + s) for s in (1, 2, 3)]
    text = mode_test_markdown(rows)
    assert "better (lower fitness) in 3 of 3 seed pairs" in text
    assert "U = 9 of 9, p = 0.1." in text  # complete separation of 3 and 3: 2 / C(6, 3)
    # muscle's median 802 against skeleton's 902; every muscle run lower
    assert "difference in median fitness -100.0 [" in text
    assert "Cliff's delta -1.00 [-1.00, -1.00]" in text
    assert "muscle 0 of 3, skeleton 0 of 3; Fisher's exact two-sided p = 1." in text
    jumping = [RunRow(r.mode, r.seed, 100, 10_000, r.cumulative_distance_m, 0.0,
                      9 if r.mode == "muscle" else 1, 0.0, 0.0, 0.0) for r in rows]
    # all 3 muscle frogs jump, no skeleton frog: 2 tables of C(6, 3) = 20 as extreme
    assert "muscle 3 of 3, skeleton 0 of 3; Fisher's exact two-sided p = 0.1." in (
        mode_test_markdown(jumping))


def test_rerunning_resumes_and_evolves_nothing_again(report):
    before = {
        path: path.stat().st_mtime_ns for path in report.glob("runs/*/checkpoint.json")
    }
    lines = []
    settings = CompareSettings(
        seeds=(1, 2), generations=2, n_hidden=3, subpop_size=4, trials_per_neuron=2,
        episode_steps=20,
    )  # fmt: skip
    Comparison(report, settings, command="again", nthread=1, log=lines.append).run()
    after = {path: path.stat().st_mtime_ns for path in report.glob("runs/*/checkpoint.json")}
    assert before == after and len(before) == 4
    assert not any("generation" in line for line in lines)
    invocations = json.loads((report / "compare.json").read_text())["invocations"]
    assert [entry["command"] for entry in invocations][-1] == "again"


def test_other_settings_are_refused_naming_the_option(report, capsys):
    changed = [*TINY[:-2], "--trials", "3", "--out", str(report)]
    assert cli.main(["compare", *changed]) == cli.EXIT_USER_ERROR
    assert "trials_per_neuron: saved 2, asked 3" in capsys.readouterr().err


def test_a_hand_edited_compare_json_is_refused_and_nothing_is_written(report, capsys):
    path = report / "compare.json"
    intact = path.read_bytes()
    document = json.loads(intact)
    assert document["version"] == 2 and len(document["sha256"]) == 64
    document["invocations"][0]["command"] = "something else"
    path.write_text(json.dumps(document))
    before = {p: p.read_bytes() for p in report.rglob("*") if p.is_file()}
    try:
        assert cli.main(["compare", *TINY, "--out", str(report), "--report-only"]) == 2
        err = capsys.readouterr().err
        assert f"error: {path}: its content does not match its SHA-256" in err
        assert {p: p.read_bytes() for p in report.rglob("*") if p.is_file()} == before
    finally:
        path.write_bytes(intact)


def comparison_with_a_stopped_run(folder):
    """A one-seed skeleton comparison whose run stopped after its first
    generation, as a Ctrl-C would leave it: (comparison, run folder, run)."""
    settings = CompareSettings(
        seeds=(1,), generations=2, n_hidden=3, subpop_size=4, trials_per_neuron=2,
        episode_steps=10, modes=("skeleton",),
    )  # fmt: skip
    comparison = Comparison(folder, settings, nthread=1, log=lambda _: None)
    run_folder = comparison.run_folder("skeleton", 1)
    stopped = EvolutionRun.create(
        run_folder, default_spec("skeleton", settings), settings.run_settings("skeleton", 1),
        nthread=1,
    )  # fmt: skip
    stopped.run(max_generations=1)
    return comparison, run_folder, stopped


def test_an_unfinished_run_is_resumed_and_missing_from_the_report_until_done(tmp_path):
    comparison, folder, stopped = comparison_with_a_stopped_run(tmp_path)
    first_generation = dict(stopped.history[0])
    assert comparison.generations_done() == (1, 2)  # where a progress bar starts
    events = []
    comparison.progress = lambda name, event: events.append((name, event.generation))
    comparison.folder.mkdir(exist_ok=True)
    comparison._record_invocation()
    partial = comparison.write_report()
    assert partial.missing == ["skeleton-seed1"] and partial.rows == []
    assert "Not finished yet (1):** skeleton-seed1" in (tmp_path / "summary.md").read_text()
    report = comparison.run()
    assert report.missing == [] and len(report.rows) == 1
    history = json.loads((folder / "checkpoint.json").read_text())["history"]
    assert len(history) == 2
    assert comparable(history[:1]) == comparable([first_generation])
    assert events == [("skeleton-seed1", 2)] and comparison.generations_done() == (2, 2)


def test_settings_esp_cannot_run_are_a_clear_error(tmp_path):
    settings = CompareSettings(seeds=(1,), generations=1, subpop_size=3, modes=("muscle",))
    with pytest.raises(CompareError, match="subpop_size must be at least 4"):
        Comparison(tmp_path, settings, nthread=1, log=lambda _: None).run()


def test_plots_without_matplotlib_name_the_install_command(tmp_path, monkeypatch):
    from frog_addon.experiment import plots

    monkeypatch.setitem(sys.modules, "matplotlib", None)
    with pytest.raises(CompareError, match="pip install matplotlib"):
        plots.plot_fitness_curves({}, tmp_path / "x.png", "ESP")


def test_report_only_evolves_nothing_and_reports_what_is_finished(tmp_path):
    comparison, folder, stopped = comparison_with_a_stopped_run(tmp_path)
    report = comparison.run(report_only=True)
    assert report.missing == ["skeleton-seed1"]
    assert len(json.loads((folder / "checkpoint.json").read_text())["history"]) == 1
    stopped.run()  # finish it elsewhere; report_only then replays and reports it
    report = comparison.run(report_only=True)
    assert report.missing == [] and len(report.rows) == 1
    assert load_trajectory(folder).floor_contact is not None
    assert "report only" in (tmp_path / "summary.md").read_text()


def test_the_algorithm_reaches_every_run_and_the_command_line():
    from frog_addon.experiment.settings import command_line

    settings = CompareSettings(algorithm="cosyne", seeds=(1,))
    assert {settings.run_settings(mode, 1).algorithm for mode in settings.modes} == {"cosyne"}
    assert "--algorithm cosyne" in command_line("out", settings)
    assert "--algorithm" not in command_line("out", CompareSettings(seeds=(1,)))
    # a report folder from before the algorithms reads as ESP
    old = {k: v for k, v in CompareSettings(seeds=(1,)).to_json().items() if k != "algorithm"}
    assert CompareSettings.from_json(old) == CompareSettings(seeds=(1,))


def test_the_fitness_figure_names_the_algorithm_that_evolved_the_runs(tmp_path):
    from PIL import Image

    for algorithm, name in (("cosyne", "CoSyNE"), ("esp", "ESP")):
        settings = CompareSettings(
            seeds=(1,), generations=1, n_hidden=3, subpop_size=4, trials_per_neuron=2,
            episode_steps=10, modes=("skeleton",), algorithm=algorithm,
        )  # fmt: skip
        folder = tmp_path / algorithm
        Comparison(folder, settings, nthread=1, log=lambda _: None).run()
        with Image.open(folder / "fitness_curves.png") as image:
            assert image.text["Title"].startswith(f"{name} fitness (lower is better)")


def test_a_preset_is_compared_by_name_and_a_run_of_another_preset_refused(tmp_path, capsys):
    settings = CompareSettings(
        seeds=(1,), generations=1, n_hidden=3, subpop_size=4, trials_per_neuron=2,
        episode_steps=10, modes=("skeleton",), preset="paper-v1",
    )  # fmt: skip
    spec = default_spec("skeleton", settings)
    assert spec.servo_limit == "constant" and spec.environment.episode_steps == 10
    report = Comparison(tmp_path, settings, nthread=1, log=lambda _: None).run()
    assert len(report.rows) == 1
    # the same folder under the shipped preset: its runs are paper-v1's
    folder = tmp_path / "runs" / "skeleton-seed1"
    shipped = dataclasses.replace(settings, preset="paper")
    other = Comparison(tmp_path / "other", shipped, nthread=1, log=lambda _: None)
    with pytest.raises(CompareError, match="differs from today's preset 'paper'"):
        other._open(folder, default_spec("skeleton", shipped), shipped.run_settings("skeleton", 1))
    with pytest.raises(CompareError, match="unknown preset 'paper-v9'"):
        CompareSettings(preset="paper-v9")


def test_mode_evolves_only_that_mode_and_its_command_resumes_it(tmp_path, capsys):
    from frog_addon.experiment.settings import command_line

    one_seed = [*WITHOUT_ESP_OPTIONS, "--seeds", "1", "--algorithm", "cosyne"]
    arguments = ["compare", *one_seed, "--mode", "muscle", "--out", str(tmp_path)]
    assert cli.main(arguments) == 0
    assert sorted(path.name for path in (tmp_path / "runs").iterdir()) == ["muscle-seed1"]
    rows = list(csv.DictReader((tmp_path / "table.csv").open()))
    assert [(row["mode"], row["seed"]) for row in rows] == [("muscle", "1")]
    document = json.loads((tmp_path / "compare.json").read_text())
    saved = CompareSettings.from_json(document["settings"])
    assert saved.modes == ("muscle",)
    # the summary tells CoSyNE's own settings, not ESP's options it ignores
    summary = (tmp_path / "summary.md").read_text()
    assert summary.startswith("# Muscle control, evolved by CoSyNE")
    assert "CoSyNE 1.1's defaults" in summary and "per subpopulation" not in summary
    assert "--mode muscle" in command_line(tmp_path, saved)
    assert "--mode" not in command_line(tmp_path, CompareSettings(seeds=(1,)))
    # the same folder asked for both modes is another comparison: refused, nothing evolved
    capsys.readouterr()
    both = ["compare", *one_seed, "--out", str(tmp_path)]
    assert cli.main(both) == cli.EXIT_USER_ERROR
    assert "modes" in capsys.readouterr().err
    assert sorted(path.name for path in (tmp_path / "runs").iterdir()) == ["muscle-seed1"]


def test_a_finished_run_is_reported_again_without_rebuilding_its_algorithm(tmp_path, monkeypatch):
    """Reopening a run rebuilds its algorithm; for CMA-ES that replays every
    generation through pycma (minutes for the frog), so a rerun of a finished
    report, and the report itself, read the checkpoint's files instead."""
    from frog_addon.evolve import run_folder
    from frog_addon.optimize import cmaes

    one_seed = [*WITHOUT_ESP_OPTIONS, "--seeds", "1", "--algorithm", "cmaes", "--mode", "muscle"]
    assert cli.main(["compare", *one_seed, "--out", str(tmp_path)]) == 0
    folder = tmp_path / "runs" / "muscle-seed1"
    rebuilt = []
    real = cmaes.Cmaes.from_state_dict.__func__
    monkeypatch.setattr(
        cmaes.Cmaes, "from_state_dict",
        classmethod(lambda cls, meta, arrays: rebuilt.append(1) or real(cls, meta, arrays)),
    )  # fmt: skip
    assert cli.main(["compare", *one_seed, "--out", str(tmp_path)]) == 0
    assert cli.main(["compare", *one_seed, "--report-only", "--out", str(tmp_path)]) == 0
    assert rebuilt == []
    # what the files say is what the rebuilt algorithm says
    generation, best, history = run_folder.checkpoint_best(folder)
    optimizer = EvolutionRun.resume(folder, nthread=1).optimizer
    assert rebuilt == [1]
    assert generation == optimizer.generation == len(history) == 2
    assert best.tobytes() == optimizer.best_genome.tobytes()
