"""lab/physics_ablation.py evolves as `evolve` does: under the default
physics its best network and fitness are an EvolutionRun's, bit for bit, so
that a difference under another physics candidate is the physics' alone."""

from pathlib import Path

import numpy as np

from frog_addon.evolve.run import EvolutionRun
from frog_addon.evolve.run_settings import RunSettings
from frog_addon.model import presets
from frog_addon.sim import mjcf, physics_options
from lab import physics_ablation


def test_the_default_candidate_evolves_as_an_evolution_run(tmp_path):
    spec = presets.paper_frog()
    spec.environment.episode_steps = 20
    settings = RunSettings(mode="muscle", generations=3, n_hidden=3, subpop_size=4,
                           trials_per_neuron=2, seed=5)
    run = EvolutionRun.create(tmp_path / "run", spec, settings, nthread=1)
    run.run()
    result = physics_ablation.evolve(mjcf.build_model(spec, "muscle"), settings, nthread=1)
    assert result["best_fitness"] == run.best_fitness
    np.testing.assert_array_equal(result["best_genome"], run.best_genome)
    assert result["generation_best"] == [entry["best_fitness"] for entry in run.history]


GAIT_NETWORKS = [Path(__file__).resolve().parents[2] / "docs" / "results" / "physics-v1"
                 / f"v1-muscle-seed{seed}.npz" for seed in (3, 4, 5)]


def test_the_shipped_muscle_physics_keeps_the_evolved_jumping_gaits_and_7_euler_substeps_not():
    """The gait bound of docs/model.md ("Physics settings", (d)): each network
    that jumps 5 or more times under the converged reference still does so on
    the shipped numerics; Euler at 7 substeps (issue 15's first choice) drops
    seed 5's network to 3 jumps. On MuJoCo's own joint limits, which the
    networks were evolved on and the substeps were chosen with (docs/model.md,
    "Joint limits")."""
    seven_euler = next(key for key, name in physics_ablation.CANDIDATE_NAMES.items()
                       if name == "7 substeps, euler")
    table = physics_ablation.replay_metrics("muscle", "paper", GAIT_NETWORKS,
                                            ["default", seven_euler, "reference"],
                                            joint_limits=physics_options.MUJOCO_JOINT_LIMITS)
    reference = table["reference"]
    assert [m.jumps for m in reference] == [10, 6, 8]
    assert physics_ablation.gait_kept(table["default"], reference)
    assert [m.jumps for m in table["default"]] == [7, 6, 8]
    assert not physics_ablation.gait_kept(table[seven_euler], reference)
    assert table[seven_euler][2].jumps == 3
