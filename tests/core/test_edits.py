"""No edit of a file a run depends on goes unnoticed: model.xml is checked,
a file turned back to version 1 (its checksum dropped) is refused, and no
write makes a file that fails its own check."""

import json
import re
import shutil
from pathlib import Path

import pytest
from frogs import replayed_run

from frog_addon.cli import main as cli
from frog_addon.evolve.run import EvolutionRun
from frog_addon.evolve.run_folder import RunFolderError, read_run_folder
from frog_addon.evolve.run_settings import RunSettings
from frog_addon.experiment.compare import read_compare_file
from frog_addon.experiment.settings import CompareError, CompareSettings
from frog_addon.model import files
from frog_addon.sim.trajectory import TrajectoryFormatError, read_trajectory_meta

SETTINGS = RunSettings(mode="muscle", generations=2, n_hidden=2, subpop_size=4,
                       trials_per_neuron=1, seed=1)


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory):
    """A run one generation into two, replayed."""
    return replayed_run(tmp_path_factory.mktemp("edits") / "run", SETTINGS, generations=1)


def copied(folder: Path, tmp_path: Path) -> Path:
    return Path(shutil.copytree(folder, tmp_path / folder.name))


def contents(folder: Path) -> dict:
    return {p.name: p.read_bytes() for p in folder.iterdir()}


def halve_the_timestep(folder: Path) -> None:
    path = folder / "model.xml"
    text = path.read_text()
    old = re.search(r'timestep="([^"]+)"', text)
    path.write_text(text.replace(old.group(0), f'timestep="{float(old.group(1)) / 2!r}"', 1))


def test_an_edited_model_xml_is_refused_naming_it(run_folder, tmp_path, capsys):
    folder = copied(run_folder, tmp_path)
    halve_the_timestep(folder)
    before = contents(folder)
    for command in (["replay", str(folder)], ["evolve", "--resume", str(folder), "--threads", "1"]):
        assert cli.main(command) == cli.EXIT_USER_ERROR
        assert f"error: {folder / 'model.xml'}: changed since the run started" \
            in capsys.readouterr().err
    assert contents(folder) == before


def without_the_model_checksum(folder: Path) -> None:
    """run.json as a run made before it recorded model.xml's SHA-256 has it."""
    document = json.loads((folder / "run.json").read_text())
    document.pop("model_sha256", None)
    files.write_checked_json(folder / "run.json", document)


def test_an_edited_model_xml_of_an_older_run_is_compared_with_its_spec(run_folder, tmp_path):
    folder = copied(run_folder, tmp_path)
    without_the_model_checksum(folder)
    EvolutionRun.resume(folder, nthread=1)  # unedited, it still goes on
    halve_the_timestep(folder)
    with pytest.raises(RunFolderError, match="model.xml: this version of frog_addon builds"):
        EvolutionRun.resume(folder, nthread=1)


def test_a_checkpoint_turned_back_to_version_1_is_refused(run_folder, tmp_path, capsys):
    folder = copied(run_folder, tmp_path)
    path = folder / "checkpoint.json"
    document = json.loads(path.read_text())
    del document["sha256"]
    document["version"] = 1
    document["optimizer"]["best_fitness"] = 1.0
    path.write_text(json.dumps(document))
    before = contents(folder)
    assert cli.main(["evolve", "--resume", str(folder), "--threads", "1"]) == cli.EXIT_USER_ERROR
    assert "checkpoint.json: says format version 1, but" in capsys.readouterr().err
    assert contents(folder) == before


@pytest.mark.parametrize("name", ["run.json", "checkpoint.json"])
def test_a_version_1_file_with_a_checksum_is_refused(run_folder, tmp_path, name):
    folder = copied(run_folder, tmp_path)
    document = json.loads((folder / name).read_text())
    document["version"] = 1
    (folder / name).write_text(json.dumps(document))
    with pytest.raises(RunFolderError, match=f"{name}: says format version 1 but has sha256"):
        EvolutionRun.resume(folder, nthread=1)


def test_a_version_2_trajectory_with_version_3_fields_is_refused(run_folder, tmp_path):
    folder = copied(run_folder, tmp_path)
    document = json.loads((folder / "trajectory.json").read_text())
    del document["sha256"]
    document["version"] = 2
    (folder / "trajectory.json").write_text(json.dumps(document))
    with pytest.raises(TrajectoryFormatError, match="says trajectory version 2 but has"):
        read_trajectory_meta(folder)


def test_a_checked_write_of_a_document_with_an_old_checksum_passes_its_check(tmp_path):
    path = files.write_checked_json(tmp_path / "a.json", {"a": 1, "sha256": "0" * 64})
    assert files.read_checked_json(path, "a test file") == {"a": 1}


def test_a_version_1_compare_json_with_a_kept_checksum_is_refused_unchanged(tmp_path, capsys):
    settings = CompareSettings(seeds=(1,), generations=1, n_hidden=2, subpop_size=4,
                               trials_per_neuron=1, episode_steps=5, modes=("skeleton",))
    document = {"format": "frog_addon.compare", "version": 1, "settings": settings.to_json(),
                "invocations": [], "sha256": "0" * 64}
    path = tmp_path / "compare.json"
    path.write_text(json.dumps(document))
    with pytest.raises(CompareError, match="says format version 1 but has a sha256"):
        read_compare_file(path)
    before = path.read_bytes()
    status = cli.main(["compare", "--seeds", "1", "--generations", "1", "--hidden", "2",
                       "--subpop-size", "4", "--trials", "1", "--episode-steps", "5",
                       "--mode", "skeleton", "--threads", "1", "--out", str(tmp_path)])
    assert status == cli.EXIT_USER_ERROR
    assert "says format version 1" in capsys.readouterr().err
    assert path.read_bytes() == before


def test_the_run_records_its_model_xml(run_folder):
    document = files.read_checked_json(run_folder / "run.json", "the run's settings")
    assert document["model_sha256"] == files.sha256_of(run_folder / "model.xml")
    read_run_folder(run_folder)
