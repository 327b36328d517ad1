"""The jump counter and episode metrics on hand-made trajectories with known
answers, and on a real replay (floor contact recorded, fitness recomputed)."""

import json

import numpy as np
import pytest

from frog_addon.model import presets
from frog_addon.sim import mjcf
from frog_addon.sim.evaluation import ControlIO
from frog_addon.sim.metrics import (
    JumpRule,
    MetricsError,
    airborne_phases,
    cumulative_distance,
    episode_metrics,
)
from frog_addon.sim.trajectory import Trajectory, load_trajectory, replay, save_trajectory

STEP = 1.0 / 60.0
LIGHT = np.array([5.0, 0.0, 0.05])


def hand_made(head_z, contact, head_x=None, fitness=123.0):
    """A trajectory with only the head and floor contact filled in."""
    head_z = np.asarray(head_z, dtype=float)
    frames = len(head_z)
    head = np.zeros((frames, 3))
    head[:, 0] = 0.0 if head_x is None else head_x
    head[:, 2] = head_z
    return Trajectory(
        mode="muscle",
        control_step_s=STEP,
        fitness=fitness,
        body_names=("torso",),
        joint_names=(),
        actuator_names=(),
        foot_names=(),
        time_s=np.arange(frames) * STEP,
        body_position_m=np.zeros((frames, 1, 3)),
        body_quaternion_wxyz=np.tile([1.0, 0, 0, 0], (frames, 1, 1)),
        joint_angle_rad=np.zeros((frames, 0)),
        control=np.zeros((frames, 0)),
        actuator_length=np.zeros((frames, 0)),
        actuator_force=np.zeros((frames, 0)),
        head_position_m=head,
        foot_contact=np.zeros((frames, 0), dtype=bool),
        light_position_m=LIGHT.copy(),
        floor_contact=np.asarray(contact, dtype=bool),
    )


def flight(frames_in_air, rise, ground=0.08):
    """Heights for one flight: a parabola peaking `rise` above the ground."""
    s = (np.arange(frames_in_air) + 1) / (frames_in_air + 1)
    return list(ground + 4 * rise * s * (1 - s) / (4 * 0.25))


def test_a_sitting_frog_never_jumps():
    t = hand_made([0.08] * 201, [True] * 201)
    m = episode_metrics(t)
    assert (m.jumps, m.airborne_phases, m.forward_distance_m) == (0, 0, 0.0)
    assert m.max_head_height_m == pytest.approx(0.08)
    assert m.cumulative_distance_m == 123.0  # the recorded fitness


def test_two_jumps_are_counted_with_their_rise_duration_and_forward_distance():
    z = [0.08] * 10 + flight(12, 0.05) + [0.08] * 20 + flight(18, 0.10) + [0.08] * 10
    contact = [zi == 0.08 for zi in z]
    # the head moves forward only in the air: 0.1 m per airborne frame
    x = np.cumsum([0.0] + [0.1 if not c else 0.0 for c in contact[1:]])
    phases = airborne_phases(hand_made(z, contact, head_x=x))
    assert [(p.first_frame, p.last_frame) for p in phases] == [(10, 21), (42, 59)]
    assert [p.is_jump for p in phases] == [True, True]
    assert phases[0].duration_s == pytest.approx(12 * STEP)
    assert phases[1].head_rise_m == pytest.approx(max(flight(18, 0.10)) - 0.08)
    # take-off frame 9 to landing frame 22: 12 airborne frames of 0.1 m
    assert phases[0].forward_m == pytest.approx(1.2)
    m = episode_metrics(hand_made(z, contact, head_x=x))
    assert m.jumps == 2
    assert m.forward_distance_m == pytest.approx(3.0)
    assert m.max_head_height_m == pytest.approx(max(z))
    assert m.airborne_time_s == pytest.approx(30 * STEP)


def test_the_flight_threshold_is_six_frames_at_sixty_hertz():
    assert JumpRule().min_frames(STEP) == 6
    z = [0.08] * 5 + flight(5, 0.05) + [0.08] * 5 + flight(6, 0.05) + [0.08] * 5
    contact = [zi == 0.08 for zi in z]
    phases = airborne_phases(hand_made(z, contact))
    assert [(p.last_frame - p.first_frame + 1, p.is_jump) for p in phases] == [
        (5, False),
        (6, True),
    ]


def test_a_long_flight_without_head_rise_is_not_a_jump():
    # skimming: off the floor for 20 frames but the head rises 1 cm only
    z = [0.08] * 5 + flight(20, 0.01) + [0.08] * 5
    contact = [zi == 0.08 for zi in z]
    (phase,) = airborne_phases(hand_made(z, contact))
    assert phase.head_rise_m == pytest.approx(max(flight(20, 0.01)) - 0.08)
    assert not phase.is_jump
    assert episode_metrics(hand_made(z, contact)).jumps == 0
    # a looser rule counts it
    assert airborne_phases(hand_made(z, contact), JumpRule(min_head_rise_m=0.005))[0].is_jump


