"""Small models and comparisons shared by the core tests."""

import numpy as np

from frog_addon.evolve.run import EvolutionRun
from frog_addon.evolve.run_settings import RunSettings
from frog_addon.model import presets
from frog_addon.model.spec import (
    AttachmentPoint,
    Body,
    Eye,
    FrogSpec,
    HingeJoint,
    LightSource,
    VirtualMuscle,
)


def short_frog(steps=30):
    """The paper frog with short episodes, for tests that run evolutions."""
    spec = presets.paper_frog()
    spec.environment.episode_steps = steps
    return spec


def replayed_run(folder, settings, generations):
    """A run of the short frog (5 steps) `generations` into its settings', on
    one thread, its best replayed: its folder."""
    run = EvolutionRun.create(folder, short_frog(steps=5), settings, nthread=1)
    run.run(max_generations=generations)
    run.replay_best()
    return run.folder


def small_run(**changes) -> RunSettings:
    """A skeleton run small enough for a test (4 hidden neurons, 4 per
    subpopulation, a burst after 2 stagnant generations); `changes` set the
    rest (its generations, seed, trials)."""
    return RunSettings(mode="skeleton", n_hidden=4, subpop_size=4, stagnation_generations=2,
                       **changes)


def straight_arm(wraps=()):
    """Two bodies and a hinge (range +-2 rad about y) with one straight
    two-point muscle across it: its moment arm changes sign in the range,
    unless `wraps` holds a wrapping cylinder that keeps it on one side."""
    return FrogSpec(
        name="arm",
        bodies=[
            Body("upper", (0.05, 0.01, 0.01), (0.0, 0.0, 0.1)),
            Body("lower", (0.05, 0.01, 0.01), (0.1, 0.0, 0.1)),
        ],
        joints=[HingeJoint("elbow", "upper", "lower", (0.05, 0, 0.1), (0, 1, 0), (-2.0, 2.0))],
        muscles=[
            VirtualMuscle(
                "biceps", "centre",
                [
                    AttachmentPoint("upper", (-0.03, 0, 0.115)),
                    AttachmentPoint("lower", (0.08, 0, 0.115)),
                ],
                elastic_k_per_m=10.0, viscous_b_s_per_m=0.5, max_force_n=20.0, wraps=list(wraps),
            )
        ],
        light=LightSource((5.0, 0.0, 0.1)),
        eyes=[
            Eye("eye.L", "left", "upper", (0.0, 0.01, 0.11)),
            Eye("eye.R", "right", "upper", (0.0, -0.01, 0.11)),
        ],
        head_body="upper",
        symmetric=False,
    )


def comparable(history):
    """A run's history without its wall times, which no two runs share."""
    return [{k: v for k, v in entry.items() if k != "seconds"} for entry in history]


def assert_same_run(a, b):
    """Two EvolutionRuns ended in the same state, bit for bit."""
    assert comparable(a.history) == comparable(b.history)
    meta_a, arrays_a = a.optimizer.state_dict()
    meta_b, arrays_b = b.optimizer.state_dict()
    assert meta_a == meta_b
    for name in arrays_a:
        np.testing.assert_array_equal(arrays_a[name], arrays_b[name])
