"""Blender test fixtures, shared by pytest and the minimal runner.

The add-on is loaded from this checkout by ``tools.checkout.load_addon`` (the
one place that knows how; tools, benchmarks and examples use it too), under
the name ``frog_jump``, the way Blender imports an extension.

``FIXTURES`` maps a test function's parameter name to a context manager that
provides it. tests/blender/conftest.py turns them into pytest fixtures and
tests/blender_runner.py's minimal runner calls them directly, so a Blender
test runs the same way with or without pytest. Tests in tests/blender therefore
take only these parameters and do not import pytest.
"""

import contextlib
import tempfile
from pathlib import Path

import bpy

from tools.checkout import load_addon


def tiny_budget(scene, generations, episode_steps=30, **evolution):
    """Give the scene's evolution a budget of seconds: short episodes, few
    networks; `evolution` overrides those of the evolution settings."""
    scene.frog_jump.environment.episode_steps = episode_steps
    settings = scene.frog_jump.evolution
    settings.generations = generations
    chosen = {"subpop_size": 4, "trials_per_neuron": 2, "hidden_units": 3, "preview_every": 0}
    for name, value in {**chosen, **evolution}.items():
        setattr(settings, name, value)


def tiny_frog(folder, generations=2, **budget):
    """The paper frog in an empty file with a tiny budget (`tiny_budget`),
    saved as folder/frog.blend so that its runs go beside it. Uses whichever
    add-on is registered: the checkout's or, in tests/blender_app, the
    installed extension."""
    bpy.ops.wm.read_homefile(use_empty=True)
    assert bpy.ops.frog.create_paper_frog() == {"FINISHED"}
    scene = bpy.context.scene
    tiny_budget(scene, generations, **budget)
    bpy.ops.wm.save_as_mainfile(filepath=str(folder / "frog.blend"))
    return scene


def addon_classes(addon):
    """Every class the add-on registers, in registration order."""
    return [cls for module in addon._modules for cls in module.classes]


def rna_snapshot():
    """Names of all bpy.types and of the RNA properties of each, to compare later."""
    snapshot = {}
    for name in dir(bpy.types):
        rna = getattr(getattr(bpy.types, name), "bl_rna", None)
        snapshot[name] = frozenset(rna.properties.keys()) if rna is not None else None
    return snapshot


@contextlib.contextmanager
def registered_addon():
    addon = load_addon()
    addon.register()
    try:
        yield addon
    finally:
        addon.unregister()


@contextlib.contextmanager
def temporary_path():
    with tempfile.TemporaryDirectory(prefix="frog-blender-test-") as path:
        yield Path(path)


FIXTURES = {
    "addon": registered_addon,
    "tmp_path": temporary_path,
}
