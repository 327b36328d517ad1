"""How strong a muscle may be before the simulation breaks: the paper frog with
every muscle's U scaled to `k` times the creature's weight (its actuator's
gain and force range scaled, which is what a larger U writes: the law is
linear in U, and validation is not asked), driven by random
bang-bang activations (a new random on/off per muscle every control step), on
the shipped physics. Per k: how many of the episodes diverged (a non-finite
state or a MuJoCo warning, as the evaluator counts them) and the fastest the
head moved. With --light-body NAME, instead that body's mass at fractions of the
creature's, the muscles as shipped. docs/model.md, "Plausible strength", quotes
the tables.

    python -m lab.muscle_force_probe [--episodes 6] [--seconds 1.0]
"""

import argparse
import dataclasses

import mujoco
import numpy as np

from frog_addon.model.plausibility import STANDARD_GRAVITY_M_S2, creature_weight_n
from frog_addon.model.presets import paper_frog
from frog_addon.sim.mjcf import build_model, initial_data

MASS_FRACTIONS = (1e-2, 1e-3, 1e-4, 3e-5)  # 3e-5: 16 mg, near validation's 10 mg
FACTORS = (5, 10, 15, 20, 30, 50, 100, 300, 1000, 3000, 10000)


def episode(compiled, rng, seconds):
    """(diverged, the head's fastest speed in m/s) of one random bang-bang episode."""
    model, layout = compiled.model, compiled.layout
    data = initial_data(compiled)
    fastest = 0.0
    head = layout.head_body_id
    steps = round(seconds / (model.opt.timestep * layout.substeps))
    for _ in range(steps):
        data.ctrl[:] = rng.integers(0, 2, model.nu)
        for _ in range(layout.substeps):
            mujoco.mj_step(model, data)
        if not np.all(np.isfinite(data.qpos)) or any(w.number for w in data.warning):
            return True, fastest
        velocity = np.zeros(6)
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, head, velocity, 0)
        fastest = max(fastest, float(np.linalg.norm(velocity[3:])))
    return False, fastest


def episodes_row(compiled, arguments) -> str:
    """The table's last two columns for `arguments.episodes` random episodes
    (seeded 0): how many diverged, the fastest head of those that did not."""
    rng = np.random.default_rng(0)
    results = [episode(compiled, rng, arguments.seconds) for _ in range(arguments.episodes)]
    diverged = sum(d for d, _ in results)
    speeds = [s for d, s in results if not d]
    fastest = f"{max(speeds):.3g}" if speeds else "-"
    return f"{diverged}/{len(results)} | {fastest}"


def light_bodies(spec, arguments):
    """The same episodes with one body's mass a fraction of the creature's."""
    mass = creature_weight_n(spec) / STANDARD_GRAVITY_M_S2
    print(f"paper frog, mass {mass:.4f} kg; {arguments.episodes} random bang-bang episodes of"
          f" {arguments.seconds:g} s per fraction; {arguments.light_body}'s mass scaled")
    print("mass / creature's | mass (kg) | diverged | fastest head (m/s, of those that did not)")
    for fraction in MASS_FRACTIONS:
        bodies = [dataclasses.replace(b, mass_kg=fraction * mass)
                  if b.name == arguments.light_body else b for b in spec.bodies]
        compiled = build_model(dataclasses.replace(spec, bodies=bodies))
        print(f"{fraction:g} | {fraction * mass:.3g} | {episodes_row(compiled, arguments)}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=6)
    parser.add_argument("--seconds", type=float, default=1.0)
    parser.add_argument("--muscle", default="",
                        help="scale this muscle only (the others as shipped); default: all")
    parser.add_argument("--light-body", default="",
                        help="instead: this body's mass at fractions of the creature's, the"
                        " muscles as shipped")
    arguments = parser.parse_args()
    spec = paper_frog()
    weight = creature_weight_n(spec)
    if arguments.light_body:
        light_bodies(spec, arguments)
        return
    print(f"paper frog, weight {weight:.3f} N; {arguments.episodes} random bang-bang episodes"
          f" of {arguments.seconds:g} s per factor; scaled: {arguments.muscle or 'every muscle'}")
    print("U / weight | U (N) | diverged | fastest head (m/s, of those that did not)")
    for factor in FACTORS:
        compiled = build_model(spec)
        for index, name in enumerate(compiled.layout.actuator_names):
            if arguments.muscle and name != arguments.muscle:
                continue
            scale = factor * weight / spec.muscle(name).max_force_n
            compiled.model.actuator_gainprm[index, :3] *= scale
            compiled.model.actuator_forcerange[index] *= scale
        print(f"{factor:g} | {factor * weight:.4g} | {episodes_row(compiled, arguments)}")


if __name__ == "__main__":
    main()
