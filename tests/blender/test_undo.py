"""Undo and redo around the add-on's operators never crash Blender and leave
the scene and the add-on agreeing (tests/blender/undo_sequences.py holds the
sequences). Each runs in a child process of this Blender: the crash these
guard against (Blender 4.4+ undoing past data-blocks created with no undo
step of their own, docs/blender.md#undo) is a segmentation fault, which must
fail its test, not end the test run."""

import os
import subprocess
import sys
from pathlib import Path

import bpy

SCRIPT = Path(__file__).with_name("undo_sequences.py")


def run_sequence(name, work):
    if bpy.app.binary_path:  # a Blender program
        command = [bpy.app.binary_path, "-b", "--factory-startup", "--python", str(SCRIPT),
                   "--", name, str(work)]
        env = None
    else:  # the bpy module: the child finds what this process found (a runner's
        # --site folder among them), with the same site setting
        command = [sys.executable, *(["-S"] if sys.flags.no_site else []), str(SCRIPT), name,
                   str(work)]
        # (but not the bpy module's own script folders, which it adds itself)
        own = Path(bpy.utils.resource_path("LOCAL")).resolve()
        found = [p for p in sys.path if p and not Path(p).resolve().is_relative_to(own)]
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(found))
    # the limit only ends a hung process; the verdict is the exit status
    result = subprocess.run(command, capture_output=True, text=True, timeout=900, env=env)
    output = (result.stdout + result.stderr)[-4000:]
    assert result.returncode == 0, f"{name}: exit status {result.returncode}\n{output}"
    assert "SEQUENCE OK" in result.stdout, output


def test_undo_and_redo_around_bake(tmp_path):
    run_sequence("bake", tmp_path)


def test_undo_clear_bake(tmp_path):
    run_sequence("clear_bake", tmp_path)


def test_undo_during_evolve_and_its_live_preview_bake(tmp_path):
    run_sequence("evolve_preview", tmp_path)


def test_undo_load_example_run(tmp_path):
    run_sequence("load_example", tmp_path)


def test_undo_create_paper_frog(tmp_path):
    run_sequence("create_paper_frog", tmp_path)


def test_undo_add_wrap_cylinder(tmp_path):
    run_sequence("add_wrap_cylinder", tmp_path)


def test_undo_mirror(tmp_path):
    run_sequence("mirror", tmp_path)


def test_undo_render_jump(tmp_path):
    run_sequence("render_jump", tmp_path)
