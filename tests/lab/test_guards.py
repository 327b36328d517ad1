"""The shipped physics measured with the lab's guards (lab/guards.py): the
frog comes to rest, the all-extensors pulse throws it, the servos reach
their ends, and the default settings stay within the guards' bounds of the
converged reference (docs/model.md, "Physics settings")."""

import math

import numpy as np
import pytest

from frog_addon.sim.mjcf import build_model
from frog_addon.sim.variants import preset
from lab import guards


@pytest.fixture(scope="module", params=["paper", "paper-v1"])
def spec(request):
    return preset(request.param)


@pytest.fixture(scope="module")
def muscle_frog(spec):
    return build_model(spec, "muscle")


@pytest.fixture(scope="module")
def skeleton_frog(spec):
    return build_model(spec, "skeleton")


@pytest.mark.parametrize("mode", ["muscle", "skeleton"])
def test_frog_settles_at_rest(spec, mode):
    resting = guards.rest(build_model(spec, mode), spec)
    assert np.all(np.isfinite(resting.joint_angles_rad))
    assert resting.torso_height_m > 0.03
    assert resting.deepest_penetration_m < 0.003, (
        f"penetration {resting.deepest_penetration_m * 1000:.1f} mm"
    )
    # settled: barely moving any more
    assert resting.fastest_dof < 0.2


def test_all_extensors_on_lifts_the_frog_off_the_floor(muscle_frog):
    jump = guards.extensor_jump(muscle_frog)
    assert jump.flight_s > 0.05, f"in the air for {jump.flight_s:.3f} s only"
    assert jump.head_rise_m > 0.03
    assert jump.head_forward_m > 0.05  # it jumped forwards


def test_skeleton_servos_reach_both_ends_of_every_range(spec, skeleton_frog):
    worst = guards.servo_reach(skeleton_frog, spec)
    assert worst < guards.SERVO_REACH_RAD, f"a servo stops {math.degrees(worst):.1f} deg short"


def _reference(spec, mode):
    return build_model(
        guards.with_substeps(spec, guards.REFERENCE_SUBSTEPS), mode, guards.REFERENCE_PHYSICS
    )


@pytest.mark.parametrize("mode", ["muscle", "skeleton"])
def test_default_physics_comes_to_rest_as_the_converged_reference(spec, mode):
    ours = guards.rest(build_model(spec, mode), spec)
    reference = guards.rest(_reference(spec, mode), spec)
    torso = abs(ours.torso_height_m - reference.torso_height_m)
    assert torso <= guards.REST_TORSO_M, f"torso {torso * 1000:.2f} mm off the reference"
    angle = np.abs(ours.joint_angles_rad - reference.joint_angles_rad).max()
    assert angle <= guards.REST_ANGLE_RAD, f"a joint {math.degrees(angle):.2f} deg off"


def test_default_physics_jumps_as_the_converged_reference(spec, muscle_frog):
    # (skeleton mode has no jump pulse: its servos hold angles, not forces)
    ours = guards.extensor_jump(muscle_frog)
    reference = guards.extensor_jump(_reference(spec, "muscle"))
    flight = abs(ours.flight_s / reference.flight_s - 1)
    assert flight <= guards.FLIGHT_RELATIVE, (
        f"flight {ours.flight_s:.4f} s against the reference's {reference.flight_s:.4f} s"
    )
    rise = abs(ours.head_rise_m / reference.head_rise_m - 1)
    assert rise <= guards.HEAD_RISE_RELATIVE, (
        f"head rise {ours.head_rise_m * 1000:.1f} mm against {reference.head_rise_m * 1000:.1f}"
    )
