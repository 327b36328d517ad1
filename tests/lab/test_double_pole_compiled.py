"""The compiled step of the double pole's episode pool (lab/double_pole_compiled.py)
against numpy's step and portable_math, bit for bit."""

import json
from pathlib import Path

import numpy as np
import pytest

from frog_addon.model import portable_math
from lab import double_pole as dp
from lab import double_pole_compiled as compiled


def bits(values):
    return np.asarray(values, dtype=np.float64).view(np.int64)


def test_compiled_sine_cosine_and_sigmoid_have_portable_maths_bits():
    rng = np.random.default_rng(5)
    angles = np.concatenate([
        rng.uniform(-0.8, 0.8, 3000),  # around the first quadrant's edge, pi/4
        rng.uniform(-40.0, 40.0, 3000),  # every quadrant, both signs
        [0.0, -0.0, np.pi / 4, -np.pi / 4, np.pi / 2, 3 * np.pi / 2, 1e5],
    ])
    sine, cosine = portable_math.sin_cos(angles)
    pairs = np.array([compiled._sin_cos(float(x)) for x in angles])
    np.testing.assert_array_equal(bits(pairs[:, 0]), bits(sine))
    np.testing.assert_array_equal(bits(pairs[:, 1]), bits(cosine))

    inputs = np.concatenate([
        rng.normal(0.0, 5.0, 3000), rng.uniform(-900.0, 900.0, 1000),
        [0.0, -0.0, 745.0, -745.0, 800.0, -801.0, np.inf, -np.inf],
    ])
    np.testing.assert_array_equal(
        bits([compiled._sigmoid(float(x)) for x in inputs]), bits(portable_math.sigmoid(inputs))
    )
    assert np.isnan(compiled._sigmoid(np.nan)) and np.isnan(portable_math.sigmoid(np.nan))


def balancer():
    path = Path(__file__).parents[1] / "fixtures" / "double_pole_balancer.json"
    return np.array(json.loads(path.read_text())["genome"])


@pytest.mark.parametrize(
    ("task", "network"),
    [(dp.NEAT, "elman"), (dp.COSYNE11, "elman"), (dp.NEAT, "fully-recurrent"),
     (dp.COSYNE11, "fully-recurrent"), (dp.ESP3, "fully-recurrent-2")],
)
def test_the_compiled_step_equals_the_numpy_step_bit_for_bit(task, network):
    """Two pools given the same requests at the same steps, one stepped by
    numpy and one compiled: after every step the same state, hidden units,
    damping window, counts and ended requests, to the bit."""
    rng = np.random.default_rng(7)
    champion = balancer() if network == "elman" else balancer()[:, :-1]
    long = 2000 if task is dp.NEAT and network == "elman" else 400
    # Long episodes: the champion from the 625 starts, near copies of it
    # (some hold, some fall late); short ones: random networks, narrower ones
    # padded; requests join while others run.
    requests = [
        (0, lambda: (np.broadcast_to(champion, (625, *champion.shape)), 1000,
                     dp.generalisation_starts())),
        (0, lambda: (champion + rng.normal(0, 0.05, (60, *champion.shape)), long, None)),
        (5, lambda: (rng.uniform(-6, 6, (40, 3, 4 + 3 + (network == "elman"))), 300, None)),
        (150, lambda: (champion + rng.normal(0, 0.2, (30, *champion.shape)), 500, None)),
        (9, lambda: (rng.normal(0, 0.01, (20, *champion.shape)), 300, None)),  # a passive fall
    ]
    numpy_pool = dp.EpisodePool(task, network, compiled=False)
    compiled_pool = dp.EpisodePool(task, network, compiled=True)
    submitted = {}
    step = 0
    while len(submitted) < len(requests) or numpy_pool.busy or compiled_pool.busy:
        for number, (at, make) in enumerate(requests):
            if at == step and number not in submitted:
                genomes, max_steps, starts = make()
                submitted[number] = (
                    numpy_pool.submit(genomes, max_steps, starts),
                    compiled_pool.submit(genomes, max_steps, starts),
                )
        numpy_pool.step()
        compiled_pool.step()
        step += 1
        live = numpy_pool.live[: numpy_pool.used]
        np.testing.assert_array_equal(live, compiled_pool.live[: compiled_pool.used])
        for name in ("state", "hidden"):
            np.testing.assert_array_equal(
                bits(getattr(numpy_pool, name)[:, : numpy_pool.used][:, live]),
                bits(getattr(compiled_pool, name)[:, : compiled_pool.used][:, live]),
            )
        np.testing.assert_array_equal(
            bits(numpy_pool.recent[: numpy_pool.used][live]),
            bits(compiled_pool.recent[: compiled_pool.used][live]),
        )
        assert numpy_pool.finished == compiled_pool.finished
        assert numpy_pool.slot_steps == compiled_pool.slot_steps
    results = []
    for numpy_request, compiled_request in submitted.values():
        steps, jiggle = numpy_pool.pop(numpy_request)
        np.testing.assert_array_equal(steps, compiled_pool.pop(compiled_request)[0])
        results.append(steps)
    # The episodes were long and varied: under the task and network it was
    # found on, the champion holds from some starts and falls late from others.
    if task is dp.NEAT and network == "elman":
        held = [int((results[0] == 1000).sum()), int((results[1] == long).sum())]
        assert all(count > 0 for count in held), held
        assert sum(int(((s > 100) & (s < 1000)).sum()) for s in results) > 10
        assert step >= long
    else:
        assert max(int(s.max()) for s in results) > 20
