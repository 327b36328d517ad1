"""Batched evaluation against an independent single-MjData episode."""

import mujoco
import numpy as np
import pytest

from frog_addon.model import presets
from frog_addon.model.portable_math import atan2
from frog_addon.model.spec import mirror_name, side_of_name
from frog_addon.sim import mjcf
from frog_addon.sim.controller import ElmanNetworks, NetworkShape
from frog_addon.sim.evaluation import BatchEvaluator


@pytest.fixture(scope="module")
def compiled():
    return {mode: mjcf.build_model(presets.paper_frog(), mode) for mode in ("muscle", "skeleton")}


def independent_episode(compiled, genome, symmetric, steps=None):
    """One network on one MjData, reading the sensors by name (not by the layout's
    addresses), as the spec and docs/core_api.md define the episode."""
    model, layout = compiled.model, compiled.layout
    spec = presets.paper_frog()
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("initial").id)
    mujoco.mj_forward(model, data)
    joints = [j.name for j in spec.joints if not (symmetric and side_of_name(j.name) == "right")]
    eyes = {eye.side: eye.name for eye in spec.eyes}
    mode = layout.mode
    n_outputs = len(layout.output_actuators(symmetric))
    network = ElmanNetworks.from_neuron_genomes(
        NetworkShape(4 + 1 + len(joints) + 1, genome.shape[0], n_outputs),
        genome[None],
        "sigmoid" if mode == "muscle" else "tanh",
    )
    names = [model.actuator(i).name for i in range(model.nu)]
    light = np.asarray(spec.light.position_m)
    fitness = 0.0
    for _ in range(steps or layout.episode_steps):
        inputs = []
        for side in ("left", "right"):
            x, y, z = data.sensor(f"light_in/{eyes[side]}").data
            # the portable atan2 (numpy's differs in the last bit between CPUs,
            # and math.atan2 from numpy's)
            inputs += [atan2(y, x), atan2(z, np.sqrt(x * x + y * y))]
        inputs.append(data.sensor("torso_velocity").data[0])
        inputs += [data.joint(name).qpos[0] for name in joints]
        inputs.append(1.0)
        outputs = network.step(np.array([inputs]))[0]
        for output, actuators in enumerate(layout.output_actuators(symmetric)):
            for actuator in actuators:
                data.ctrl[model.actuator(names[actuator]).id] = outputs[output]
        for _ in range(layout.substeps):
            mujoco.mj_step(model, data)
        mujoco.mj_forward(model, data)
        fitness += float(np.linalg.norm(data.sensor("head_position").data - light))
    return fitness, data.qpos.copy()


