"""Digests of evaluations and short runs, to show that a change to the
evaluation leaves every bit as it was: run it at two commits and compare.

  git stash; python -m lab.evaluation_digests > before.txt; git stash pop
  python -m lab.evaluation_digests > after.txt; diff before.txt after.txt

One line per case: the paper frog in both modes, symmetric networks or not,
on 1 and 2 threads, 5, 17 and 100 random networks (fitness and the final
qpos of every simulation); then a 3-generation run per mode (seed 7) on
--threads threads: per generation, the checkpoint's arrays, the ESP state
and the history entry (its timing left out) and the best fitness's bits.
Within one output, the 1- and 2-thread lines of a case must agree too.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import tempfile

import numpy as np

from frog_addon.evolve.run import EvolutionRun
from frog_addon.evolve.run_folder import CHECKPOINT_FILE
from frog_addon.evolve.run_settings import RunSettings
from frog_addon.model import presets
from frog_addon.sim import mjcf
from frog_addon.sim.evaluation import BatchEvaluator

CASES = ((1, 17, 1.0), (2, 17, 1.0), (2, 5, 6.0), (2, 100, 3.0))  # threads, networks, weights


def digest(*arrays: np.ndarray) -> str:
    data = b"".join(np.ascontiguousarray(a).tobytes() for a in arrays)
    return hashlib.sha256(data).hexdigest()[:16]


def evaluation_lines(rounds: int):
    modes = ("muscle", "skeleton")
    compiled = {mode: mjcf.build_model(presets.paper_frog(), mode) for mode in modes}
    for r in range(rounds):
        for mode in ("muscle", "skeleton"):
            for symmetric in (False, True):
                for nthread, n, scale in CASES:
                    evaluator = BatchEvaluator(compiled[mode], symmetric, nthread)
                    length = evaluator.network_shape(20).genome_length
                    genomes = np.random.default_rng(1000 * r + n).uniform(
                        -scale, scale, (n, 20, length)
                    )
                    result = evaluator.evaluate(genomes)
                    qpos = evaluator.batch_for(n).bind("qpos")
                    yield (
                        f"evaluation round {r} {mode} symmetric={symmetric} threads={nthread} "
                        f"networks={n} diverged={result.n_diverged} "
                        f"{digest(result.fitness, qpos)}"
                    )


def run_lines(nthread: int, generations: int = 3):
    for mode in ("muscle", "skeleton"):
        with tempfile.TemporaryDirectory() as folder:
            path = os.path.join(folder, "run")
            settings = RunSettings(mode=mode, generations=generations, seed=7)
            run = EvolutionRun.create(path, presets.paper_frog(), settings, nthread=nthread)
            for _ in range(generations):
                run.run(max_generations=1)
                with open(os.path.join(path, CHECKPOINT_FILE), encoding="utf-8") as stream:
                    document = json.load(stream)
                with np.load(os.path.join(path, document["arrays"]), allow_pickle=False) as arrays:
                    arrays_digest = digest(*(arrays[k] for k in sorted(arrays.files)))
                entry = {k: v for k, v in document["history"][-1].items() if k != "seconds"}
                state = hashlib.sha256(
                    json.dumps(document["optimizer"], sort_keys=True).encode()
                ).hexdigest()[:16]
                yield (
                    f"run {mode} generation {entry['generation'] + 1} arrays {arrays_digest} "
                    f"state {state} best {float(run.best_fitness).hex()} history "
                    f"{json.dumps(entry, sort_keys=True)}"
                )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=1, help="rounds of evaluation cases")
    parser.add_argument("--threads", type=int, default=2, help="threads of the runs")
    args = parser.parse_args()
    for line in evaluation_lines(args.rounds):
        print(line, flush=True)
    for line in run_lines(args.threads):
        print(line, flush=True)


if __name__ == "__main__":
    main()
