"""Double pole balancing against hand-computed values and independent scalar code;
the episode pool against ElmanNetworks stepped one network at a time."""

import json
import math
import statistics
import sys

import numpy as np
import pytest

from frog_addon.sim.controller import ElmanNetworks, NetworkShape
from lab import double_pole as dp


def scalar_accelerations(x_dot, t1, t1_dot, t2, t2_dot, force):
    """Wieland (1991), written out for scalars: (x'', theta1'', theta2'')."""
    g, cart_mass, mu_p = -9.8, 1.0, 2e-6
    poles = ((0.1, 0.5, t1, t1_dot), (0.01, 0.05, t2, t2_dot))  # mass, half length, angle, rate
    effective_force, effective_mass = 0.0, 0.0
    for m, length, theta, theta_dot in poles:
        friction = mu_p * theta_dot / (m * length)
        effective_force += m * length * theta_dot**2 * math.sin(theta)
        effective_force += 0.75 * m * math.cos(theta) * (friction + g * math.sin(theta))
        effective_mass += m * (1 - 0.75 * math.cos(theta) ** 2)
    x_acc = (force + effective_force) / (cart_mass + effective_mass)
    theta_acc = []
    for m, length, theta, theta_dot in poles:
        friction = mu_p * theta_dot / (m * length)
        theta_acc.append(
            -3 / (4 * length) * (x_acc * math.cos(theta) + g * math.sin(theta) + friction)
        )
    return x_acc, theta_acc[0], theta_acc[1]


def scalar_rk4(state, force, tau=0.01):
    def f(s):
        x_acc, a1, a2 = scalar_accelerations(s[1], s[2], s[3], s[4], s[5], force)
        return [s[1], x_acc, s[3], a1, s[5], a2]

    def shifted(h, k):
        return [state[i] + h * k[i] for i in range(6)]

    k1 = f(state)
    k2 = f(shifted(tau / 2, k1))
    k3 = f(shifted(tau / 2, k2))
    k4 = f(shifted(tau, k3))
    return [state[i] + tau / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]) for i in range(6)]


def test_initial_derivatives_by_hand():
    # theta1 = 0.07, at rest, no force:
    #   sin 0.07 = 0.0699428, cos 0.07 = 0.9975510
    #   pole 1 on the cart: 0.75 * 0.1 * cos * (-9.8 sin) = -0.0512836 N
    #   effective masses 0.1 * (1 - 0.75 cos^2) = 0.0253669 and 0.01 * 0.25 = 0.0025
    #   x'' = -0.0512836 / 1.0278669 = -0.0498930
    #   theta1'' = -0.75 / 0.5 * (x'' cos - 9.8 sin) = 1.102814
    #   theta2'' = -0.75 / 0.05 * x'' = 0.748395
    d = dp.derivatives(dp.initial_state(1), np.array([0.0]))[:, 0]
    np.testing.assert_allclose(
        d, [0, -0.0498918, 0, 1.1028142, 0, 0.7483765], rtol=2e-5, atol=1e-12
    )


@pytest.mark.parametrize("action", [0.0, 0.3, 0.5, 1.0])
def test_first_action_equals_scalar_rk4_twice(action):
    force = (action - 0.5) * 20
    expected = scalar_rk4(scalar_rk4([0, 0, 0.07, 0, 0, 0], force), force)
    got = dp.apply_action(dp.initial_state(1), np.array([action]))[:, 0]
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-15)


def test_many_random_states_equal_the_scalar_code():
    rng = np.random.default_rng(0)
    states = rng.uniform(-0.5, 0.5, (20, 6))
    actions = rng.uniform(0, 1, 20)
    got = dp.apply_action(states.T, actions).T
    # beyond pi/4 too, where the sines need their argument reduction
    wide = rng.uniform(-2.0, 2.0, (20, 6))
    np.testing.assert_allclose(
        dp.apply_action(wide.T, actions).T[0],
        scalar_rk4(scalar_rk4(list(wide[0]), (actions[0] - 0.5) * 20), (actions[0] - 0.5) * 20),
        rtol=1e-11,
    )
    for state, action, row in zip(states, actions, got, strict=True):
        force = (action - 0.5) * 20
        np.testing.assert_allclose(
            row, scalar_rk4(scalar_rk4(list(state), force), force), rtol=1e-11
        )


