"""portable_math's errors in ulps against x87 long double, over dense grids.

  python -m lab.portable_math_accuracy [--points 1000000]

For each function: the largest error in units of the last place of the
correctly rounded result, where it occurs, and the share of results that are
correctly rounded; numpy's own function beside it for scale. Needs an x86-64
long double (64-bit mantissa, whose libm reference is ~2**-11 ulp accurate).
tests/lab/test_portable_math_accuracy.py checks the bounds in BOUNDS_ULP on coarser grids.
"""

import argparse
import sys

import numpy as np

from frog_addon.model import portable_math

LONG = np.longdouble
BOUNDS_ULP = {"tanh": 2.5, "sigmoid": 2.5, "atan2": 2.0, "sin": 2.0, "cos": 2.0, "tan": 3.0}


def _sigmoid(x):
    return 1 / (1 + np.exp(-x))


def cases(points: int) -> dict:
    """name -> (portable function, numpy function, inputs); `points` sets the grids' density."""
    rng = np.random.default_rng(0)
    tiny_to_large = np.geomspace(1e-300, 30, points // 10)
    wide = np.concatenate([np.linspace(-30, 30, points + 1), tiny_to_large])
    wide = np.concatenate([wide, -wide])
    y, x = rng.uniform(-10, 10, (2, points))
    circle = np.linspace(0, 2 * np.pi, points + 1)
    plane = (np.concatenate([y, np.sin(circle)]), np.concatenate([x, np.cos(circle)]))
    angles = np.concatenate([np.linspace(-10, 10, points + 1), np.linspace(-1e5, 1e5, points // 2)])
    # tan's arguments in variation.bounded_cauchy: pi * (u - 0.5), u in [0, 1)
    cauchy = np.pi * (np.linspace(0, 1, points + 1)[:-1] - 0.5)
    return {
        "tanh": (portable_math.tanh, np.tanh, (wide,)),
        "sigmoid": (portable_math.sigmoid, _sigmoid, (wide,)),
        "atan2": (portable_math.atan2, np.arctan2, plane),
        "sin": (portable_math.sin, np.sin, (angles,)),
        "cos": (portable_math.cos, np.cos, (angles,)),
        "tan": (portable_math.tan, np.tan, (np.concatenate([angles, cauchy]),)),
    }


def errors_ulp(got: np.ndarray, exact: np.ndarray) -> np.ndarray:
    """Errors in units of the last place of the correctly rounded value."""
    spacing = np.spacing(np.abs(exact.astype(np.float64))).astype(LONG)
    return np.abs(got.astype(LONG) - exact) / spacing


def measure(points: int) -> dict:
    """name -> {max_ulp, at, correctly_rounded, numpy_max_ulp}."""
    results = {}
    for name, (portable, numpy_function, inputs) in cases(points).items():
        exact = numpy_function(*(a.astype(LONG) for a in inputs))
        errors = errors_ulp(portable(*inputs), exact)
        worst = int(np.argmax(errors))
        results[name] = {
            "max_ulp": float(errors[worst]),
            "at": tuple(float(a[worst]) for a in inputs),
            "correctly_rounded": float(np.mean(portable(*inputs) == exact.astype(np.float64))),
            "numpy_max_ulp": float(np.max(errors_ulp(numpy_function(*inputs), exact))),
        }
    return results


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=1_000_000)
    args = parser.parse_args()
    if np.finfo(LONG).nmant < 63:
        sys.exit("error: this needs an x86-64 long double (64-bit mantissa) as the reference")
    print("| function | max error, ulp | at | correctly rounded | numpy's max error, ulp |")
    print("|---|---|---|---|---|")
    for name, r in measure(args.points).items():
        at = ", ".join(f"{a:.6g}" for a in r["at"])
        print(
            f"| {name} | {r['max_ulp']:.2f} | {at} | {100 * r['correctly_rounded']:.1f} % "
            f"| {r['numpy_max_ulp']:.2f} |"
        )


if __name__ == "__main__":
    main()
