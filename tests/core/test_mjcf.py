"""The MJCF of the paper frog (the shipped "paper" preset and "paper-v1"),
checked in MuJoCo itself."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from frogs import straight_arm

from frog_addon.model.muscle import muscle_force, muscle_law
from frog_addon.model.spec import (
    AttachmentPoint,
    Body,
    WrapCylinder,
)
from frog_addon.model.validation import validate
from frog_addon.sim.evaluation import ControlIO
from frog_addon.sim.mjcf import (
    build_model,
    initial_data,
    light_angles,
    tendon_jacobian,
)
from frog_addon.sim.variants import preset


@pytest.fixture(scope="module", params=["paper", "paper-v1"])
def spec(request):
    return preset(request.param)


def servo_actuators_per_joint(spec) -> int:
    """A servo alone, or a servo and its two limiters (muscle envelope)."""
    return 3 if spec.servo_limit == "muscle-envelope" else 1


def joint_commands(compiled, commands) -> np.ndarray:
    """Actuator controls from one command per joint (every servo's limiters
    get their joint's command, as the networks' outputs do)."""
    return ControlIO.of(compiled.layout, symmetric=False).controls(np.asarray([commands]))[0]


@pytest.fixture(scope="module")
def muscle_frog(spec):
    return build_model(spec, "muscle")


@pytest.fixture(scope="module")
def skeleton_frog(spec):
    return build_model(spec, "skeleton")


def test_paper_frog_has_the_papers_counts(spec, muscle_frog, skeleton_frog):
    assert len(spec.joints) == 14 and len(spec.muscles) == 22
    assert sum(m.side == "left" for m in spec.muscles) == 11
    assert muscle_frog.model.nu == 22 and muscle_frog.model.ntendon == 22
    assert skeleton_frog.model.nu == 14 * servo_actuators_per_joint(spec)
    assert skeleton_frog.model.ntendon == 0
    integrators = (mujoco.mjtIntegrator.mjINT_EULER, mujoco.mjtIntegrator.mjINT_IMPLICITFAST)
    for compiled, integrator, substeps in zip(
        (muscle_frog, skeleton_frog), integrators, (10, 10), strict=True
    ):
        model = compiled.model
        assert model.opt.integrator == integrator
        assert compiled.layout.substeps == substeps
        # the physics step divides the 1/60 s control step
        assert compiled.layout.substeps * model.opt.timestep == pytest.approx(1 / 60, rel=1e-12)
        hinges = [j for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE]
        assert len(hinges) == 14 and all(model.jnt_limited[j] for j in hinges)
        ellipsoids = model.geom_type == mujoco.mjtGeom.mjGEOM_ELLIPSOID
        assert ellipsoids.sum() == len(spec.bodies)


def test_layout_matches_the_controllers_sizes(spec, muscle_frog, skeleton_frog):
    muscle, skeleton = muscle_frog.layout, skeleton_frog.layout
    assert len(muscle.output_actuators(symmetric=True)) == 11
    assert len(muscle.output_actuators(symmetric=False)) == 22
    assert len(skeleton.output_actuators(symmetric=True)) == 7
    assert len(skeleton.input_joint_qposadr(symmetric=True)) == 7
    assert len(skeleton.input_joint_qposadr(symmetric=False)) == 14
    for group in muscle.output_actuators(symmetric=True):
        left, right = (muscle.actuator_names[i] for i in group)
        assert left.endswith(".L") and right == left[:-2] + ".R"
    np.testing.assert_array_equal(muscle.ctrl_range, np.tile([0.0, 1.0], (22, 1)))
    nu = 14 * servo_actuators_per_joint(spec)
    np.testing.assert_array_equal(skeleton.ctrl_range, np.tile([-1.0, 1.0], (nu, 1)))
    for group in skeleton.output_actuators(symmetric=True):
        # one joint's actuators on the left, then the same on the right
        half = len(group) // 2
        assert len(group) == 2 * servo_actuators_per_joint(spec)
        assert {skeleton.actuator_sources[i] for i in group[:half]} == {
            skeleton.actuator_sources[group[0]]
        }
        for left, right in zip(group[:half], group[half:], strict=True):
            name = skeleton.actuator_names[left]
            assert skeleton.actuator_names[right] == name.replace(".L", ".R")


def test_actuator_force_equals_the_papers_formula_clamping_included(spec, muscle_frog):
    model, layout = muscle_frog.model, muscle_frog.layout
    data = mujoco.MjData(model)
    rng = np.random.default_rng(7)
    laws = [
        muscle_law(spec, name, muscle_frog.natural_lengths_m[name])
        for name in layout.actuator_names
    ]
    clamped_low = clamped_high = 0
    for _ in range(200):
        mujoco.mj_resetDataKeyframe(model, data, layout.initial_key)
        for adr, joint in zip(layout.joint_qposadr, spec.joints, strict=True):
            data.qpos[adr] = rng.uniform(*joint.range_rad)
        data.qvel[:] = rng.normal(0.0, 6.0, model.nv)
        data.ctrl[:] = rng.uniform(-0.2, 1.2, model.nu)  # out of range too
        mujoco.mj_forward(model, data)
        for index, law in enumerate(laws):
            expected = muscle_force(
                data.ctrl[index], data.actuator_length[index], data.actuator_velocity[index], law
            )
            actual = -data.actuator_force[index]
            assert actual == pytest.approx(expected, rel=1e-9, abs=1e-12)
            clamped_low += expected == 0.0
            clamped_high += expected == law.max_pull_n
    # the random states exercised both clamps
    assert clamped_low > 0 and clamped_high > 0


def _crossed_joints(spec, muscle):
    """Joints on the tree path between consecutive points' bodies."""
    parent_joint = {j.child: j for j in spec.joints}
    welded = {b.name: b.welded_to for b in spec.bodies if b.welded_to}

    def ancestors(body):
        chain = [body]
        while body in parent_joint or body in welded:
            body = parent_joint[body].parent if body in parent_joint else welded[body]
            chain.append(body)
        return chain

    crossed = []
    for a, b in zip(muscle.path, muscle.path[1:], strict=False):
        up_a, up_b = ancestors(a.body), ancestors(b.body)
        common = next(x for x in up_a if x in up_b)
        for body in up_a[: up_a.index(common)] + up_b[: up_b.index(common)]:
            if body in parent_joint and parent_joint[body].name not in crossed:
                crossed.append(parent_joint[body].name)
    return crossed


