"""The add-on as a user has it: the extension installed from the zip into a
fresh user folder (tools/blender_user.sh does that), enabled here by its
extension module name. Nothing of this checkout's add-on is imported."""

import sys

import addon_utils
import bpy
import pytest

MODULE = "bl_ext.user_default.frog_jump"


@pytest.fixture(scope="session")
def installed():
    module = addon_utils.enable(MODULE, default_set=True, handle_error=None)
    assert module is not None, f"{MODULE} did not enable"
    return module


@pytest.fixture
def submodule(installed):
    """submodule("operators.session") -> that module of the installed add-on."""
    def get(name):
        full = f"{MODULE}.{name}"
        __import__(full)
        return sys.modules[full]
    return get


@pytest.fixture
def empty_file():
    bpy.ops.wm.read_homefile(use_empty=True)