def test_force_limits_and_upright_equilibrium():
    np.testing.assert_allclose(dp.force_from_action(np.array([0.0, 0.5, 1.0])), [-10, 0, 10])
    upright = np.zeros((6, 1))
    np.testing.assert_array_equal(dp.apply_action(upright, np.array([0.5])), upright)
    # a mirrored state moves mirrored
    state = dp.initial_state(1)
    np.testing.assert_allclose(
        dp.apply_action(-state, np.array([0.3])),
        -dp.apply_action(state, np.array([0.7])),
        rtol=1e-13,
    )


def test_bounds_and_inputs():
    states = np.zeros((6, 5))
    states[0, 1] = 2.41
    states[2, 2] = -0.6284
    states[4, 3] = 0.6283
    states[0, 4] = -2.4
    np.testing.assert_array_equal(dp.within_bounds(states), [True, False, False, True, True])
    state = np.array([[1.2, 9.0, 0.26, 9.0, -0.13, 9.0]]).T  # velocities are not inputs
    np.testing.assert_allclose(dp.network_inputs(state), [[0.25], [0.5], [-0.25], [0.5]])


def test_balance_steps_equal_an_independent_episode_loop():
    rng = np.random.default_rng(5)
    shape = NetworkShape(4, 3, 1)
    genomes = rng.uniform(-2, 2, (6, 3, shape.genome_length))
    genomes[0] = 0.0  # output 0.5: no force, the poles just fall
    steps = dp.balance_steps(genomes, max_steps=500)
    for p in range(6):
        network = ElmanNetworks.from_neuron_genomes(shape, genomes[p : p + 1])
        state = [0, 0, 0.07, 0, 0, 0]
        balanced = 0
        while balanced < 500:
            inputs = np.array([[state[0] / 4.8, state[2] / 0.52, state[4] / 0.52, 0.5]])
            force = (network.step(inputs)[0, 0] - 0.5) * 20
            state = scalar_rk4(scalar_rk4(state, force), force)
            if abs(state[0]) > 2.4 or abs(state[2]) > 0.628329 or abs(state[4]) > 0.628329:
                break
            balanced += 1
        assert steps[p] == balanced
    assert 0 < steps[0] < 100  # falling from 0.07 rad takes about a second


def test_cost_is_minus_the_steps():
    np.testing.assert_array_equal(dp.balance_cost(np.array([0, 10, 100_000])), [0, -10, -100_000])


def test_network_shape_is_checked():
    with pytest.raises(ValueError, match="4 inputs"):
        dp.balance_steps(np.zeros((1, 2, 8)))  # 5 inputs


def random_genomes(seed, n, low=-2, high=2, hidden=3):
    shape = NetworkShape(4, hidden, 1)
    return np.random.default_rng(seed).uniform(low, high, (n, hidden, shape.genome_length))


def alone(genome, max_steps, start=None):
    """One network's episode, ElmanNetworks stepped by hand: (steps, the
    |x| + |x'| + |theta1| + |theta1'| of every state reached)."""
    network = ElmanNetworks.from_neuron_genomes(
        NetworkShape(4, genome.shape[0], 1), genome[None]
    )
    state = dp.initial_state(1) if start is None else np.array(start, dtype=float)[:, None]
    sums = []
    for step in range(max_steps):
        action = network.step(dp.network_inputs(state).T)[:, 0]
        state = dp.apply_action(state, action)
        sums.append(float(np.abs(state[:4]).sum(axis=0)[0]))
        if not dp.within_bounds(state)[0]:
            return step, sums
    return max_steps, sums


