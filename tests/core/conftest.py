"""The shared helpers' asserts report their operands, as the tests' own do."""

import pytest

pytest.register_assert_rewrite("frogs")
