"""How the evaluation's cost grows with the creature and the population.

  nice -n 10 .venv-bpy45/bin/python -m lab.bench_scaling

Creatures are built with the core's model API (model.spec: Body, HingeJoint,
VirtualMuscle, Eye, LightSource) and exported by sim.mjcf like any frog:

- chain: B ellipsoid segments in a row (a caterpillar), segment 0 the head;
  B - 1 hinges alternating yaw and pitch, each crossed by one antagonist
  muscle pair (2 (B - 1) muscles); a tree of depth B - 1;
- star: a flat torso with B - 1 one-segment legs around it, each on a hinge
  crossed by a muscle pair; a tree of depth 1;
- muscles: the chain of 9 segments (8 hinges) with 2 to 64 muscles: pairs on
  the first 1, 2, 4 or all 8 hinges, then 2 and 4 pairs on every hinge.

Series (every point: BatchEvaluator.evaluate, median over --repeats rounds,
all points interleaved in each round; cost = the process's CPU time per
control step per network, on --threads threads (default 1); the wall clock
beside it, which a loaded machine disturbs more):

- bodies: chain and star with B = 2, 4, 8, 16, 32, both control modes,
  --networks random networks;
- muscles: as above, muscle mode;
- population: the paper frog, both modes, 1 to 400 networks.

Networks are random (weights uniform in +-1, 20 hidden units; asymmetric,
one output per actuator, but for the paper frog's population series, which
has the paper's symmetric networks), episodes --episode-steps control steps long (the
size's cost, not a jump, is measured). Beside each point, counted on one
MjData driven by 4 of the point's networks: contacts, constraint rows and
solver iterations per physics step; and how many simulations diverged
(stopped: the cost counts the control steps that ran).
Prints a table per series and the log-log slope between neighbouring
points; --plot writes the log-log figure (matplotlib).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import statistics
import time
from pathlib import Path

import mujoco
import numpy as np

from frog_addon.model import presets
from frog_addon.model.geometry import quat_from_axis_angle
from frog_addon.model.spec import (
    AttachmentPoint,
    Body,
    Eye,
    FrogSpec,
    HingeJoint,
    LightSource,
    VirtualMuscle,
)
from frog_addon.sim import mjcf
from frog_addon.sim.evaluation import BatchEvaluator, default_thread_count
from lab.guards import network_episode

N_HIDDEN = 20
SIZES = (2, 4, 8, 16, 32)
MUSCLE_SERIES = ((1, 1), (2, 1), (4, 1), (8, 1), (8, 2), (8, 4))  # (hinges muscled, pairs each)
POPULATIONS = (1, 4, 16, 64, 100, 400)
SEGMENT_M = 0.06
SEGMENT_RADIUS_M = 0.012
HINGE_RANGE_RAD = (-math.radians(40.0), math.radians(40.0))
MUSCLE_FORCE_N = 10.0
FIGURE = Path(__file__).resolve().parents[1] / "docs" / "figures" / "scaling.png"


def _muscle_pair(name, joint, parent, child, along_parent, along_child, side, pairs):
    """Antagonist muscles across `joint`, on the +side and -side of it:
    from the parent (`along_parent`, unit, from the anchor into the parent)
    to the child; pair k sits a little further out than pair k - 1."""
    anchor = np.asarray(joint.anchor_m)
    muscles = []
    for k in range(pairs):
        offset = 0.005 + 0.0015 * k
        for sign, label in ((1.0, "a"), (-1.0, "b")):
            origin = anchor + (0.02 + 0.002 * k) * along_parent + sign * offset * side
            insertion = anchor + 0.015 * along_child + sign * offset * side
            path = [
                AttachmentPoint(parent, tuple(float(x) for x in origin)),
                AttachmentPoint(child, tuple(float(x) for x in insertion)),
            ]
            elastic_k, viscous_b = presets.muscle_coefficients(path)
            muscles.append(
                VirtualMuscle(
                    name=f"{name}.{k}{label}",
                    side="centre",
                    path=path,
                    elastic_k_per_m=elastic_k,
                    viscous_b_s_per_m=viscous_b,
                    max_force_n=MUSCLE_FORCE_N,
                )
            )
    return muscles


def _eyes_and_light(head: Body, front_m: float) -> tuple[list[Eye], LightSource]:
    x, y, z = head.position_m
    eyes = [
        Eye(
            f"eye.{suffix}",
            side,
            head.name,
            (x + front_m, sign * 0.006, z + 0.006),
            tuple(float(q) for q in quat_from_axis_angle((0.0, 0.0, 1.0), sign * math.radians(30))),
        )
        for suffix, side, sign in (("L", "left", 1.0), ("R", "right", -1.0))
    ]
    return eyes, LightSource((x + 5.0, 0.0, z))


def chain(n_bodies: int, muscled_hinges: int | None = None, pairs: int = 1) -> FrogSpec:
    """A row of `n_bodies` segments, hinges alternating yaw and pitch."""
    bodies = [
        Body(
            f"segment{i}",
            (0.5 * SEGMENT_M, SEGMENT_RADIUS_M, SEGMENT_RADIUS_M),
            (-SEGMENT_M * i, 0.0, SEGMENT_RADIUS_M),
        )
        for i in range(n_bodies)
    ]
    forward = np.array([1.0, 0.0, 0.0])
    joints, muscles = [], []
    muscled = n_bodies - 1 if muscled_hinges is None else muscled_hinges
    for i in range(1, n_bodies):
        axis = (0.0, 0.0, 1.0) if i % 2 else (0.0, 1.0, 0.0)
        joint = HingeJoint(
            name=f"hinge{i}",
            parent=f"segment{i - 1}",
            child=f"segment{i}",
            anchor_m=(-SEGMENT_M * (i - 0.5), 0.0, SEGMENT_RADIUS_M),
            axis=axis,
            range_rad=HINGE_RANGE_RAD,
            stiffness_nm_per_rad=0.02,
            damping_nms_per_rad=0.002,
        )
        joints.append(joint)
        if i <= muscled:
            side = np.cross(np.asarray(axis), forward)
            muscles += _muscle_pair(
                f"muscle{i}", joint, joint.parent, joint.child, forward, -forward, side, pairs
            )
    eyes, light = _eyes_and_light(bodies[0], 0.025)
    return FrogSpec(
        name=f"chain{n_bodies}", bodies=bodies, joints=joints, muscles=muscles, light=light,
        eyes=eyes, head_body=bodies[0].name, symmetric=False,
    )


def star(n_bodies: int) -> FrogSpec:
    """A flat round torso with `n_bodies - 1` legs around it, each on a hinge
    that swings it up and down."""
    legs = n_bodies - 1
    radius = max(0.04, 0.03 * legs / math.pi)  # legs 3 cm apart at the rim, at most
    torso = Body("torso", (radius, radius, 0.015), (0.0, 0.0, 0.03))
    bodies, joints, muscles = [torso], [], []
    for k in range(legs):
        angle = 2 * math.pi * k / legs
        out = np.array([math.cos(angle), math.sin(angle), 0.0])
        hip = np.array([0.0, 0.0, 0.03]) + radius * out
        tilt = math.radians(30.0)  # the leg slopes down to the floor
        direction = math.cos(tilt) * out - math.sin(tilt) * np.array([0.0, 0.0, 1.0])
        centre = hip + 0.5 * SEGMENT_M * direction
        # local x along the leg: turn x to `direction` (yaw, then pitch down)
        yaw = quat_from_axis_angle((0.0, 0.0, 1.0), angle)
        pitch = quat_from_axis_angle(tuple(float(x) for x in np.cross([0, 0, 1], out)), tilt)
        quat = _multiply(pitch, yaw)
        name = f"leg{k}"
        bodies.append(
            Body(name, (0.5 * SEGMENT_M, 0.008, 0.008), tuple(float(x) for x in centre),
                 tuple(float(q) for q in quat))
        )
        axis = np.cross(out, [0.0, 0.0, 1.0])  # horizontal, across the leg
        joint = HingeJoint(
            name=f"hip{k}", parent="torso", child=name, anchor_m=tuple(float(x) for x in hip),
            axis=tuple(float(x) for x in axis), range_rad=HINGE_RANGE_RAD,
            stiffness_nm_per_rad=0.02, damping_nms_per_rad=0.002,
        )
        joints.append(joint)
        side = np.cross(axis, direction)
        muscles += _muscle_pair(f"muscle{k}", joint, "torso", name, -out, direction, side, 1)
    eyes, light = _eyes_and_light(torso, radius)
    return FrogSpec(
        name=f"star{n_bodies}", bodies=bodies, joints=joints, muscles=muscles, light=light,
        eyes=eyes, head_body="torso", symmetric=False,
    )


def _multiply(a, b):
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    )


def with_episode(spec: FrogSpec, steps: int) -> FrogSpec:
    return dataclasses.replace(
        spec, environment=dataclasses.replace(spec.environment, episode_steps=steps)
    )


@dataclasses.dataclass
class Point:
    series: str
    mode: str
    label: str
    bodies: int
    muscles: int
    networks: int
    evaluator: BatchEvaluator
    genomes: np.ndarray
    seconds: list[float] = dataclasses.field(default_factory=list)
    cpu_seconds: list[float] = dataclasses.field(default_factory=list)
    control_steps: int = 0
    diverged: int = 0
    contacts: float = math.nan
    constraint_rows: float = math.nan
    solver_iterations: float = math.nan

    @property
    def cost_us(self) -> float:
        """Median CPU microseconds (all threads) per control step per network
        (control steps of the simulations that ran: a diverged one stops)."""
        return 1e6 * statistics.median(self.cpu_seconds) / self.control_steps

    @property
    def wall_us(self) -> float:
        """The same in wall-clock time."""
        return 1e6 * statistics.median(self.seconds) / self.control_steps


def make_point(series, mode, label, spec, networks, nthread, symmetric=False) -> Point:
    compiled = mjcf.build_model(spec, mode)
    evaluator = BatchEvaluator(compiled, symmetric=symmetric, nthread=nthread)
    shape = evaluator.network_shape(N_HIDDEN)
    rng = np.random.default_rng(len(spec.bodies) * 1000 + networks)
    genomes = rng.uniform(-1.0, 1.0, (networks, N_HIDDEN, shape.genome_length))
    n_bodies = sum(1 for b in spec.bodies if b.welded_to is None)
    return Point(series, mode, label, n_bodies, len(spec.muscles), networks, evaluator, genomes)


PROFILED_NETWORKS = 4


def profile(point: Point) -> None:
    """Counts on one MjData, a few of the point's networks driving it as the
    evaluator does (substeps x mj_step, then mj_forward): contacts,
    constraint rows and solver iterations per physics step."""
    compiled = point.evaluator.compiled
    model, layout, io = compiled.model, compiled.layout, point.evaluator.io
    contacts = rows = iterations = physics_steps = 0
    for genome in point.genomes[:PROFILED_NETWORKS]:
        data = mjcf.initial_data(compiled)
        for _ in network_episode(model, layout, io, genome, data):
            contacts += data.ncon
            rows += data.nefc
            iterations += int(data.solver_niter[0])
            physics_steps += 1
    point.contacts = contacts / physics_steps
    point.constraint_rows = rows / physics_steps
    point.solver_iterations = iterations / physics_steps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument(
        "--threads", type=int, default=1,
        help="simulation threads (default 1: the cost is then the work, without the pool's "
        "spinning and waiting; 0: all cores)",
    )
    parser.add_argument("--networks", type=int, default=32, help="networks per size point")
    parser.add_argument("--episode-steps", type=int, default=40)
    parser.add_argument("--plot", action="store_true", help=f"write {FIGURE}")
    args = parser.parse_args()
    nthread = args.threads or default_thread_count()
    steps = args.episode_steps
    print(
        f"{os.cpu_count()} cores, {nthread} simulation threads, {args.networks} networks per "
        f"size point, {steps} control steps per episode, repeats {args.repeats}, mujoco "
        f"{mujoco.__version__}, load average "
        f"{', '.join(f'{x:.1f}' for x in os.getloadavg())} at the start"
    )
    points: list[Point] = []
    for mode in ("muscle", "skeleton"):
        for kind, build in (("chain", chain), ("star", star)):
            for size in SIZES:
                spec = with_episode(build(size), steps)
                points.append(make_point(f"bodies/{kind}", mode, str(size), spec, args.networks,
                                         nthread))
    for hinges, pairs in MUSCLE_SERIES:
        spec = with_episode(chain(9, hinges, pairs), steps)
        points.append(make_point("muscles/chain9", "muscle", f"{2 * hinges * pairs}", spec,
                                 args.networks, nthread))
    for mode in ("muscle", "skeleton"):
        spec = with_episode(presets.paper_frog(), steps)
        for networks in POPULATIONS:
            points.append(make_point("population/paper", mode, str(networks), spec, networks,
                                     nthread, symmetric=True))
    for _ in range(args.repeats):
        for point in points:
            start, start_cpu = time.perf_counter(), time.process_time()
            result = point.evaluator.evaluate(point.genomes)
            point.seconds.append(time.perf_counter() - start)
            point.cpu_seconds.append(time.process_time() - start_cpu)
            point.control_steps, point.diverged = result.control_steps, result.n_diverged
    for point in points:
        profile(point)
    print(f"load average {', '.join(f'{x:.1f}' for x in os.getloadavg())} at the end")
    report(points)
    if args.plot:
        plot(points, FIGURE)
        print(f"wrote {FIGURE}")


def report(points: list[Point]) -> None:
    series = dict.fromkeys((p.series, p.mode) for p in points)
    for name, mode in series:
        rows = [p for p in points if (p.series, p.mode) == (name, mode)]
        x_of = {"bodies": "bodies", "muscles": "muscles", "population": "networks"}
        x_name = x_of[name.split("/")[0]]
        print(f"\n{name}, {mode} mode: cost per control step per network; slope against {x_name}")
        print(
            "| bodies | muscles | networks | nv | CPU us per step per network | slope | "
            "wall us | contacts | constraint rows | solver iterations | diverged |"
        )
        print("|---" * 11 + "|")
        previous = None
        for p in rows:
            x = getattr(p, x_name)
            slope = "" if previous is None else (
                f"{math.log(p.cost_us / previous[1]) / math.log(x / previous[0]):.2f}"
            )
            print(
                f"| {p.bodies} | {p.muscles} | {p.networks} | {p.evaluator.model.nv} | "
                f"{p.cost_us:.1f} | "
                f"{slope} | {p.wall_us:.1f} | {p.contacts:.1f} | {p.constraint_rows:.1f} | "
                f"{p.solver_iterations:.2f} | {p.diverged} |"
            )
            previous = (x, p.cost_us)


def plot(points: list[Point], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as pyplot
    from matplotlib.ticker import NullFormatter, ScalarFormatter

    figure, axes = pyplot.subplots(1, 3, figsize=(14, 4.4), sharey=True)
    colours = {"muscle": "tab:red", "skeleton": "tab:blue"}
    for axis, prefix, x_name, title in (
        (axes[0], "bodies", "bodies", "bodies (chain: solid, star: dashed)"),
        (axes[1], "muscles", "muscles", "muscles (9-segment chain, muscle mode)"),
        (axes[2], "population", "networks", "networks (paper frog)"),
    ):
        series = dict.fromkeys((p.series, p.mode) for p in points if p.series.startswith(prefix))
        ticks = set()
        for name, mode in series:
            rows = [p for p in points if (p.series, p.mode) == (name, mode)]
            x = [getattr(p, x_name) for p in rows]
            y = [p.cost_us for p in rows]
            ticks.update(x)
            style = "--" if name.endswith("star") else "-"
            axis.loglog(
                x, y, style, marker="o", color=colours[mode], label=f"{name.split('/')[1]}, {mode}"
            )
        if prefix != "population":
            first = min(p.cost_us for p in points if p.series.startswith(prefix))
            low, high = min(ticks), max(ticks)
            axis.loglog([low, high], [first, first * high / low], ":", color="grey",
                        label="proportional")
        axis.set_xticks(sorted(ticks))
        axis.xaxis.set_major_formatter(ScalarFormatter())
        axis.xaxis.set_minor_formatter(NullFormatter())
        axis.set_xlabel(title)
        axis.grid(True, which="both", alpha=0.3)
        axis.legend(fontsize=8)
    axes[0].set_ylabel("CPU us per control step per network")
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=110)


if __name__ == "__main__":
    main()