def test_the_pool_gives_each_network_its_own_episode_whatever_shares_it():
    narrow = random_genomes(1, 30, -6, 6, hidden=3)
    wide = random_genomes(11, 30, -6, 6, hidden=6)
    long = random_genomes(10, 2000, -6, 6, hidden=2)  # most fail at once: the pool compacts
    pool = dp.EpisodePool()
    first = pool.submit(narrow, 400, jiggle=True)
    for _ in range(3):  # the others join later, a wider one among them
        pool.step()
    crowd = pool.submit(long, 300)
    second = pool.submit(wide, 400, jiggle=True)
    used_at_most = pool.used
    while pool.busy:
        pool.step()
    assert pool.used < used_at_most // 4  # the ended slots were squeezed out
    assert sorted(pool.finished) == [first, crowd, second]
    for request, genomes in ((first, narrow), (second, wide)):
        steps, jiggle = pool.pop(request)
        assert steps.max() > 20  # some networks do more than fall
        solo = dp.EpisodePool()
        np.testing.assert_array_equal((steps, jiggle), solo.run(solo.submit(genomes, 400)))
        for genome, balanced, window in zip(genomes, steps, jiggle, strict=True):
            expected, sums = alone(genome, 400)
            assert balanced == expected
            assert window == pytest.approx(sum(sums[-100:]), rel=1e-12)


def test_a_cancelled_request_ends_its_episodes_and_leaves_the_others_alone():
    kept = random_genomes(3, 30, -6, 6, hidden=3)
    dropped = random_genomes(4, 2000, -6, 6, hidden=3)
    pool = dp.EpisodePool()
    keep = pool.submit(kept, 400)
    drop = pool.submit(dropped, 400)
    pool.step()
    running = int(pool.live[: pool.used].sum())
    pool.cancel(drop)
    assert int(pool.live[: pool.used].sum()) < running  # its running episodes ended
    assert not (pool.live[: pool.used] & (pool.request[: pool.used] == drop)).any()
    with pytest.raises(KeyError):
        pool.done(drop)
    solo = dp.EpisodePool()
    np.testing.assert_array_equal(pool.run(keep), solo.run(solo.submit(kept, 400)))
    assert pool.finished == [keep]


def test_damping_fitness_against_an_independent_episode_loop():
    genomes = random_genomes(7, 8, -3, 3)
    pool = dp.EpisodePool()
    steps, jiggle = pool.run(pool.submit(genomes, 1000, jiggle=True))
    fitness = dp.damping_fitness(steps, jiggle)
    np.testing.assert_array_equal(steps, dp.balance_steps(genomes, 1000))
    for p in range(8):
        network = ElmanNetworks.from_neuron_genomes(NetworkShape(4, 3, 1), genomes[p : p + 1])
        state, jiggles = [0, 0, 0.07, 0, 0, 0], []
        balanced = 0
        while balanced < 1000:
            inputs = np.array([[state[0] / 4.8, state[2] / 0.52, state[4] / 0.52, 0.5]])
            force = (network.step(inputs)[0, 0] - 0.5) * 20
            state = scalar_rk4(scalar_rk4(state, force), force)
            jiggles.append(sum(abs(v) for v in state[:4]))
            if abs(state[0]) > 2.4 or abs(state[2]) > 0.628329 or abs(state[4]) > 0.628329:
                break
            balanced += 1
        f2 = 0.75 / sum(jiggles[-100:]) if balanced >= 100 else 0.0
        assert steps[p] == balanced
        assert fitness[p] == pytest.approx(0.1 * balanced / 1000 + 0.9 * f2, rel=1e-9)


def test_generalisation_starts_are_gruaus_625_states():
    starts = dp.generalisation_starts()
    assert starts.shape == (6, 625) and len({tuple(s) for s in starts.T}) == 625
    np.testing.assert_allclose(starts[0].min(), 0.05 * 4.32 - 2.16)
    np.testing.assert_allclose(starts[3].max(), 0.95 * 0.30019504 - 0.15009752)
    np.testing.assert_array_equal(starts[4:], 0.0)
    # a network that never pushes keeps up only the 5 starts at rest, upright
    # (x at its 5 points, x' = theta1 = theta1' = 0)
    assert dp.generalisation_successes(np.zeros((3, 8))) == 5


def test_balance_steps_from_given_starts():
    genome = random_genomes(8, 1)
    starts = np.zeros((6, 2))
    starts[2, 1] = 0.6  # nearly at the 36-degree limit
    steps = dp.balance_steps(np.repeat(genome, 2, axis=0), 500, starts)
    assert steps[1] < steps[0]
    assert steps[1] == alone(genome[0], 500, starts[:, 1])[0]