@pytest.mark.parametrize("mode", ["muscle", "skeleton"])
@pytest.mark.parametrize("symmetric", [True, False])
def test_batch_fitness_equals_an_independent_single_mjdata_episode(compiled, mode, symmetric):
    evaluator = BatchEvaluator(compiled[mode], symmetric=symmetric, nthread=2)
    shape = evaluator.network_shape(6)
    n_joints = 7 if symmetric else 14
    n_actuators = {"muscle": 22, "skeleton": 14}[mode]
    assert shape.n_inputs == 4 + 1 + n_joints + 1
    assert shape.n_outputs == (n_actuators // 2 if symmetric else n_actuators)
    genomes = np.random.default_rng(1).uniform(-6, 6, (5, 6, shape.genome_length))
    result = evaluator.evaluate(genomes)
    assert result.n_diverged == 0
    assert result.control_steps == 5 * compiled[mode].layout.episode_steps
    final_qpos = evaluator._batch.bind("qpos")
    for p in (0, 3):
        fitness, qpos = independent_episode(compiled[mode], genomes[p], symmetric)
        # the same simulation to the last bit; the sum of distances only up to
        # how numpy.linalg.norm rounds versus the evaluator's own formula
        np.testing.assert_array_equal(final_qpos[p], qpos)
        assert result.fitness[p] == pytest.approx(fitness, rel=1e-14)


def test_paper_shapes(compiled):
    for mode, outputs in (("muscle", 11), ("skeleton", 7)):
        shape = BatchEvaluator(compiled[mode], symmetric=True).network_shape(20)
        assert (shape.n_inputs, shape.n_hidden, shape.n_outputs) == (13, 20, outputs)


def test_batch_is_reused_and_results_repeat(compiled):
    evaluator = BatchEvaluator(compiled["skeleton"], nthread=2)
    genomes = np.random.default_rng(2).uniform(
        -6, 6, (4, 5, evaluator.network_shape(5).genome_length)
    )
    first = evaluator.evaluate(genomes)
    batch = evaluator._batch
    second = evaluator.evaluate(genomes)
    assert evaluator._batch is batch
    np.testing.assert_array_equal(first.fitness, second.fitness)
    # another size gets a new batch, and the same networks the same fitness
    alone = evaluator.evaluate(genomes[2:3])
    assert evaluator._batch is not batch
    assert alone.fitness[0] == first.fitness[2]


@pytest.mark.parametrize("mode", ["muscle", "skeleton"])
def test_reading_the_new_state_costs_no_extra_physics_pass(compiled, mode):
    """The sensors are brought up to the new state with the position and
    velocity stages, from which the persistent batch continues the next step:
    one position stage per physics step (and the reset's), counted by MuJoCo."""
    evaluator = BatchEvaluator(compiled[mode], nthread=2)
    genomes = np.random.default_rng(4).uniform(
        -1, 1, (3, 4, evaluator.network_shape(4).genome_length)
    )
    result = evaluator.evaluate(genomes)
    assert result.n_diverged == 0
    physics_steps = compiled[mode].layout.episode_steps * compiled[mode].layout.substeps
    for sim in range(3):
        timer = evaluator._batch.get_data(sim).timer
        assert timer[mujoco.mjtTimer.mjTIMER_STEP].number == physics_steps
        assert timer[mujoco.mjtTimer.mjTIMER_POSITION].number == physics_steps + 1
        assert timer[mujoco.mjtTimer.mjTIMER_VELOCITY].number == physics_steps + 1


def test_thread_count_does_not_change_results(compiled):
    genomes = np.random.default_rng(3).uniform(-6, 6, (6, 4, 13 + 4 + 11))
    one = BatchEvaluator(compiled["muscle"], nthread=1).evaluate(genomes)
    two = BatchEvaluator(compiled["muscle"], nthread=2).evaluate(genomes)
    np.testing.assert_array_equal(one.fitness, two.fitness)


def test_diverging_simulations_get_the_worst_fitness_and_the_others_go_on(compiled, caplog):
    evaluator = BatchEvaluator(compiled["skeleton"], nthread=2)
    genomes = np.random.default_rng(4).uniform(
        -6, 6, (6, 5, evaluator.network_shape(5).genome_length)
    )
    clean = evaluator.evaluate(genomes)
    calls = 0

    def poison_two_simulations():
        nonlocal calls
        calls += 1
        if calls == 10:  # before control step 10
            evaluator._batch.bind("qvel")[[1, 4]] = np.nan
        return False

    with caplog.at_level("WARNING", logger="frog_addon.sim.evaluation"):
        result = evaluator.evaluate(genomes, should_stop=poison_two_simulations)
    np.testing.assert_array_equal(result.diverged, [False, True, False, False, True, False])
    assert np.isinf(result.fitness[[1, 4]]).all()
    keep = [0, 2, 3, 5]
    np.testing.assert_array_equal(result.fitness[keep], clean.fitness[keep])
    assert (
        len(result.messages) == 2 and "network 1 diverged at control step 10" in result.messages[0]
    )
    assert "diverged" in caplog.text
    # the next generation starts clean
    np.testing.assert_array_equal(evaluator.evaluate(genomes).fitness, clean.fitness)


def test_should_stop_abandons_the_generation(compiled):
    evaluator = BatchEvaluator(compiled["skeleton"], nthread=1)
    genomes = np.zeros((2, 3, evaluator.network_shape(3).genome_length))
    assert evaluator.evaluate(genomes, should_stop=lambda: True) is None


def test_symmetric_outputs_drive_mirror_partners_alike(compiled):
    layout = compiled["muscle"].layout
    evaluator = BatchEvaluator(compiled["muscle"], symmetric=True)
    controls = evaluator.io.controls(np.arange(11.0)[None, :])[0]
    for left, right in layout.output_actuators(True):
        assert controls[left] == controls[right]
        assert layout.actuator_names[right] == mirror_name(layout.actuator_names[left])
