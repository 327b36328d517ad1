"""Prints, as JSON, the exact bits of the double pole's states after a few
hundred actions of random networks, and which numpy SIMD targets and which
OpenBLAS kernel this process uses (tests/core/fitness_bits.py's, for the
frog). Run as a script by test_double_pole_bits.py, once per setting:

  python tests/lab/double_pole_bits.py
"""

import json
import sys
from pathlib import Path

import numpy as np

from frog_addon.sim.controller import ElmanNetworks, NetworkShape
from lab import double_pole

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "core"))
from fitness_bits import numpy_simd, openblas_kernel  # noqa: E402

DOUBLE_POLE_ACTIONS = 300


def double_pole_state_bits() -> list[str]:
    """The double pole's states after a few hundred actions of 3 random networks."""
    shape = NetworkShape(double_pole.NETWORK_INPUTS, 5, 1)
    genomes = np.random.default_rng(5).uniform(-3, 3, (3, 5, shape.genome_length))
    networks = ElmanNetworks.from_neuron_genomes(shape, genomes, "sigmoid")
    networks.reset()
    state = double_pole.initial_state(3)  # (6, 3)
    for _ in range(DOUBLE_POLE_ACTIONS):
        action = networks.step(double_pole.network_inputs(state).T)[:, 0]
        state = double_pole.apply_action(state, action)
    return [float(v).hex() for v in state.T.ravel()]


if __name__ == "__main__":
    print(
        json.dumps(
            {
                "simd_targets_on": [
                    t for t in numpy_simd.__cpu_dispatch__ if numpy_simd.__cpu_features__.get(t)
                ],
                "openblas_kernel": openblas_kernel(),
                "double_pole": double_pole_state_bits(),
            }
        )
    )