def test_cosyne_11s_conventions_against_the_scalar_code():
    # CoSyNE 1.1's CartPole.C: x'' gets -0.0005 sgn(x'), |F| is at least 1/256 N,
    # inputs x / 2.4, theta / 0.52 and a bias of 1
    task = dp.COSYNE11
    state = np.array([0.3, -0.2, 0.05, 0.1, -0.02, 0.3])
    force = dp.force_from_action(np.array([0.5, 0.501, 0.4999, 1.0]), task)
    np.testing.assert_array_equal(force, [0.0390625, 0.0390625, -0.0390625, 10.0])
    for velocity, sign in ((-0.2, -1.0), (0.0, 1.0), (0.4, 1.0)):
        state[1] = velocity
        got = dp.derivatives(state[:, None], np.array([2.0]), task.cart_friction)[:, 0]
        x_acc, a1, a2 = scalar_accelerations(velocity, *state[2:], 2.0 - 0.0005 * sign)
        np.testing.assert_allclose(got[[1, 3, 5]], [x_acc, a1, a2], rtol=1e-13)
    np.testing.assert_allclose(
        dp.network_inputs(np.array([[1.2, 9.0, 0.26, 9.0, -0.13, 9.0]]).T, task)[:, 0],
        [0.5, 0.5, -0.25, 1.0],
    )
    assert dp.initial_state(1, task)[2, 0] == pytest.approx(4.0156035 * math.pi / 180, rel=1e-5)


def test_esp_3s_conventions():
    # ESP 3.0's CartPole.C: inputs x / 2.4, theta / 0.628329 and its BIAS 0.5;
    # the minimum force and the start of CoSyNE's; no cart friction
    task = dp.ESP3
    assert task.cart_friction == 0.0
    force = dp.force_from_action(np.array([0.5, 0.4999, 0.0]), task)
    np.testing.assert_array_equal(force, [0.0390625, -0.0390625, -10.0])
    np.testing.assert_allclose(
        dp.network_inputs(np.array([[1.2, 9.0, 0.3141645, 9.0, -0.628329, 9.0]]).T, task)[:, 0],
        [0.5, 0.5, -1.0, 0.5], rtol=1e-15,
    )
    assert dp.initial_state(1, task)[2, 0] == 4.0156035 * 0.0174532


def fully_recurrent_episode(genome, passes, task, max_steps):
    """FullyRecurrentNetwork::activate (relax = passes) and CartPole::evalNet
    in plain floats: each pass computes every unit from the inputs and the
    units of the pass before; the action is unit 0. Actions balanced."""
    scale, bias = task.input_scale, task.bias
    state = [0, 0, task.initial_theta1, 0, 0, 0]
    activation, count = [0.0] * len(genome), 0
    while count < max_steps:
        inputs = [state[0] * scale[0], state[2] * scale[1], state[4] * scale[2], bias]
        for _ in range(passes):
            values = inputs + activation
            activation = [
                1 / (1 + math.exp(-sum(w * v for w, v in zip(row, values, strict=True))))
                for row in genome
            ]
        force = float(dp.force_from_action(np.array([activation[0]]), task)[0])
        column = np.array(state, dtype=float)[:, None]  # the physics is tested above
        for _ in range(2):
            column = dp.rk4_step(column, np.array([force]), task.cart_friction)
        state = list(column[:, 0])
        if abs(state[0]) > 2.4 or abs(state[2]) > 0.628329 or abs(state[4]) > 0.628329:
            break
        count += 1
    return count


@pytest.mark.parametrize(("task", "network", "passes"),
                         [(dp.ESP3, "fully-recurrent-2", 2), (dp.COSYNE11, "fully-recurrent", 1)])
def test_the_originals_networks_relax_as_their_programs_do(task, network, passes):
    rng = np.random.default_rng(5)
    genomes = rng.uniform(-1, 1, (12, 5, 4 + 5))
    steps = dp.balance_steps(genomes, 200, task=task, network=network, compiled=False)
    assert steps.max() > 10
    for genome, balanced in zip(genomes, steps, strict=True):
        assert balanced == fully_recurrent_episode(genome, passes, task, 200)
    # one pass and two differ: the second pass sees the first's units
    other = "fully-recurrent" if passes == 2 else "fully-recurrent-2"
    assert (dp.balance_steps(genomes, 200, task=task, network=other, compiled=False)
            != steps).any()


