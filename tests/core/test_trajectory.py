"""Replay of a genome into a Trajectory; saving and MuJoCo-free loading."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from frog_addon.model import presets
from frog_addon.model.files import sha256_of_json
from frog_addon.sim import mjcf
from frog_addon.sim.evaluation import BatchEvaluator
from frog_addon.sim.trajectory import (
    TrajectoryFormatError,
    load_trajectory,
    replay,
    save_trajectory,
)

REPO_ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module", params=["muscle", "skeleton"])
def replayed(request):
    compiled = mjcf.build_model(presets.paper_frog(), request.param)
    evaluator = BatchEvaluator(compiled, symmetric=True, nthread=2)
    genomes = np.random.default_rng(7).uniform(
        -6, 6, (4, 5, evaluator.network_shape(5).genome_length)
    )
    fitness = evaluator.evaluate(genomes).fitness
    return compiled, genomes, fitness, replay(compiled, genomes[2], symmetric=True)


def test_replay_fitness_equals_the_batch_evaluation(replayed):
    compiled, genomes, fitness, trajectory = replayed
    assert trajectory.fitness == fitness[2]


def test_trajectory_contents(replayed):
    compiled, _, _, t = replayed
    model, layout = compiled.model, compiled.layout
    frames = layout.episode_steps + 1
    assert t.n_frames == frames
    np.testing.assert_allclose(t.time_s[1] - t.time_s[0], 1 / 60)
    assert t.body_position_m.shape == (frames, len(layout.body_names), 3)
    np.testing.assert_allclose(np.linalg.norm(t.body_quaternion_wxyz, axis=2), 1.0, atol=1e-9)
    assert t.joint_angle_rad.shape == (frames, 14)
    assert (
        t.control.shape == t.actuator_length.shape == t.actuator_force.shape == (frames, model.nu)
    )
    assert not t.control[0].any()
    low, high = layout.ctrl_range[:, 0], layout.ctrl_range[:, 1]
    assert np.all((t.control[1:] >= low) & (t.control[1:] <= high))
    # frame 0 is the initial keyframe, standing on the floor
    initial = mjcf.initial_data(compiled)
    np.testing.assert_allclose(t.body_position_m[0], initial.xpos[list(layout.body_ids)])
    assert t.foot_contact.shape == (frames, len(layout.foot_geom_ids))
    assert t.foot_contact[0].any()
    head = t.body_index(presets.paper_frog().head_body)
    assert np.all(np.abs(t.head_position_m - t.body_position_m[:, head]) < 0.2)
    if t.mode == "muscle":
        assert np.all(t.actuator_force <= 1e-12)  # muscles only pull
    with pytest.raises(KeyError, match="no body"):
        t.body_index("tail")


def test_save_and_load_roundtrip(tmp_path, replayed):
    t = replayed[3]
    json_path, npz_path = save_trajectory(t, tmp_path)
    assert (json_path.name, npz_path.name) == ("trajectory.json", "trajectory.npz")
    loaded = load_trajectory(tmp_path)
    for name in ("time_s", "body_position_m", "body_quaternion_wxyz", "control", "foot_contact"):
        np.testing.assert_array_equal(getattr(loaded, name), getattr(t, name))
    assert loaded.fitness == t.fitness and loaded.body_names == t.body_names
    assert load_trajectory(json_path).n_frames == t.n_frames


def test_loading_does_not_need_mujoco(tmp_path, replayed):
    save_trajectory(replayed[3], tmp_path)
    code = (
        "import sys; sys.modules['mujoco'] = None\n"  # any import of mujoco now fails
        "from frog_addon.sim.trajectory import load_trajectory\n"
        f"t = load_trajectory({str(tmp_path)!r})\n"
        "assert 'mujoco' not in [m for m in sys.modules if sys.modules[m] is not None]\n"
        "print(t.n_frames)\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], cwd=REPO_ROOT, capture_output=True, text=True, check=False
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == str(replayed[3].n_frames)


def test_bad_files_are_named(tmp_path, replayed):
    with pytest.raises(TrajectoryFormatError, match="missing"):
        load_trajectory(tmp_path)
    json_path, npz_path = save_trajectory(replayed[3], tmp_path)
    npz_path.write_bytes(b"not a zip")
    with pytest.raises(TrajectoryFormatError, match="trajectory.npz"):
        load_trajectory(tmp_path)
    json_path.write_text('{"format": "something else"}')
    with pytest.raises(TrajectoryFormatError, match="not a frog_addon trajectory"):
        load_trajectory(tmp_path)


def test_arrays_outside_the_trajectorys_folder_are_refused(tmp_path, replayed):
    json_path, npz_path = save_trajectory(replayed[3], tmp_path / "run")
    elsewhere = tmp_path / "elsewhere.npz"
    elsewhere.write_bytes(npz_path.read_bytes())
    meta = json.loads(json_path.read_text())
    meta.pop("sha256")
    for pointer in (str(elsewhere), "../elsewhere.npz"):
        edited = {**meta, "arrays": pointer}
        json_path.write_text(json.dumps({**edited, "sha256": sha256_of_json(edited)}))
        with pytest.raises(TrajectoryFormatError, match="must name a file beside it"):
            load_trajectory(json_path)


def test_a_damaged_or_edited_trajectory_is_refused(tmp_path, replayed):
    json_path, npz_path = save_trajectory(replayed[3], tmp_path)
    meta = json.loads(json_path.read_text())
    json_path.write_text(json.dumps({**meta, "fitness": 1.0}))
    with pytest.raises(TrajectoryFormatError, match="does not match its SHA-256"):
        load_trajectory(tmp_path)
    save_trajectory(replayed[3], tmp_path)
    data = bytearray(npz_path.read_bytes())
    data[len(data) // 2] ^= 1
    npz_path.write_bytes(bytes(data))
    with pytest.raises(TrajectoryFormatError, match="SHA-256 differs"):
        load_trajectory(tmp_path)


def test_a_folder_with_a_json_name_is_a_folder_not_a_file(tmp_path, replayed):
    target = tmp_path / "results.json"
    target.mkdir()
    users = tmp_path / "results.npz"
    users.write_text("the user's\n")
    json_path, npz_path = save_trajectory(replayed[3], target)
    assert (json_path, npz_path) == (target / "trajectory.json", target / "trajectory.npz")
    assert users.read_text() == "the user's\n"
    (tmp_path / "run" / "trajectory.json").mkdir(parents=True)
    with pytest.raises(TrajectoryFormatError, match="a folder"):
        save_trajectory(replayed[3], tmp_path / "run")
    assert not (tmp_path / "run" / "trajectory.npz").exists()