def test_moment_arms_never_change_sign_over_a_joints_range(spec, muscle_frog):
    model = muscle_frog.model
    data = mujoco.MjData(model)
    checked = 0
    for muscle in spec.muscles:
        tendon = model.tendon(muscle.name).id
        for joint_name in _crossed_joints(spec, muscle):
            joint = spec.joint(joint_name)
            dof = model.joint(joint_name).dofadr[0]
            adr = model.joint(joint_name).qposadr[0]
            arms = []
            for angle in np.linspace(*joint.range_rad, 181):
                mujoco.mj_resetDataKeyframe(model, data, muscle_frog.layout.initial_key)
                data.qpos[adr] = angle
                mujoco.mj_forward(model, data)
                arms.append(tendon_jacobian(model, data)[tendon, dof])
            arms = np.array(arms)
            assert np.all(np.abs(arms) > 1e-5), (muscle.name, joint_name, np.abs(arms).min())
            assert np.all(np.sign(arms) == np.sign(arms[0])), (muscle.name, joint_name)
            checked += 1
    # 18 one-joint crossings (9 muscles a side) and 2 x 2 x 2 for the two-joint ones
    assert checked == 2 * (9 + 2 * 2)


def test_sensors_report_what_the_controller_reads(spec, muscle_frog):
    model, layout = muscle_frog.model, muscle_frog.layout
    data = initial_data(muscle_frog)
    head = data.site("head").xpos
    np.testing.assert_allclose(
        data.sensordata[layout.head_sensor_adr : layout.head_sensor_adr + 3], head
    )
    # the light is straight ahead, 5 m from the head; each eye looks 30 deg outwards
    assert np.linalg.norm(layout.light_position_m - head) == pytest.approx(5.0, abs=1e-9)
    left = data.sensordata[layout.eye_sensor_adr[0] : layout.eye_sensor_adr[0] + 3]
    right = data.sensordata[layout.eye_sensor_adr[1] : layout.eye_sensor_adr[1] + 3]
    (left_h, left_v), (right_h, right_v) = light_angles(left), light_angles(right)
    assert left_h == pytest.approx(-right_h, abs=1e-9)
    assert math.degrees(left_h) == pytest.approx(-30.0, abs=1.0)
    assert abs(left_v) < 0.02 and right_v == pytest.approx(left_v, abs=1e-9)
    for adr, qadr in zip(layout.joint_sensor_adr, layout.joint_qposadr, strict=True):
        assert data.sensordata[adr] == data.qpos[qadr]
    data.qvel[0] = 0.5  # moving forwards
    mujoco.mj_forward(model, data)
    velocity = data.sensordata[layout.velocity_sensor_adr : layout.velocity_sensor_adr + 3]
    assert velocity[0] == pytest.approx(0.5)


