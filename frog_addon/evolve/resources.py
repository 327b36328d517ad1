"""Whether this machine can hold a run: its threads and a lower estimate of
its memory, checked before anything is made (ResourceError says what to lower).

  check_resources(settings, shape, compiled, nthread)
"""

from __future__ import annotations

import math
import os

from ..optimize.cosyne import CosyneSettings
from ..optimize.esp import EspSettings
from .run_settings import RunSettings


class ResourceError(ValueError):
    """Settings that need more memory or threads than this machine has; the
    message says how much and what to lower. Raised before anything is made."""


# More simulation threads than this many per core only slow a run down (and
# an absurd count fails in MuJoCo's thread pool).
MAX_THREADS_PER_CORE = 4
# Bytes one simulation of the batch evaluator holds besides MuJoCo's arena
# (which is reserved, and only touched as contacts need it): mjData's
# arrays, a little more than the model's own size (mj_sizeModel).
_SIMULATION_BYTES_PER_MODEL_BYTE = 1.5


def physical_memory_bytes() -> int | None:
    """This machine's memory (None where the OS does not say)."""
    try:
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, ValueError, OSError):
        return None


def _gib(count: float) -> str:
    return f"{count / 2**30:.3g} GiB"


def estimated_memory_bytes(settings: RunSettings, shape, compiled) -> int:
    """A lower estimate of the memory a run of `settings` on `compiled` takes
    at its largest: the algorithm's population, one generation's genomes and
    simulations, the replay's frames. Python integers: no value overflows."""
    import mujoco

    length = shape.genome_length
    hidden = settings.n_hidden
    if settings.algorithm == "esp":
        esp = EspSettings(hidden, max(length, 2), **settings._esp_options())
        networks = esp.networks_per_generation
        population = hidden * esp.neurons_evaluated * length
        extra = 0
    elif settings.algorithm == "cosyne":
        networks = CosyneSettings(hidden, length).networks_per_generation
        population = networks * hidden * length
        extra = 0
    else:  # CMA-ES: a covariance matrix of the whole genome, and its eigenbasis
        dimension = hidden * length
        networks = 4 + int(3 * math.log(max(dimension, 1)))  # pycma's default population
        population = networks * dimension
        extra = 3 * dimension * dimension * 8
    simulation = int(_SIMULATION_BYTES_PER_MODEL_BYTE * mujoco.mj_sizeModel(compiled.model))
    layout = compiled.layout
    frame_values = (7 * len(layout.body_ids) + len(layout.joint_names) + 3 * compiled.model.nu
                    + len(layout.foot_geom_ids) + 4)
    return (8 * (population + 2 * networks * hidden * length) + networks * simulation + extra
            + 8 * (layout.episode_steps + 1) * frame_values)


def check_resources(settings: RunSettings, shape, compiled, nthread: int) -> None:
    """ResourceError when the run would need more threads or memory than this
    machine has (see estimated_memory_bytes), naming the options to lower."""
    cores = os.cpu_count() or 1
    if nthread > MAX_THREADS_PER_CORE * cores:
        raise ResourceError(
            f"--threads {nthread}: more than {MAX_THREADS_PER_CORE} threads per core of this "
            f"machine's {cores}; give 0 (all cores) or at most {MAX_THREADS_PER_CORE * cores}"
        )
    memory = physical_memory_bytes()
    needed = estimated_memory_bytes(settings, shape, compiled)
    if memory is not None and needed > memory:
        esp = settings.algorithm == "esp"
        sizes = (f", {settings.subpop_size} per subpopulation, {settings.trials_per_neuron} "
                 "trials" if esp else "")
        raise ResourceError(
            f"the run needs at least {_gib(needed)} of memory ({settings.algorithm} with "
            f"{settings.n_hidden} hidden neurons{sizes}; episodes of "
            f"{compiled.layout.episode_steps} steps), more than this machine's {_gib(memory)}; "
            f"lower {'--hidden, --subpop-size or --trials' if esp else '--hidden'} (or the "
            "episode's steps)"
        )
