"""Folders written by commit d344828 (tests/fixtures/run_format_v1, before issue
18's checksums) in a real Blender: Bake, Bake Comparison and Load Example Run
take them as they are."""

import importlib
import shutil

import bpy

from tools.checkout import REPO_ROOT, load_addon

FIXTURES = REPO_ROOT / "tests" / "fixtures" / "run_format_v1"
TRAJECTORY = importlib.import_module(f"{load_addon().__name__}.frog_addon.sim.trajectory")


def test_a_d344828_run_bakes_and_its_example_loads(addon, tmp_path):
    run = shutil.copytree(FIXTURES / "run", tmp_path / "run")
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.frog.create_paper_frog()
    assert bpy.ops.frog.bake(run_folder=str(run)) == {"FINISHED"}
    baked = TRAJECTORY.load_trajectory(run)  # as d344828 left it, or replayed afresh
    assert baked.fitness == TRAJECTORY.load_trajectory(FIXTURES / "run").fitness
    example = shutil.copytree(FIXTURES / "example", tmp_path / "example")
    assert bpy.ops.frog.load_example_run(folder=str(example)) == {"FINISHED"}
    assert bpy.context.scene.name == "Example example"


def test_a_d344828_comparisons_runs_bake_side_by_side(addon, tmp_path):
    runs = shutil.copytree(FIXTURES / "compare" / "runs", tmp_path / "runs")
    bpy.ops.wm.read_homefile(use_empty=True)
    assert bpy.ops.frog.bake_comparison(
        skeleton_run=str(runs / "skeleton-seed1"), muscle_run=str(runs / "muscle-seed1")
    ) == {"FINISHED"}
    scene = bpy.data.scenes["Frog comparison"]
    assert scene.objects.get("skeleton/torso") is not None
    assert scene.objects.get("muscle/torso") is not None
