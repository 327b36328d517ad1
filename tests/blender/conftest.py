"""pytest fixtures for the Blender tests, made from blender_harness.FIXTURES."""

import blender_harness
import pytest


@pytest.fixture
def addon():
    with blender_harness.FIXTURES["addon"]() as module:
        yield module
