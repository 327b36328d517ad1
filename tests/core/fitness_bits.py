"""Prints, as JSON, the exact bits of a small evolution's fitnesses and of the
exported paper frog's MJCF, and which numpy SIMD targets and which OpenBLAS
kernel this process uses.

Run as a script by test_portable_math.py, once per NPY_DISABLE_CPU_FEATURES or
OPENBLAS_CORETYPE setting (both are read at import, so each setting needs its
own process):

  python tests/core/fitness_bits.py
"""

import ctypes
import hashlib
import json
from pathlib import Path

import numpy as np

from frog_addon.model import presets
from frog_addon.optimize.esp import Esp, EspSettings
from frog_addon.sim import mjcf
from frog_addon.sim.evaluation import BatchEvaluator

try:  # numpy 2
    from numpy._core import _multiarray_umath as numpy_simd
except ImportError:  # numpy 1.26
    from numpy.core import _multiarray_umath as numpy_simd

GENERATIONS = 2
N_HIDDEN = 4


def evolution_fitness_bits(mode: str) -> list[str]:
    """Two ESP generations of 4 networks on the paper frog: every fitness as hex."""
    evaluator = BatchEvaluator(mjcf.build_model(presets.paper_frog(), mode), nthread=1)
    shape = evaluator.network_shape(N_HIDDEN)
    settings = EspSettings(N_HIDDEN, shape.genome_length, subpop_size=4, trials_per_neuron=1)
    esp = Esp(settings, seed=3)
    bits = []
    for _ in range(GENERATIONS):
        fitness = evaluator.evaluate(esp.ask().genomes).fitness
        esp.tell(fitness)
        bits += [float(f).hex() for f in fitness]
    return bits


def numpy_arctan2_digest() -> str:
    """numpy's own arctan2 on a grid: shows whether the setting changed numpy's kernels."""
    x = np.linspace(-20.0, 20.0, 100_001)
    return hashlib.sha256(np.arctan2(x, x[::-1] + 0.1).tobytes()).hexdigest()


def exported_model_digests() -> dict[str, str]:
    """sha256 of the paper frog's MJCF text per mode: its numbers are printed
    to 12 significant digits, so a last-bit difference in the geometry shows."""
    return {
        mode: hashlib.sha256(mjcf.build_model(presets.paper_frog(), mode).xml.encode()).hexdigest()
        for mode in ("muscle", "skeleton")
    }


def numpy_matvec_digest() -> str:
    """numpy's own (BLAS) 3x3 matrix-vector products: shows whether the
    OpenBLAS kernel changed numpy's bits."""
    rng = np.random.default_rng(11)
    matrices, vectors = rng.normal(size=(2000, 3, 3)), rng.normal(size=(2000, 3))
    products = np.array([m.T @ v for m, v in zip(matrices, vectors, strict=True)])
    return hashlib.sha256(products.tobytes()).hexdigest()


def openblas_kernel() -> str | None:
    """The kernel numpy's bundled OpenBLAS chose (or was told by OPENBLAS_CORETYPE)."""
    libraries = Path(np.__file__).parent.parent / "numpy.libs"
    for library in sorted(libraries.glob("lib*openblas*.so*")):
        handle = ctypes.CDLL(str(library))
        for symbol in ("scipy_openblas_get_corename64_", "openblas_get_corename64_",
                       "openblas_get_corename"):
            if hasattr(handle, symbol):
                function = getattr(handle, symbol)
                function.restype = ctypes.c_char_p
                return function().decode()
    return None


if __name__ == "__main__":
    print(
        json.dumps(
            {
                "simd_targets_on": [
                    t for t in numpy_simd.__cpu_dispatch__ if numpy_simd.__cpu_features__.get(t)
                ],
                "simd_targets": list(numpy_simd.__cpu_dispatch__),
                "numpy_arctan2": numpy_arctan2_digest(),
                "openblas_kernel": openblas_kernel(),
                "numpy_matvec": numpy_matvec_digest(),
                "model_xml": exported_model_digests(),
                "muscle": evolution_fitness_bits("muscle"),
                "skeleton": evolution_fitness_bits("skeleton"),
            }
        )
    )
