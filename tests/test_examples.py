"""Every example in examples/ runs, at the tiny budget FROG_EXAMPLE_QUICK=1, and
does what it says; the Blender ones on both Blender lines (the bpy module of
each venv), the others in the project venv. README lists each of them."""

import os
import re
import subprocess
import sys
from pathlib import Path

import mujoco
import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = REPO_ROOT / "examples"
# the Blender lines, as `make test-blender` runs them
BLENDER_PYTHONS = {
    "4.5": REPO_ROOT / ".venv-bpy45" / "bin" / "python",
    "5.3": REPO_ROOT / ".venv-bpy53" / "bin" / "python",
}


def run_example(command, tmp_path):
    result = subprocess.run(
        [str(part) for part in command], cwd=tmp_path, capture_output=True, text=True,
        env=dict(os.environ, FROG_EXAMPLE_QUICK="1"),
    )
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    return result.stdout


def test_readme_lists_every_example_with_its_command():
    readme = (REPO_ROOT / "README.md").read_text()
    helpers = {"blender_addon.py"}
    for example in sorted(EXAMPLES.iterdir()):
        if example.suffix in (".py", ".sh") and example.name not in helpers:
            assert f"examples/{example.name}" in readme, example.name


@pytest.mark.parametrize("line", BLENDER_PYTHONS)
def test_paper_frog_in_blender(line, tmp_path):
    out = tmp_path / "out"
    stdout = run_example([BLENDER_PYTHONS[line], EXAMPLES / "paper_frog.py", "--out", out],
                         tmp_path)
    assert f"paper_frog: outputs in {out}" in stdout
    model = mujoco.MjModel.from_xml_path(str(out / "paper_frog.xml"))
    assert model.nu == 22  # the paper's 22 muscles
    assert (out / "paper_frog_frog_runs" / "paper_frog" / "trajectory.npz").exists()
    assert sorted(p.name for p in (out / "frames").iterdir()) == [
        "frame_0001.png", "frame_0016.png", "frame_0031.png"]
    assert (out / "paper_frog.blend").exists()


@pytest.mark.parametrize("line", BLENDER_PYTHONS)
def test_custom_creature_in_blender(line, tmp_path):
    out = tmp_path / "out"
    stdout = run_example([BLENDER_PYTHONS[line], EXAMPLES / "custom_creature.py", "--out", out],
                         tmp_path)
    assert "Info: The frog is valid" in stdout  # via points: no moment arm flips sign
    assert "inchworm: baked frames 1-31" in stdout
    model = mujoco.MjModel.from_xml_path(str(out / "inchworm.xml"))
    assert (model.nbody - 1, model.njnt - 1, model.nu) == (4, 3, 6)  # a free joint besides
    assert all(model.tendon_num[i] == 3 for i in range(model.ntendon))  # origin, via, insertion
    assert (out / "inchworm_frog_runs" / "inchworm" / "trajectory.npz").exists()


@pytest.mark.parametrize("line", BLENDER_PYTHONS)
def test_import_hopper_in_blender(line, tmp_path):
    out = tmp_path / "out"
    stdout = run_example([BLENDER_PYTHONS[line], EXAMPLES / "import_hopper.py", "--out", out],
                         tmp_path)
    assert "import_hopper: imported 3 hinges: foot_joint, leg_joint, thigh_joint" in stdout
    assert "rootx' (slide)" in stdout  # the import's report: the planar root replaced
    assert "Info: The frog is valid" in stdout  # no moment arm flips sign over any range
    model = mujoco.MjModel.from_xml_path(str(out / "hopper.xml"))
    assert (model.nbody - 1, model.njnt - 1, model.nu, model.ntendon) == (4, 3, 6, 6)
    assert (out / "hopper_frog_runs" / "hopper" / "trajectory.npz").exists()
    assert sorted(p.name for p in (out / "frames").iterdir()) == [
        "frame_0001.png", "frame_0016.png", "frame_0031.png"]


def test_engine_api(tmp_path):
    stdout = run_example([sys.executable, EXAMPLES / "engine_api.py", "--out", tmp_path / "e"],
                         tmp_path)
    assert "finished: 16 evaluations" in stdout
    assert re.search(r"trajectory: 31 frames at 60 fps", stdout), stdout
    assert (tmp_path / "e" / "run" / "trajectory.npz").exists()


def test_muscle_placement(tmp_path):
    stdout = run_example([sys.executable, EXAMPLES / "muscle_placement.py", "--plot",
                          tmp_path / "knee.png"], tmp_path)
    arms = {factor: float(arm) for factor, arm in re.findall(
        r"^x([0-9.]+)\s+[0-9.]+ mm\s+([0-9.]+) mm", stdout, re.MULTILINE)}
    assert set(arms) == {"1.0", "2.0"}, stdout
    assert arms["2.0"] > arms["1.0"] > 0  # a longer lever, a longer moment arm
    assert (tmp_path / "knee.png").stat().st_size > 10_000


def test_ray_cluster(tmp_path):
    out = tmp_path / "run"
    stdout = run_example(["bash", EXAMPLES / "ray_cluster.sh", out], tmp_path)
    assert "Ray backend (2 actors" in stdout
    assert "finished: 1/1 generations" in stdout
    assert (out / "trajectory.json").exists()