def test_the_rise_counts_from_the_crouch_so_a_push_off_on_the_floor_counts():
    # a vaulting leap: the head rises 12 cm while the feet still push (in
    # contact), then the frog is airborne for 8 frames only falling
    push = [0.03 + 0.015 * i for i in range(9)]  # 0.03 -> 0.15 on the floor
    fall = [0.15 - 0.01 * i for i in range(8)]  # airborne, falling
    z = [0.03] * 5 + push + fall + [0.03] * 5
    contact = [True] * (5 + len(push)) + [False] * len(fall) + [True] * 5
    (phase,) = airborne_phases(hand_made(z, contact))
    assert phase.head_rise_m == pytest.approx(0.15 - 0.03)
    assert phase.is_jump


def test_a_toe_lifting_during_the_push_off_does_not_reset_the_crouch():
    push = [0.03 + 0.015 * i for i in range(9)]
    fall = [0.15 - 0.01 * i for i in range(8)]
    z = [0.03] * 5 + push + fall + [0.03] * 5
    contact = [True] * (5 + len(push)) + [False] * len(fall) + [True] * 5
    contact[9] = False  # a frame off the floor half-way up the push
    bounce, leap = airborne_phases(hand_made(z, contact))
    assert not bounce.is_jump
    assert leap.head_rise_m == pytest.approx(0.15 - 0.03) and leap.is_jump


def test_falling_off_a_raised_pose_is_no_jump():
    # the head is held high (0.15 m) on the floor, then drops through the air:
    # its highest point in the air is below where it was: no rise
    z = [0.15] * 5 + [0.14 - 0.005 * i for i in range(10)] + [0.08] * 5
    contact = [True] * 5 + [False] * 10 + [True] * 5
    (phase,) = airborne_phases(hand_made(z, contact))
    assert phase.head_rise_m == pytest.approx(0.0)
    assert not phase.is_jump


def test_each_jump_rises_from_its_own_crouch():
    # after the first jump the frog stays high (0.12 m) on the floor: a second
    # flight peaking at 0.13 m rises 1 cm from that crouch, not 5 cm from the start
    z = [0.08] * 3 + flight(8, 0.06) + [0.12] * 5 + flight(8, 0.01, ground=0.12) + [0.12] * 3
    contact = [True] * 3 + [False] * 8 + [True] * 5 + [False] * 8 + [True] * 3
    first, second = airborne_phases(hand_made(z, contact))
    assert first.is_jump and first.head_rise_m == pytest.approx(max(flight(8, 0.06)) - 0.08)
    assert second.head_rise_m == pytest.approx(max(flight(8, 0.01, ground=0.12)) - 0.12)
    assert not second.is_jump


def test_phases_at_the_episode_edges():
    # in the air from frame 0 and still in the air at the last frame
    z = flight(8, 0.05) + [0.08] * 5 + flight(8, 0.05)[:7]
    contact = [False] * 8 + [True] * 5 + [False] * 7
    phases = airborne_phases(hand_made(z, contact))
    assert [(p.first_frame, p.last_frame, p.is_jump) for p in phases] == [
        (0, 7, True),
        (13, 19, True),
    ]


def test_cumulative_distance_sums_frames_after_the_first():
    # the head sits 5 m from the light: 200 steps give 1000 m; frame 0 is not counted
    head_x = np.full(201, 0.0)
    head_x[0] = -100.0
    t = hand_made([0.05] * 201, [True] * 201, head_x=head_x)
    assert cumulative_distance(t) == pytest.approx(1000.0)


def test_a_trajectory_without_floor_contact_names_the_replay_command():
    t = hand_made([0.08] * 10, [True] * 10)
    t.floor_contact = None
    with pytest.raises(MetricsError, match="frog_addon replay"):
        episode_metrics(t)


@pytest.fixture(scope="module")
def replayed():
    compiled = mjcf.build_model(presets.paper_frog(), "muscle")
    length = ControlIO.of(compiled.layout, symmetric=True).network_shape(5).genome_length
    genome = np.random.default_rng(3).uniform(-6, 6, (5, length))
    return replay(compiled, genome, symmetric=True)


def test_a_replay_records_floor_contact_and_its_fitness_is_the_cumulative_distance(replayed):
    assert replayed.floor_contact.shape == (replayed.n_frames,)
    assert replayed.floor_contact[0]  # it starts sitting on the floor
    # any foot touching means the frog touches the floor
    assert np.all(replayed.floor_contact[replayed.foot_contact.any(axis=1)])
    assert cumulative_distance(replayed) == pytest.approx(replayed.fitness, rel=1e-12)
    assert episode_metrics(replayed).cumulative_distance_m == replayed.fitness


def test_floor_contact_saves_and_a_version_1_file_still_loads(replayed, tmp_path):
    json_path, npz_path = save_trajectory(replayed, tmp_path / "v2")
    np.testing.assert_array_equal(load_trajectory(json_path).floor_contact, replayed.floor_contact)
    # a version 1 file: no floor_contact array, version 1 in the JSON
    old = tmp_path / "v1"
    old.mkdir()
    with np.load(npz_path, allow_pickle=False) as archive:
        arrays = {name: archive[name] for name in archive.files if name != "floor_contact"}
    np.savez(old / "trajectory.npz", **arrays)
    meta = json.loads(json_path.read_text())
    meta["version"] = 1
    for newer in ("sha256", "genome_sha256", "arrays_sha256"):  # version 2's checksums
        del meta[newer]
    (old / "trajectory.json").write_text(json.dumps(meta))
    loaded = load_trajectory(old)
    assert loaded.floor_contact is None
    np.testing.assert_array_equal(loaded.head_position_m, replayed.head_position_m)
