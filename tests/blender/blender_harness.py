"""Loading the add-on in a Blender test, shared by pytest and the minimal runner.

The add-on is imported as a package from the repository root, whatever the
clone's folder is called, under the name ``frog_jump`` (its extension id), the
way Blender imports an extension (``bl_ext.<repo>.frog_jump``): relative imports
inside it resolve against that package.

``FIXTURES`` maps a test function's parameter name to a context manager that
provides it. tests/blender/conftest.py turns them into pytest fixtures and
tests/blender_runner.py's minimal runner calls them directly, so a Blender
test runs the same way with or without pytest. Tests in tests/blender therefore
take only these parameters and do not import pytest.
"""

import contextlib
import importlib.util
import sys
import tempfile
from pathlib import Path

import bpy

REPO_ROOT = Path(__file__).resolve().parents[2]
ADDON_NAME = "frog_jump"


def load_addon():
    """Import (once per process) and return the add-on package, unregistered."""
    if ADDON_NAME in sys.modules:
        return sys.modules[ADDON_NAME]
    spec = importlib.util.spec_from_file_location(
        ADDON_NAME, REPO_ROOT / "__init__.py", submodule_search_locations=[str(REPO_ROOT)]
    )
    module = importlib.util.module_from_spec(spec)
    sys.modules[ADDON_NAME] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[ADDON_NAME]
        raise
    return module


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
