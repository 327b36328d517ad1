"""The double pole's states have the same bits whichever OpenBLAS kernel and
numpy SIMD kernels the process may use (portable_math's sine and cosine, the
Elman networks): tests/lab/double_pole_bits.py once per setting, the settings
those of tests/core/test_portable_math.py for the frog."""

import platform
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().with_name("double_pole_bits.py")
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "core"))
from test_portable_math import (  # noqa: E402
    openblas_kernels_this_cpu_runs,
    run_fitness_bits,
    simd_settings,
)


def test_double_pole_bits_do_not_depend_on_the_openblas_kernel():
    assert platform.machine() == "x86_64", "OpenBLAS's x86-64 kernels are what this compares"
    kernels = openblas_kernels_this_cpu_runs()
    runs = run_fitness_bits({name: {"OPENBLAS_CORETYPE": name} for name in kernels}, SCRIPT)
    assert len({run["openblas_kernel"] for run in runs.values()}) == len(kernels)
    first = runs[kernels[0]]["double_pole"]
    assert all(run["double_pole"] == first for run in runs.values())


def test_double_pole_bits_do_not_depend_on_numpys_simd_kernels():
    settings = simd_settings()
    runs = run_fitness_bits(
        {name: {"NPY_DISABLE_CPU_FEATURES": disabled} for name, disabled in settings.items()},
        SCRIPT,
    )
    for name, run in runs.items():
        assert not set(run["simd_targets_on"]) & set(settings[name].split()), name
        assert run["double_pole"] == runs["default"]["double_pole"], name
