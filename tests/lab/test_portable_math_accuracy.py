"""portable_math's accuracy against x87 long double, measured by the lab's
tool (lab/portable_math_accuracy.py) on grids denser than a unit test's."""

import numpy as np
import pytest

from lab import portable_math_accuracy as tool


@pytest.mark.skipif(
    np.finfo(np.longdouble).nmant < 63, reason="the reference needs x87 long double (x86-64)"
)
def test_accuracy_against_long_double_on_dense_grids():
    measured = tool.measure(points=200_000)
    assert set(measured) == set(tool.BOUNDS_ULP)
    for name, bound in tool.BOUNDS_ULP.items():
        assert measured[name]["max_ulp"] < bound, (name, measured[name])
