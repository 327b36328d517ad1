"""Joints that hold their limits (docs/model.md, "Joint limits"): every hinge
of both modes has the chosen solreflimit, solimplimit and margin; a model of
MuJoCo's own limits writes the MJCF it always did; driven hard into their
limits, the frog's joints stay within 2 degrees of their ranges at every
physics step; and older run folders and examples keep the limits they were
made with."""

from __future__ import annotations

import dataclasses
import math
import re

import mujoco
import numpy as np
import pytest

from frog_addon.model.spec import JointLimits
from frog_addon.model.validation import validate
from frog_addon.sim.metrics import RANGE_EXCESS_BOUND_RAD, beyond_range
from frog_addon.sim.mjcf import build_model
from frog_addon.sim.old_folders import recorded_joint_limits
from frog_addon.sim.physics_options import (
    DEFAULT_JOINT_LIMITS,
    MUJOCO_JOINT_LIMITS,
    joint_limits,
    same_joint_limits,
)
from frog_addon.sim.variants import preset

MODES = ("muscle", "skeleton")


def with_limits(spec, limits):
    return dataclasses.replace(
        spec, environment=dataclasses.replace(spec.environment, joint_limits=limits)
    )


@pytest.fixture(scope="module", params=["paper", "paper-v1"])
def spec(request):
    return preset(request.param)


@pytest.fixture(scope="module")
def frogs(spec):
    return {mode: build_model(spec, mode) for mode in MODES}


def hinges(model):
    return [j for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE]


@pytest.mark.parametrize("mode", MODES)
def test_every_hinge_has_the_chosen_limits_in_the_mjcf_and_in_mujoco(spec, frogs, mode):
    chosen = DEFAULT_JOINT_LIMITS[mode]
    assert joint_limits(spec, mode) == chosen  # the presets leave them to the mode
    compiled = frogs[mode]
    model = compiled.model
    assert len(hinges(model)) == len(spec.joints)
    for joint in hinges(model):
        assert model.jnt_limited[joint]
        np.testing.assert_allclose(model.jnt_solref[joint], chosen.solref, rtol=1e-11)
        np.testing.assert_allclose(model.jnt_solimp[joint], chosen.solimp, rtol=1e-11)
        assert model.jnt_margin[joint] == pytest.approx(chosen.margin_rad, rel=1e-11)
    # written on each hinge, read back as the same limits
    assert len(re.findall(r'<joint [^>]*type="hinge"', compiled.xml)) == len(spec.joints)
    assert same_joint_limits(recorded_joint_limits(compiled.xml), chosen)
    # the limit's time constant is at least MuJoCo's floor of two physics steps,
    # so refsafe never lengthens it: what is written is what acts
    assert chosen.solref[0] >= 2 * model.opt.timestep * (1 - 1e-9)


def test_mujocos_own_limits_write_the_mjcf_of_before(spec):
    """A run folder's model.xml of before the joint-limit settings compares
    equal with what today's writer makes of its spec and MuJoCo's limits."""
    for mode in MODES:
        xml = build_model(with_limits(spec, MUJOCO_JOINT_LIMITS), mode).xml
        for attribute in ("solreflimit", "solimplimit", "margin"):
            assert f" {attribute}=" not in xml
        assert recorded_joint_limits(xml) == MUJOCO_JOINT_LIMITS


def test_bad_joint_limits_are_reported_naming_what_to_change():
    spec = with_limits(preset("paper"), JointLimits((0.0, 1.0), (0.9, 1.5, 0.001, 0.5, 2.0),
                                                    -0.1))
    problems = [str(problem) for problem in validate(spec)]
    assert any("solref" in p and "time constant" in p for p in problems), problems
    assert any("solimp" in p and "d_width" in p for p in problems), problems
    assert any("margin" in p and ">= 0" in p for p in problems), problems


def run_and_measure(compiled, controls, lift_m, seconds):
    """The frog from its initial keyframe (raised by lift_m) with the controls
    `controls(t)` for `seconds`; the most any joint went past its range at any
    physics step (rad) and which joint."""
    model, layout = compiled.model, compiled.layout
    adr = list(layout.joint_qposadr)
    ranges = np.array([model.joint(name).range for name in layout.joint_names])
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, layout.initial_key)
    data.qpos[2] += lift_m
    mujoco.mj_forward(model, data)
    worst = np.zeros(len(adr))
    for step in range(round(seconds / model.opt.timestep)):
        data.ctrl[:] = controls(step * model.opt.timestep)
        mujoco.mj_step(model, data)
        worst = np.maximum(worst, beyond_range(data.qpos[adr], ranges))
    assert np.isfinite(data.qpos).all()
    index = int(np.argmax(worst))
    return float(worst[index]), layout.joint_names[index]


def test_muscles_at_full_pull_keep_every_joint_within_2_degrees_of_its_range(spec, frogs):
    """The muscle frog's joints driven into their limits as hard as its muscles
    can: every extensor on (the jump), every flexor on in the air, every
    muscle on while sitting, and extensors and flexors in turn every 0.25 s
    (each joint swung end to end); at MuJoCo's own limits they go far past."""
    compiled = frogs["muscle"]
    names = compiled.layout.actuator_names
    extensors = np.array([("extensor" in n or "plantaris" in n) for n in names], float)
    drives = {
        "the extensor pulse": (lambda t: extensors * (t < 0.2), 0.0),
        "every flexor, in the air": (lambda t: 1.0 - extensors, 0.3),
        "every muscle, sitting": (lambda t: np.ones(len(names)), 0.0),
        "extensors and flexors in turn": (
            lambda t: extensors if int(t / 0.25) % 2 == 0 else 1.0 - extensors, 0.0),
    }
    for what, (controls, lift) in drives.items():
        excess, joint = run_and_measure(compiled, controls, lift, 1.0)
        assert excess <= RANGE_EXCESS_BOUND_RAD, (
            f"{what}: {joint} {math.degrees(excess):.2f} deg past its range")
    soft = build_model(with_limits(spec, MUJOCO_JOINT_LIMITS), "muscle")
    excess, _ = run_and_measure(soft, drives["extensors and flexors in turn"][0], 0.0, 1.0)
    assert excess > 5 * RANGE_EXCESS_BOUND_RAD  # what the chosen limits are against


def test_servos_swung_end_to_end_keep_every_joint_within_2_degrees_of_its_range(frogs):
    """Every skeleton servo commanded from one end of its range to the other
    every 0.25 s, in the air and on the floor."""
    compiled = frogs["skeleton"]
    nu = compiled.model.nu
    def bang(t):
        return np.full(nu, 1.0 if int(t / 0.25) % 2 else -1.0)
    for lift in (0.3, 0.0):
        excess, joint = run_and_measure(compiled, bang, lift, 1.0)
        assert excess <= RANGE_EXCESS_BOUND_RAD, (
            f"lifted {lift} m: {joint} {math.degrees(excess):.2f} deg past its range")