def test_light_angles():
    np.testing.assert_allclose(light_angles([1.0, 1.0, 0.0]), [math.pi / 4, 0.0])
    np.testing.assert_allclose(light_angles([0.0, 0.0, 2.0]), [0.0, math.pi / 2])
    assert light_angles(np.zeros((4, 2, 3))).shape == (4, 2, 2)


def test_mjcf_is_self_contained_and_recompiles(muscle_frog, tmp_path):
    assert "file=" not in muscle_frog.xml and "<include" not in muscle_frog.xml
    again = mujoco.MjModel.from_xml_string(muscle_frog.xml)
    assert again.nu == muscle_frog.model.nu and again.nkey == 1


def test_a_wrapping_cylinder_keeps_the_moment_arm_sign_over_the_joint():
    straight = build_model(straight_arm([]))
    wrapped = build_model(straight_arm([WrapCylinder("elbow", 0.012, (0.05, 0, 0.13))]))
    assert mujoco.mjtWrap.mjWRAP_CYLINDER in wrapped.model.wrap_type
    signs = {}
    for name, compiled in (("straight", straight), ("wrapped", wrapped)):
        model, data = compiled.model, mujoco.MjData(compiled.model)
        arms = []
        for angle in np.linspace(-2.0, 2.0, 101):
            data.qpos[7] = angle
            mujoco.mj_forward(model, data)
            arms.append(tendon_jacobian(model, data)[0, 6])
        signs[name] = set(np.sign(np.round(arms, 9)))
    # a straight muscle's moment arm flips over the joint; the wrapped one's never does
    assert len(signs["straight"]) > 1
    assert len(signs["wrapped"]) == 1


def test_a_wrap_must_sit_between_points_on_both_sides_of_its_joint():
    spec = straight_arm([WrapCylinder("elbow", 0.012, (0.05, 0, 0.13))])
    spec.bodies.append(Body("hand", (0.02, 0.01, 0.01), (0.17, 0.0, 0.1)))
    spec.muscles[0].path = [
        AttachmentPoint("upper", (-0.03, 0, 0.115)),
        AttachmentPoint("hand", (0.17, 0, 0.115)),
    ]
    assert any("no two consecutive points" in str(p) for p in validate(spec))


@pytest.fixture(scope="module")
def envelope_frogs():
    """The shipped frog's muscles, its envelope servos, and the same servos
    with paper-v1's constant caps."""
    envelope = preset("paper", "skeleton")
    constant = preset("paper", "skeleton")
    constant.servo_limit = "constant"
    return build_model(envelope, "muscle"), build_model(envelope), build_model(constant)


def _joint_state(compiled, joint_name, angle, speed, commands=None):
    model = compiled.model
    data = initial_data(compiled)
    joint = model.joint(joint_name)
    data.qpos[joint.qposadr[0]] = angle
    data.qvel[joint.dofadr[0]] = speed
    if commands is not None:
        data.ctrl[:] = commands
    mujoco.mj_forward(model, data)
    return data, joint.dofadr[0]