def test_the_fully_recurrent_network_acts_with_its_first_unit():
    rng = np.random.default_rng(12)
    genomes = rng.uniform(-6, 6, (20, 3, 4 + 3))
    steps = dp.balance_steps(genomes, 300, network="fully-recurrent")
    assert steps.max() > 10
    for genome, balanced in zip(genomes, steps, strict=True):
        # ESP 3.0's FullyRecurrentNetwork::activate, relax 1, in plain floats
        state, activation, count = [0, 0, 0.07, 0, 0, 0], [0.0] * 3, 0
        while count < 300:
            inputs = [state[0] / 4.8, state[2] / 0.52, state[4] / 0.52, 0.5] + activation
            activation = [
                1 / (1 + math.exp(-sum(w * v for w, v in zip(row, inputs, strict=True))))
                for row in genome
            ]
            force = (activation[0] - 0.5) * 20
            state = scalar_rk4(scalar_rk4(state, force), force)
            if abs(state[0]) > 2.4 or abs(state[2]) > 0.628329 or abs(state[4]) > 0.628329:
                break
            count += 1
        assert balanced == count
    with pytest.raises(ValueError, match="fully-recurrent networks need"):
        dp.balance_steps(np.zeros((1, 3, 8)), network="fully-recurrent")


def test_runs_driven_together_equal_runs_driven_alone():
    from frog_addon.optimize.cosyne import Cosyne, CosyneSettings
    from frog_addon.optimize.esp import Esp, EspSettings
    from lab import bench_double_pole as bench

    def optimizers():
        return {
            "esp": Esp(EspSettings.esp3(3, 8, 4, subpop_size=8, stagnation_generations=2), 1),
            "cosyne": Cosyne(CosyneSettings(3, 8, population_size=8), seed=2),
        }

    def drive(together):
        made = optimizers()
        runs = {
            name: bench.seed_run(name, 0, "damping", 600, optimizer=optimizer)
            for name, optimizer in made.items()
        }
        if together:
            results = bench.run_together(runs)
        else:
            results = {name: bench.run_together({name: run})[name] for name, run in runs.items()}
        return results, {name: o.state_dict() for name, o in made.items()}

    (results_a, states_a), (results_b, states_b) = drive(True), drive(False)
    assert results_a == results_b
    for name in states_a:
        assert states_a[name][0] == states_b[name][0]
        assert states_a[name][0]["evaluations"] >= 600
        for array in states_a[name][1]:
            np.testing.assert_array_equal(states_a[name][1][array], states_b[name][1][array])


def champion_tested_before_evolving_on(optimizer, budget):
    """The protocol written plainly: after each generation its champion, if it
    balanced the training episode, is tested (100,000 steps, then the 625
    starts) before the next generation is asked for."""
    first = None
    while optimizer.evaluations < budget:
        genomes = optimizer.ask().genomes
        pool = dp.EpisodePool()
        steps, jiggle = pool.run(pool.submit(genomes, dp.DAMPING_STEPS))
        fitness = dp.damping_fitness(steps, jiggle)
        optimizer.tell(-fitness)
        best = int(np.argmax(fitness))
        if steps[best] < dp.DAMPING_STEPS:
            continue
        if dp.balance_steps(genomes[best][None], dp.SOLVED_STEPS)[0] < dp.SOLVED_STEPS:
            continue
        first = first or optimizer.evaluations
        if dp.generalisation_successes(genomes[best]) >= dp.GENERALISATION_NEEDED:
            return first, optimizer.evaluations
    return first, None


