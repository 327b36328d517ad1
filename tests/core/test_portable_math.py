"""portable_math: its edge values, and the same fitness bits whichever SIMD
kernels numpy and OpenBLAS are allowed to use (its accuracy against long
double: tests/lab/test_portable_math_accuracy.py, with the lab's tool)."""

import json
import os
import platform
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from frog_addon.model import portable_math

try:  # numpy 2
    from numpy._core import _multiarray_umath as numpy_simd
except ImportError:  # numpy 1.26
    from numpy.core import _multiarray_umath as numpy_simd

REPO = Path(__file__).resolve().parents[2]


def test_edge_values():
    zeros = np.array([0.0, -0.0, 0.0, -0.0])
    signs = np.array([0.0, 0.0, -0.0, -0.0])
    np.testing.assert_array_equal(portable_math.atan2(zeros, signs), np.arctan2(zeros, signs))
    assert np.signbit(portable_math.atan2(-0.0, 1.0))
    tanh = portable_math.tanh(np.array([np.inf, -np.inf, 1e308, -0.0, np.nan]))
    np.testing.assert_array_equal(tanh[:3], [1.0, -1.0, 1.0])
    assert np.signbit(tanh[3]) and np.isnan(tanh[4])
    sigmoid = portable_math.sigmoid(np.array([-np.inf, -1e308, -800.0, 0.0, 800.0, np.inf]))
    np.testing.assert_array_equal(sigmoid, [0.0, 0.0, 0.0, 0.5, 1.0, 1.0])
    assert portable_math.sigmoid(-700.0) == pytest.approx(np.exp(-700.0), rel=1e-14)
    np.testing.assert_array_equal(portable_math.sin(np.array([0.0, -0.0])), [0.0, -0.0])
    assert portable_math.cos(0.0) == 1.0


def simd_settings() -> dict[str, str]:
    """NPY_DISABLE_CPU_FEATURES values: none; every AVX-512 target; every target
    above numpy's baseline (AVX2, FMA3 and AVX included). numpy 1.26 names its
    targets AVX512F, AVX512_SKX, ...; numpy 2 groups them as X86_V3 / X86_V4."""
    targets = list(numpy_simd.__cpu_dispatch__)
    avx512 = [t for t in targets if "AVX512" in t or t == "X86_V4"]
    return {"default": "", "no AVX-512": " ".join(avx512), "baseline only": " ".join(targets)}


def run_fitness_bits(
    settings: dict[str, dict[str, str]], script: Path = REPO / "tests" / "core" / "fitness_bits.py"
) -> dict[str, dict]:
    """`script` (tests/core/fitness_bits.py) once per environment in `settings`, all at once."""
    processes = {
        name: subprocess.Popen(
            [sys.executable, str(script)],
            env={**os.environ, **variables, "PYTHONPATH": str(REPO)},
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        )
        for name, variables in settings.items()
    }
    runs = {}
    for name, process in processes.items():
        out, err = process.communicate()
        assert process.returncode == 0, f"{name}: {err}"
        runs[name] = json.loads(out)
    return runs


def openblas_kernels_this_cpu_runs() -> list[str]:
    """OPENBLAS_CORETYPE values this CPU can execute: forcing a kernel whose
    instructions the CPU lacks would crash the process."""
    flags = set()
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("flags"):
            flags = set(line.split(":", 1)[1].split())
            break
    kernels = ["Prescott"]  # SSE3: every x86-64 CPU
    if {"avx2", "fma"} <= flags:
        kernels.append("Haswell")
    if {"avx512f", "avx512bw", "avx512dq", "avx512vl"} <= flags:
        kernels.append("SkylakeX")
    return kernels


def test_fitness_and_model_bits_do_not_depend_on_the_openblas_kernel():
    """numpy's dot, matmul and linalg.norm call OpenBLAS, whose kernel is chosen
    by the CPU; with the AVX-512 one the exported model's positions changed in
    the 13th digit, and the evolution with them. The exported paper frog and a
    small evolution give the same bits with every kernel this CPU
    can run (the project runs on Linux x86-64: README)."""
    assert platform.machine() == "x86_64", "OpenBLAS's x86-64 kernels are what this compares"
    kernels = openblas_kernels_this_cpu_runs()
    runs = run_fitness_bits({name: {"OPENBLAS_CORETYPE": name} for name in kernels})
    # each setting took effect: as many kernels in use as were asked for
    assert len({run["openblas_kernel"] for run in runs.values()}) == len(kernels), {
        name: run["openblas_kernel"] for name, run in runs.items()}
    first = runs[kernels[0]]
    for name, run in runs.items():
        for quantity in ("model_xml", "muscle", "skeleton"):
            assert run[quantity] == first[quantity], (name, quantity)
    if "SkylakeX" in runs:
        # numpy's own products do change with the AVX-512 kernel: the comparison
        # above is between kernels that differ, not the same one twice
        assert runs["SkylakeX"]["numpy_matvec"] != runs["Haswell"]["numpy_matvec"]


def test_fitness_bits_do_not_depend_on_numpys_simd_kernels():
    """A small evolution (both modes: evaluation, ESP's mutations) gives the
    same bits with numpy's AVX-512 and AVX2/FMA3 kernels allowed or
    disabled. Each setting is its own process: numpy reads it at import."""
    runs = run_fitness_bits(
        {name: {"NPY_DISABLE_CPU_FEATURES": disabled} for name, disabled in simd_settings().items()}
    )
    default = runs["default"]
    for name, run in runs.items():
        disabled = simd_settings()[name].split()
        # the setting took effect: none of its targets is in use
        assert not set(run["simd_targets_on"]) & set(disabled), (name, run["simd_targets_on"])
        for quantity in ("muscle", "skeleton"):
            assert run[quantity] == default[quantity], (name, quantity)
    if set(default["simd_targets_on"]) & set(simd_settings()["no AVX-512"].split()):
        # on an AVX-512 CPU numpy's own arctan2 does change: the comparison above
        # is between different kernels, not the same ones twice
        assert runs["no AVX-512"]["numpy_arctan2"] != default["numpy_arctan2"]


def test_sin_cos_small_gives_sin_cos_bits():
    quarter = np.pi / 4
    x = np.linspace(-quarter, quarter, 400_001)
    x = x[np.abs(x) * 2 / np.pi <= 0.5]  # where the argument reduction leaves x alone
    edges = np.array([0.0, -0.0, 5e-324, -1e-300, np.nextafter(quarter, 0.0)])
    for grid in (x, edges, x[:, None] * np.ones(3)):
        got, expected = portable_math.sin_cos_small(grid), portable_math.sin_cos(grid)
        for a, b in zip(got, expected, strict=True):
            np.testing.assert_array_equal(a.view(np.int64), b.view(np.int64))
    # one angle beyond the first quadrant: all go through sin_cos's reduction
    wide = np.array([0.1, 2.5, -7.0])
    for a, b in zip(portable_math.sin_cos_small(wide), portable_math.sin_cos(wide), strict=True):
        np.testing.assert_array_equal(a, b)
    with np.errstate(invalid="ignore"):  # sin_cos's NaN -> int cast
        np.testing.assert_array_equal(portable_math.sin_cos_small(np.array([np.nan]))[0], [np.nan])
