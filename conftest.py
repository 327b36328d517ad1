"""pytest: collect the repository root as a plain folder, not as a package.

The root is the extension's source folder, so it holds the add-on's
``__init__.py``. pytest would collect it as a Package and import that file,
under the clone folder's name, before the first test: every run, the core
tests too, would load bpy, and in a clone whose folder name is not a Python
identifier (``fresh-clone``) every test would error. The Blender tests load
the add-on themselves (tests/blender/blender_harness.py).

The root's collector is chosen by hooks of the root's *parent* folder, where
this conftest does not apply, hence a plugin registered for the whole session.
"""

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent

# pytest put this file's "base directory" on sys.path to import it: the first
# folder above without an __init__.py, which is the clone's *parent*. Anything
# lying there would shadow real packages (Ray leaves /tmp/ray behind, a
# namespace package named `ray`), so take it off again.
while str(ROOT.parent) in sys.path:
    sys.path.remove(str(ROOT.parent))


class _RootIsAFolder:
    @pytest.hookimpl(tryfirst=True)
    def pytest_collect_directory(self, path, parent):
        if path == ROOT:
            return pytest.Dir.from_parent(parent, path=path)
        return None


def pytest_configure(config):
    config.pluginmanager.register(_RootIsAFolder(), "frog-jump-root-is-a-folder")
