"""Does a mujoco.batch.Batch always give a simulation the same bits? (MuJoCo only)

A reproducer for docs/engine.md's one-ulp exception that uses no project code:
an MJCF file (a run folder's model.xml will do), its keyframe, and a
closed-loop control law whose parameters differ per "genome"
(ctrl = clip(a + B sensordata, 0, 1): basic operations only, so the controls
are a function of the simulation alone). Fresh batches of several sizes and
thread counts, in turn, each run genomes 0..n-1 for one episode as the
evaluator does (reset to the keyframe; per control step: write ctrl,
step(nstep=substeps), forward(stage=mjSTAGE_VEL)). Every genome's final qpos
and summed first sensor value must have one set of bits in every batch; the
tool prints, as JSON, each genome's outcomes and where the odd ones occurred.

  python -m lab.batch_bits runs/x/model.xml --rounds 4
  python -m lab.batch_bits model.xml --reuse 1      # one persistent Batch per (size, threads)
  python -m lab.batch_bits model.xml --shift-heap 1  # each Batch at another heap offset
  python -m lab.batch_bits model.xml --reuse 1 --shuffle 1   # genomes change slots

--shift-heap mallocs (and keeps) a block of 1-4095 bytes before each Batch,
so that the batches' buffers start at varied addresses and alignments.
--shuffle runs a random choice of the genomes, in random slots, in each
episode: with --reuse, a slot then runs other genomes before (does what a
persistent batch keeps between episodes matter?), and a genome runs in other
slots and so on other threads.

When a genome's bits differ from its first episode's, the tool reruns the
episode on the same batch (does the difference recur?) and compares that
simulation's model (Batch.get_model) with the MjModel field by field (does
the batch's copy of the model differ?); both go into the report.
"""

import argparse
import collections
import ctypes
import ctypes.util
import hashlib
import json

import mujoco
import numpy as np
from mujoco import batch as mujoco_batch


def episode(batch, keyframe, gains, steps, substeps):
    """Final qpos (n, nq) and summed sensordata[:, 0] (n,) of one closed-loop episode."""
    batch.reset(keyframe=keyframe)
    ctrl, qpos, sensordata = batch.bind("ctrl"), batch.bind("qpos"), batch.bind("sensordata")
    offset, weights = gains  # (n, nu), (n, nu, nsensordata)
    total = np.zeros(offset.shape[0])
    for _ in range(steps):
        raw = offset.copy()
        for s in range(sensordata.shape[1]):  # a fixed-order sum, not a BLAS product
            raw += weights[:, :, s] * sensordata[:, s : s + 1]
        ctrl[:] = np.clip(raw, 0.0, 1.0)
        batch.step(nstep=substeps)
        batch.forward(stage=mujoco.mjtStage.mjSTAGE_VEL)
        total += sensordata[:, 0]
    return qpos.copy(), total


def model_differences(reference: mujoco.MjModel, model: mujoco.MjModel) -> list[str]:
    """Names of the array fields whose bits differ between two models of one MJCF."""
    names = []
    for name in dir(reference):
        value = getattr(reference, name, None)
        if isinstance(value, np.ndarray) and not name.startswith("_"):
            other = getattr(model, name)
            if value.shape != other.shape or value.tobytes() != other.tobytes():
                names.append(name)
    for name in dir(reference.opt):
        value = getattr(reference.opt, name)
        if isinstance(value, (float, int, np.ndarray)) and not name.startswith("_"):
            if np.asarray(value).tobytes() != np.asarray(getattr(model.opt, name)).tobytes():
                names.append(f"opt.{name}")
    return names


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("xml", help="an MJCF file with a keyframe")
    parser.add_argument("--keyframe", default="initial")
    parser.add_argument("--rounds", type=int, default=4, help="passes over sizes x threads")
    parser.add_argument("--steps", type=int, default=200, help="control steps per episode")
    parser.add_argument("--substeps", type=int, default=10)
    parser.add_argument("--sizes", default="1,3,5,10", help="batch sizes, in turn")
    parser.add_argument("--threads", default="1,2", help="thread counts, in turn")
    parser.add_argument("--reuse", type=int, default=0, help="1: one Batch per (size, threads)")
    parser.add_argument("--shift-heap", type=int, default=0, help="1: vary the heap offset")
    parser.add_argument("--shuffle", type=int, default=0, help="1: random genomes and slots")
    args = parser.parse_args()
    libc = ctypes.CDLL(ctypes.util.find_library("c"))
    libc.malloc.restype = ctypes.c_void_p
    shifts = []  # kept, so that the offsets add up
    model = mujoco.MjModel.from_xml_path(args.xml)
    keyframe = model.key(args.keyframe).id
    sizes = [int(s) for s in args.sizes.split(",")]
    threads = [int(t) for t in args.threads.split(",")]
    rng = np.random.default_rng(1)
    offset = rng.uniform(0, 1, (max(sizes), model.nu))
    weights = rng.normal(0, 0.5, (max(sizes), model.nu, model.nsensordata))
    outcomes = collections.defaultdict(collections.Counter)
    where = collections.defaultdict(list)
    first = {}  # genome -> digest of its first episode
    investigated = []
    kept = {}
    for round_ in range(args.rounds):
        for nthread in threads:
            for n in sizes:
                batch = kept.get((n, nthread)) if args.reuse else None
                if batch is None:
                    if args.shift_heap:
                        shifts.append(libc.malloc(int(rng.integers(1, 4096))))
                    batch = mujoco_batch.Batch(model, n, nthread, persistent=True)
                    kept[(n, nthread)] = batch
                chosen = rng.permutation(max(sizes))[:n] if args.shuffle else np.arange(n)
                gains = (offset[chosen], weights[chosen])
                qpos, total = episode(batch, keyframe, gains, args.steps, args.substeps)
                digests = [
                    hashlib.sha256(qpos[slot].tobytes() + total[slot].tobytes()).hexdigest()[:12]
                    for slot in range(n)
                ]
                for genome, digest in zip(chosen.tolist(), digests, strict=True):
                    outcomes[genome][digest] += 1
                    where[(genome, digest)].append(
                        {"round": round_, "threads": nthread, "size": n}
                    )
                    first.setdefault(genome, digest)
                odd = [s for s, d in enumerate(digests) if d != first[int(chosen[s])]]
                if odd:
                    again, total_again = episode(batch, keyframe, gains, args.steps, args.substeps)
                    investigated.append({
                        "round": round_, "threads": nthread, "size": n,
                        "genomes": [int(chosen[s]) for s in odd], "slots": odd,
                        "recurs_on_the_same_batch": [
                            hashlib.sha256(again[s].tobytes() + total_again[s].tobytes())
                            .hexdigest()[:12] == digests[s]
                            for s in odd
                        ],
                        "model_fields_differing": {
                            int(chosen[s]): model_differences(model, batch.get_model(s))
                            for s in odd
                        },
                    })
    genomes = {}
    for genome, counter in sorted(outcomes.items()):
        usual = counter.most_common(1)[0][0]
        odd = {digest: where[(genome, digest)] for digest in counter if digest != usual}
        genomes[genome] = {"episodes": sum(counter.values()), "outcomes": len(counter), "odd": odd}
    odd_episodes = sum(len(v) for g in genomes.values() for v in g["odd"].values())
    print(json.dumps({
        "settings": vars(args), "odd_episodes": odd_episodes, "genomes": genomes,
        "investigated": investigated,
    }))


if __name__ == "__main__":
    main()