@pytest.mark.parametrize("joint_name", ["hip.L", "knee.L", "ankle.L"])
def test_an_envelope_servo_at_full_demand_is_as_strong_as_its_muscles_at_every_speed(
    envelope_frogs, joint_name
):
    muscles, servos, _ = envelope_frogs
    joint = muscles.model.joint(joint_name)
    initial = float(initial_data(muscles).qpos[joint.qposadr[0]])
    low, high = muscles.model.jnt_range[joint.id]
    for direction in (1.0, -1.0):
        data, dof = _joint_state(muscles, joint_name, initial, 0.0)
        arms = tendon_jacobian(muscles.model, data)[:, dof]
        pulling = (-np.sign(arms) == direction).astype(float)  # a pull F gives -F * arm
        for speed in (-8.0, -3.0, 0.0, 3.0, 8.0):
            wanted = _joint_state(muscles, joint_name, initial, speed, pulling)[0]
            command = np.full(14, direction)
            got = _joint_state(servos, joint_name, 0.5 * (low + high), speed,
                               joint_commands(servos, command))[0]
            assert got.qfrc_actuator[dof] == pytest.approx(
                wanted.qfrc_actuator[dof], rel=1e-9, abs=1e-12
            ), (direction, speed)


def test_an_envelope_servo_inside_its_limits_adds_nothing(envelope_frogs):
    """Unlike a joint damping, the envelope never brakes a servo that is not
    at its limit: it then gives what paper-v1's servo gives."""
    _, envelope, constant = envelope_frogs
    rng = np.random.default_rng(5)
    checked = 0
    for joint_name in ("hip.L", "knee.L", "ankle.L", "tmt.L"):
        joint = envelope.model.joint(joint_name)
        low, high = envelope.model.jnt_range[joint.id]
        servo = envelope.model.actuator(joint_name).id
        kp, kv = -envelope.model.actuator_biasprm[servo, 1:3]
        cap = min(envelope.servo_max_torques_nm[joint_name], 0.1)
        for _ in range(20):
            angle, speed = rng.uniform(low, high), rng.uniform(-2.0, 2.0)
            demand = rng.uniform(-0.3, 0.3) * cap
            target = angle + (demand + kv * speed) / kp
            if not low <= target <= high:
                continue
            command = np.zeros(14)
            command[list(envelope.layout.joint_names).index(joint_name)] = (
                (target - 0.5 * (low + high)) / (0.5 * (high - low))
            )
            torques = [
                _joint_state(c, joint_name, angle, speed, joint_commands(c, command))[0]
                .qfrc_actuator[joint.dofadr[0]]
                for c in (envelope, constant)
            ]
            assert torques[0] == pytest.approx(torques[1], abs=1e-12)
            assert torques[0] == pytest.approx(demand, abs=1e-9)
            checked += 1
    assert checked >= 40


def test_the_name_clash_check_knows_every_name_the_writer_gives(spec, muscle_frog, skeleton_frog):
    """validation's check of MJCF names (model.mjcf_names) lists every named
    element of both control modes' models, limiters included."""
    from frog_addon.model.mjcf_names import mjcf_names

    listed = {space: {name for name, _ in entries} for space, entries in mjcf_names(spec).items()}
    for mode, compiled in (("muscle", muscle_frog), ("skeleton", skeleton_frog)):
        model = compiled.model
        made = {
            "body": {model.body(i).name for i in range(model.nbody)},
            "geom": {model.geom(i).name for i in range(model.ngeom)},
            "joint": {model.joint(i).name for i in range(model.njnt)},
            "site": {model.site(i).name for i in range(model.nsite)},
            "sensor": {model.sensor(i).name for i in range(model.nsensor)},
            "tendon": {model.tendon(i).name for i in range(model.ntendon)},
            f"actuator ({mode} mode)": {model.actuator(i).name for i in range(model.nu)},
        }
        for space, names in made.items():
            assert names <= listed[space], (mode, space, sorted(names - listed[space]))
        assert len(made[f"actuator ({mode} mode)"]) == model.nu
