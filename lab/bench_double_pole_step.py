"""The double pole's episode step, numpy against compiled (numba), side by side.

  python -m lab.bench_double_pole_step [--repeats 5] [--steps 200]

Per pool width (1 episode, as a champion's 100,000-step test; 15, a CMA-ES
generation; 625, a generalisation test; 10,000, many runs together), the
CPU microseconds of one pool step with each implementation (this
process's CPU time, so that what else runs on a shared machine is not
counted as the step's) and their ratio, medians of alternating repeats in
one process. The episodes are a balancing
network's (tests/fixtures/double_pole_balancer.json) from the 625
generalisation starts, cycled to the width, so that they stay alive; the two
steps give the same bits (tests/lab/test_double_pole_compiled.py), which the
bench checks again on its own episodes.
"""

import argparse
import json
import statistics
import time
from pathlib import Path

import numpy as np

from lab import double_pole as dp

WIDTHS = (1, 15, 625, 10_000)
BALANCER = Path(__file__).parents[1] / "tests" / "fixtures" / "double_pole_balancer.json"


def pool_of(width: int, compiled: bool) -> dp.EpisodePool:
    genome = np.array(json.loads(BALANCER.read_text())["genome"])
    starts = dp.generalisation_starts()[:, np.arange(width) % 625]
    pool = dp.EpisodePool(compiled=compiled)
    pool.submit(np.broadcast_to(genome, (width, *genome.shape)), dp.SOLVED_STEPS, starts)
    return pool


def per_step_us(pool: dp.EpisodePool, steps: int) -> float:
    start = time.process_time()
    for _ in range(steps):
        pool.step()
    return (time.process_time() - start) / steps * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--steps", type=int, default=200, help="pool steps per repeat")
    args = parser.parse_args()
    pool_of(1, compiled=True).step()  # compile (or load numba's cache) before timing
    print(f"CPU microseconds per pool step, median of {args.repeats} alternating repeats "
          f"of {args.steps} steps")
    print(f"{'episodes':>9} {'numpy':>10} {'compiled':>10} {'ratio':>7}")
    for width in WIDTHS:
        pools = {compiled: pool_of(width, compiled) for compiled in (False, True)}
        samples = {False: [], True: []}
        for _ in range(args.repeats):
            for compiled in (False, True):
                samples[compiled].append(per_step_us(pools[compiled], args.steps))
        live = pools[False].live[: pools[False].used]
        for name in ("state", "hidden"):
            same = np.array_equal(
                getattr(pools[False], name)[:, : pools[False].used][:, live],
                getattr(pools[True], name)[:, : pools[True].used][:, live],
            )
            if not same:
                raise SystemExit(f"error: the two steps' {name} differ at width {width}: a bug")
        numpy_us, compiled_us = (statistics.median(samples[c]) for c in (False, True))
        ratio = numpy_us / compiled_us
        print(f"{width:>9,} {numpy_us:>10,.1f} {compiled_us:>10,.1f} {ratio:>7.1f}")


if __name__ == "__main__":
    main()
