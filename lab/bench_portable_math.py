"""The cost of portable_math against numpy's CPU-dependent kernels, side by side.

  python -m lab.bench_portable_math [--repeats 5] [--networks 100]

Prints (1) microseconds per call at the shapes of one control step of a
paper-scale generation (100 networks of 20 hidden units), numpy vs portable,
and (2) one generation's evaluation (muscle mode) with the controller's and
the light angles' functions swapped for numpy's, alternating, medians.
"""

import argparse
import statistics
import time

import numpy as np

from frog_addon.model import portable_math, presets
from frog_addon.sim import controller, evaluation, mjcf


def numpy_sigmoid(x):
    return 0.5 * (1.0 + np.tanh(0.5 * x))


def numpy_light_angles(p):
    return np.stack(
        [np.arctan2(p[..., 1], p[..., 0]), np.arctan2(p[..., 2], np.hypot(p[..., 0], p[..., 1]))],
        axis=-1,
    )


def per_call_us(function, *args, repeats: int) -> float:
    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(200):
            function(*args)
        samples.append((time.perf_counter() - start) / 200 * 1e6)
    return statistics.median(samples)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--networks", type=int, default=100)
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    n = args.networks
    hidden, outputs = rng.normal(0, 4, (n, 20)), rng.normal(0, 4, (n, 11))
    eyes = rng.normal(0, 1, (n, 2, 3))
    rows = [
        ("sigmoid, hidden layer", numpy_sigmoid, portable_math.sigmoid, hidden),
        ("sigmoid, 11 muscle outputs", numpy_sigmoid, portable_math.sigmoid, outputs),
        ("tanh, 11 servo outputs", np.tanh, portable_math.tanh, outputs),
        ("light angles, both eyes", numpy_light_angles, mjcf.light_angles, eyes),
    ]
    print(f"(1) per call, {n} networks, median of {args.repeats} x 200 calls, microseconds")
    print(f"{'':28} {'numpy':>8} {'portable':>9} {'ratio':>6}")
    extra_us = {}
    for name, fast, portable, x in rows:
        a = per_call_us(fast, x, repeats=args.repeats)
        b = per_call_us(portable, x, repeats=args.repeats)
        extra_us[name] = b - a
        print(f"{name:28} {a:8.1f} {b:9.1f} {b / a:6.2f}")
    # a muscle control step: the hidden and the output sigmoid, both eyes' angles
    muscle_step_extra_us = sum(v for k, v in extra_us.items() if not k.startswith("tanh"))

    compiled = mjcf.build_model(presets.paper_frog(), "muscle")
    evaluator = evaluation.BatchEvaluator(compiled, nthread=0)
    shape = evaluator.network_shape(20)
    genomes = rng.uniform(-6, 6, (n, 20, shape.genome_length))
    variants = {
        "numpy": (numpy_sigmoid, np.tanh, numpy_light_angles),
        "portable": (portable_math.sigmoid, portable_math.tanh, mjcf.light_angles),
    }
    times = {name: [] for name in variants}
    for _ in range(args.repeats):
        for name, (sigmoid, tanh, light_angles) in variants.items():
            controller.sigmoid, controller.tanh = sigmoid, tanh
            evaluation.light_angles = light_angles
            start = time.perf_counter()
            evaluator.evaluate(genomes)
            times[name].append(time.perf_counter() - start)
    numpy_s, portable_s = (statistics.median(times[name]) for name in variants)
    print(
        f"(2) one generation, {n} networks, muscle mode, {evaluator.description}, median of "
        f"{args.repeats}: numpy {numpy_s:.3f} s, portable {portable_s:.3f} s, "
        f"ratio {portable_s / numpy_s:.3f}"
    )
    step_us = numpy_s / compiled.layout.episode_steps * 1e6
    print(
        f"(3) (1)'s extra time per muscle control step, {muscle_step_extra_us:.0f} us, is "
        f"{100 * muscle_step_extra_us / step_us:.2f} % of a control step of (2) ({step_us:.0f} us)"
    )


if __name__ == "__main__":
    main()