def test_evolving_on_while_champions_are_tested_gives_the_counts_of_testing_first(monkeypatch):
    from lab import bench_double_pole as bench

    # Shorter episodes, so that champions are tested (and some pass) within a
    # small budget; both ways read the same constants.
    monkeypatch.setattr(dp, "DAMPING_STEPS", 100)
    monkeypatch.setattr(dp, "SOLVED_STEPS", 200)
    monkeypatch.setattr(dp, "GENERALISATION_STEPS", 100)
    monkeypatch.setattr(dp, "GENERALISATION_NEEDED", 100)
    keys = [("cosyne", 0), ("cmaes", 1), ("cmaes", 5)]
    budget = 900
    length = dp.NETWORK_INPUTS + bench.N_HIDDEN + 1
    pipelined = {key: bench.ALGORITHMS[key[0]](key[1], length) for key in keys}
    runs = {
        key: bench.seed_run(*key, "damping", budget, optimizer=optimizer)
        for key, optimizer in pipelined.items()
    }
    results = bench.run_together(runs)
    expected = {
        key: champion_tested_before_evolving_on(bench.ALGORITHMS[key[0]](key[1], length), budget)
        for key in keys
    }
    assert results == expected
    # the check can tell: a 200-step network that did not generalise, one
    # that did, and a generalising one found after the first 200-step one
    assert expected == {("cosyne", 0): (640, None), ("cmaes", 1): (510, 510),
                        ("cmaes", 5): (750, 825)}  # fmt: skip
    # and the runs evolved on while their champions were tested
    assert pipelined["cmaes", 1].evaluations > 510 and pipelined["cmaes", 5].evaluations > 825


def test_a_results_file_keeps_finished_runs_and_a_rerun_skips_them(
    tmp_path, monkeypatch, capsys
):
    from lab import bench_double_pole as bench

    results = tmp_path / "results.jsonl"

    def bench_main(*arguments):
        monkeypatch.setattr(sys, "argv", ["bench_double_pole", "--algorithms", "cmaes",
                                          "--budget", "40", "--results", str(results),
                                          *arguments])
        bench.main()
        return capsys.readouterr().out

    first = bench_main("--seeds", "2")
    lines = [json.loads(line) for line in results.read_text().splitlines()]
    assert sorted(line["seed"] for line in lines) == [0, 1]
    assert {line["budget"] for line in lines} == {40}
    assert "2 runs here" in first
    # again with a third seed: only seed 2 is run, the summary covers all three
    again = bench_main("--seeds", "3")
    assert "2 of these runs already done" in again and "1 runs here" in again
    # 40 evaluations solve nothing: each count is "none of the 3 seeds"
    assert again.count("success 0/3") == 2
    seeds = sorted(json.loads(line)["seed"] for line in results.read_text().splitlines())
    assert seeds == [0, 1, 2]
    # other settings are other runs: nothing of the file is reused for them
    other = bench_main("--seeds", "1", "--budget", "30")
    assert "already done" not in other and "1 runs here" in other
    # --report-only runs nothing and says how many of the seeds asked for are in
    report = bench_main("--seeds", "5", "--report-only")
    assert "runs here" not in report and "(3 of the 5 seeds finished)" in report
    assert f"runs of {results} only" in report and "one pool" not in report
    assert report.count("success 0/3") == 2
    assert len(results.read_text().splitlines()) == 4
    results.write_text(results.read_text() + "not json\n")
    with pytest.raises(SystemExit, match="line 5 is not a result line"):
        bench_main("--seeds", "1")


def originals_protocol_plainly(optimizer, task, network, budget):
    """The original programs' protocol written plainly: one episode of at most
    SOLVED_STEPS per network, fitness = steps, stop at the first network that
    balances them all, counted at its place; an ESP lesion test counts the
    unlesioned network's episode too. (count or None, lesion tests seen)."""
    from frog_addon.optimize.esp import Esp

    count = lesions = 0
    while count < budget:
        generation = optimizer.ask()
        if isinstance(optimizer, Esp) and generation.neuron_indices is None:
            count, lesions = count + 1, lesions + 1
        steps = dp.balance_steps(generation.genomes, dp.SOLVED_STEPS, task=task, network=network)
        solved = np.flatnonzero(steps >= dp.SOLVED_STEPS)
        if solved.size:
            return count + int(solved[0]) + 1, lesions
        count += len(generation.genomes)
        optimizer.tell(dp.balance_cost(steps))
    return None, lesions


def test_the_originals_protocol_counts_every_episode_to_the_first_solver(monkeypatch):
    from frog_addon.optimize.cosyne import Cosyne, CosyneSettings
    from frog_addon.optimize.esp import Esp, EspSettings
    from lab import bench_double_pole as bench

    monkeypatch.setattr(dp, "SOLVED_STEPS", 200)  # short, so that small runs solve it
    assert bench.ORIGINAL_SETUPS == {"esp": ("esp3", "fully-recurrent-2"),
                                     "cosyne": ("cosyne11", "fully-recurrent")}
    made = {
        ("esp", 1): lambda: Esp(EspSettings.esp3(3, 7, 4, subpop_size=8,
                                                 stagnation_generations=2), 1),
        ("esp", 0): lambda: Esp(EspSettings.esp3(3, 7, 4, subpop_size=8,
                                                 stagnation_generations=2), 0),
        ("cosyne", 3): lambda: Cosyne(CosyneSettings(3, 7, population_size=8), seed=3),
    }
    budget = {("esp", 1): 5000, ("esp", 0): 1000, ("cosyne", 3): 5000}
    results = {}
    for key, make in made.items():
        task, network = bench.ORIGINAL_SETUPS[key[0]]
        runs = {key: bench.original_run(*key, budget[key], optimizer=make())}
        results.update(bench.run_together(runs, task=dp.TASKS[task], network=network))
    expected = {}
    for key, make in made.items():
        task, network = bench.ORIGINAL_SETUPS[key[0]]
        expected[key] = originals_protocol_plainly(make(), dp.TASKS[task], network, budget[key])
    assert {key: value[0] for key, value in results.items()} == {
        key: value[0] for key, value in expected.items()}
    # the check can tell: a solver found after a lesion test (counted one
    # episode more), a run out of budget, a CoSyNE solver
    assert expected[("esp", 1)] == (1057, 1) and expected[("esp", 0)][0] is None
    assert expected[("cosyne", 3)][0] is not None
    # the solver's generalisation test is recorded beside; none for a run out of budget
    assert 0 <= results[("esp", 1)][1] <= 625 and results[("esp", 0)][1] is None


def test_the_originals_report_sets_ours_beside_the_programs(tmp_path, monkeypatch, capsys):
    from frog_addon.experiment.statistics import mann_whitney_exact
    from lab import bench_double_pole as bench

    programs = bench.read_programs(range(1, 21))
    assert {name: len(counts) for name, counts in programs.items()} == {"esp": 20, "cosyne": 20}
    results = tmp_path / "results.jsonl"
    ours = [2000 + 100 * seed for seed in range(1, 6)]  # seeds 1-5 of cosyne; seed 6 unsolved
    lines = [{"algorithm": "cosyne", "seed": seed, **bench.original_settings("cosyne", 9000),
              "to_100000_steps": count, "to_generalising": None, "champion_generalisation": held}
             for seed, count, held in zip(range(1, 7), ours + [None], [250, 10, 20, 30, 40, None],
                                          strict=True)]
    # a line of the published protocol in the same file is not one of these runs
    lines.append({"algorithm": "cosyne", "seed": 7, "budget": 9000, "fitness": "steps",
                  "task": "cosyne11", "network": "fully-recurrent", "to_100000_steps": 1,
                  "to_generalising": None})
    results.write_text("".join(json.dumps(line) + "\n" for line in lines))
    monkeypatch.setattr(sys, "argv", [
        "bench_double_pole", "--protocol", "originals", "--algorithms", "cosyne", "--budget",
        "9000", "--first-seed", "1", "--seeds", "8", "--results", str(results), "--report-only"])
    bench.main()
    out = capsys.readouterr().out
    assert "CoSyNE 1.1 (the program, seeds 1..8): success 8/8" in out
    assert "ours (6 of 8 seeds finished): success 5/6, mean 2,300, median 2,300" in out
    theirs = bench.read_programs(range(1, 9))["cosyne"]
    assert len(theirs) == 8
    ratio = 2300 / statistics.median(theirs)
    assert f"median ours / program: {ratio:.2f} (target <= 1.25: NOT met)" in out  # one unsolved
    expected = mann_whitney_exact(ours + [9000], theirs)
    assert f"p = {expected.p_two_sided:.3g}" in out
    assert ">= 200 held in 1 of 5" in out
    with pytest.raises(SystemExit):  # cmaes has no original program here
        monkeypatch.setattr(sys, "argv", ["bench_double_pole", "--protocol", "originals",
                                          "--algorithms", "cmaes"])
        bench.main()
