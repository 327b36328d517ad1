"""Moment arms, joint strength and the physics checks (analysis.py,
physics_checks.py), against MuJoCo's own tendon lengths and the muscle law
written out here."""

from __future__ import annotations

import csv
import dataclasses
import math

import mujoco
import numpy as np
import pytest
from frogs import straight_arm

from frog_addon.cli.main import main
from frog_addon.model.presets import paper_frog
from frog_addon.model.spec import WrapCylinder, save_spec
from frog_addon.model.validation import check, errors, validate
from frog_addon.sim import analysis, physics_checks
from frog_addon.sim.mjcf import build_model, initial_data
from frog_addon.sim.variants import preset


@pytest.fixture(scope="module")
def paper():
    spec = paper_frog()
    return spec, analysis.analyse(spec)


def _lengths_by_finite_difference(spec, joint_name, muscle_names, angles, step=1e-6):
    """Tendon lengths and -dl/dtheta (central differences) of the exported
    muscle-mode model, the joint moved from the initial keyframe."""
    compiled = build_model(spec, "muscle")
    model = compiled.model
    data = initial_data(compiled)
    key = data.qpos.copy()
    adr = model.joint(joint_name).qposadr[0]
    tendons = [model.tendon(name).id for name in muscle_names]

    def length_at(angle):
        data.qpos[:] = key
        data.qpos[adr] = angle
        mujoco.mj_forward(model, data)
        return data.ten_length[tendons].copy()

    lengths = np.array([length_at(a) for a in angles]).T
    arms = np.array(
        [-(length_at(a + step) - length_at(a - step)) / (2 * step) for a in angles]
    ).T
    return lengths, arms


def test_moment_arms_and_lengths_match_mujocos_tendon_lengths(paper):
    spec, report = paper
    checked = 0
    for curves in report.joints:
        if not curves.muscles:
            continue
        lengths, arms = _lengths_by_finite_difference(
            spec, curves.joint, curves.muscles, curves.angles_rad
        )
        np.testing.assert_allclose(curves.lengths_m, lengths, rtol=0, atol=1e-12)
        np.testing.assert_allclose(curves.moment_arms_m, arms, rtol=0, atol=1e-7)
        checked += len(curves.muscles)
    # 9 one-joint crossings a side and 2 two-joint muscles crossing 2 each
    assert checked == 2 * (9 + 2 * 2)


def test_pulls_and_torques_follow_the_paper_law(paper):
    spec, report = paper
    natural = build_model(spec, "muscle").natural_lengths_m
    for curves in report.joints:
        positive = np.zeros_like(curves.angles_rad)
        negative = np.zeros_like(curves.angles_rad)
        for row, name in enumerate(curves.muscles):
            muscle = spec.muscle(name)
            shortening = natural[name] - curves.lengths_m[row]
            # F = U z (1 - K x - B dx/dt) at z = 1, dx/dt = 0, pull only, at most 2 U
            pull = np.clip(muscle.max_force_n * (1 - muscle.elastic_k_per_m * shortening),
                           0.0, 2 * muscle.max_force_n)
            np.testing.assert_allclose(curves.pulls_n[row], pull, rtol=1e-12)
            torque = curves.moment_arms_m[row] * pull
            positive += np.where(torque > 0, torque, 0.0)
            negative += np.where(torque < 0, -torque, 0.0)
        np.testing.assert_allclose(curves.positive_torque_nm, positive, rtol=1e-12)
        np.testing.assert_allclose(curves.negative_torque_nm, negative, rtol=1e-12)
        flexing = negative if curves.flexes_towards < 0 else positive
        np.testing.assert_allclose(curves.flexing_torque_nm, flexing, rtol=1e-12)


def test_the_paper_frogs_flexors_and_extensors_are_named_by_their_action(paper):
    _, report = paper
    for curves in report.joints:
        for name in curves.muscles:
            stem = name.split(".")[0]
            if stem.endswith("_extensor"):
                assert curves.action(name) == "extensor", (curves.joint, name)
            elif stem.endswith("_flexor"):
                assert curves.action(name) == "flexor", (curves.joint, name)
    knee = report.joint("knee.L")
    assert knee.action("semimembranosus.L") == "flexor"
    assert report.joint("hip.L").action("semimembranosus.L") == "extensor"


@pytest.mark.parametrize("name", ["paper", "paper-v1"])
def test_skeleton_mode_reports_the_servo_caps(name):
    """The caps at rest: what the servo gives at full demand, not moving (the
    MJCF holds 12 significant digits)."""
    spec = preset(name, control_mode="skeleton")
    report = analysis.analyse(spec, ["knee.L", "wrist.L"])
    compiled = build_model(spec, "skeleton")
    model = compiled.model
    for curves in report.joints:
        joint = model.joint(curves.joint)
        low, high = model.jnt_range[joint.id]
        torques = []
        for command in (1.0, -1.0):
            data = initial_data(compiled)
            data.qpos[joint.qposadr[0]] = 0.5 * (low + high)  # far from either target
            data.ctrl[model.actuator_trnid[:, 0] == joint.id] = command
            mujoco.mj_forward(model, data)
            torques.append(data.qfrc_actuator[joint.dofadr[0]])
        np.testing.assert_allclose(curves.positive_torque_nm, torques[0], rtol=1e-9)
        np.testing.assert_allclose(curves.negative_torque_nm, -torques[1], rtol=1e-9)


def test_the_paper_frog_never_flips_and_has_no_physics_error(paper):
    spec, report = paper
    assert report.flips == ()
    assert errors(physics_checks.physics_problems(spec, report)) == []
    assert errors(physics_checks.validate_model(spec)) == []


def test_a_straight_muscle_across_a_hinge_is_an_error_naming_the_angle():
    spec = straight_arm()
    (flip,) = analysis.analyse(spec).flips
    # independently: r = -dl/dtheta is zero where the length is extremal
    angles = np.linspace(-2.0, 2.0, 4001)
    lengths, _ = _lengths_by_finite_difference(spec, "elbow", ["biceps"], angles)
    extremum = angles[np.argmax(lengths[0])]
    assert abs(flip.angle_rad - extremum) < math.radians(0.5)
    assert flip.changes_sign
    (problem,) = errors(physics_checks.validate_model(spec))
    assert problem.kind == "muscle" and problem.element == "biceps"
    assert "'elbow'" in problem.message and "changes sign" in problem.message
    assert f"{math.degrees(flip.angle_rad):.1f} deg" in problem.message
    assert "via point" in problem.message and "Wrap Cylinder" in problem.message
    with pytest.raises(physics_checks.ModelError):
        physics_checks.check_model(spec)
    # the structural check alone lets it compile (the analysis needs that)
    check(spec)


def test_a_moment_arm_that_nears_zero_without_flipping_is_an_error():
    spec = straight_arm()
    (flip,) = analysis.analyse(spec).flips
    # the range ends where the muscle passes over the axis
    spec.joints[0] = dataclasses.replace(spec.joints[0], range_rad=(-2.0, flip.angle_rad))
    report = analysis.analyse(spec)
    arms = report.joint("elbow").moment_arms_m[0]
    assert np.all(np.sign(arms[:-1]) == np.sign(arms[0]))
    (flip,) = report.flips
    assert abs(arms).min() < analysis.MIN_MOMENT_ARM_M
    assert not flip.changes_sign
    assert "mm of zero" in str(errors(physics_checks.validate_model(spec))[0])


def test_a_wrapping_cylinder_removes_the_flip():
    spec = straight_arm([WrapCylinder("elbow", 0.012, (0.05, 0, 0.13))])
    assert analysis.analyse(spec).flips == ()
    assert physics_checks.validate_model(spec) == []


def test_a_two_joint_muscle_is_checked_over_both_joints_together():
    spec = paper_frog()
    # the semimembranosus' knee crossing inserts on the shank's axis line, so
    # it flips at no single-joint sweep from the sitting pose, but the grid
    # still sweeps both of its joints
    report = analysis.analyse(spec, ["hip.L", "knee.L"])
    swept = analysis.crossed_joints(spec, spec.muscle("semimembranosus.L"))
    assert swept == ["hip.L", "knee.L"]
    assert report.flips == ()
    # a via point pulled onto the knee's axis makes it flip over the pair
    muscle = spec.muscle("semimembranosus.L")
    knee = spec.joint("knee.L")
    muscle.path[3] = dataclasses.replace(muscle.path[3], position_m=knee.anchor_m)
    flips = analysis.analyse(spec, ["hip.L", "knee.L"]).flips
    assert any(f.muscle == "semimembranosus.L" and f.joint == "knee.L" for f in flips)


def test_a_far_hinge_is_a_warning_that_does_not_block_export(tmp_path, capsys):
    spec = straight_arm([WrapCylinder("elbow", 0.012, (0.05, 0, 0.13))])
    # moved along its own axis: far from both bodies, the same motion
    spec.joints[0] = dataclasses.replace(spec.joints[0], anchor_m=(0.05, 0.3, 0.1))
    (warning,) = validate(spec)
    assert warning.severity == "warning" and warning.element == "elbow"
    assert "farther from both its bodies" in warning.message and "'upper'" in warning.message
    assert str(warning).startswith("warning: joint 'elbow'")
    check(spec)
    build_model(spec)
    path, out = tmp_path / "arm.json", tmp_path / "arm.xml"
    save_spec(spec, path)
    assert main(["validate", str(path)]) == 0
    assert main(["export", "--spec", str(path), "-o", str(out)]) == 0
    assert out.exists()
    assert "farther from both its bodies" in capsys.readouterr().err
    # a hinge where its bodies meet gets none
    assert validate(straight_arm()) == []


def test_a_joint_much_stronger_one_way_is_a_warning():
    def knee_problems(extensor_force):
        spec = paper_frog()
        for side in ("L", "R"):
            spec.muscle(f"knee_extensor.{side}").max_force_n = extensor_force
        report = analysis.analyse(spec, ["knee.L"])
        knee = report.joint("knee.L")
        at = knee.initial_angle_rad
        ratio = np.interp(at, knee.angles_rad, knee.flexing_torque_nm) / np.interp(
            at, knee.angles_rad, knee.extending_torque_nm
        )
        problems = physics_checks.physics_problems(spec, report)
        return ratio, [p for p in problems if p.kind == "joint"]

    weak_ratio, weak = knee_problems(20.0)
    strong_ratio, strong = knee_problems(200.0)
    assert weak_ratio > physics_checks.MAX_STRENGTH_RATIO > strong_ratio
    (warning,) = weak
    assert warning.severity == "warning" and warning.element == "knee.L"
    assert f"{weak_ratio:.1f} times" in warning.message
    assert strong == []


def test_cli_writes_the_paper_frogs_plot_and_csv(tmp_path, paper):
    _, report = paper
    png, table = tmp_path / "arms.png", tmp_path / "arms.csv"
    assert main(["moment-arms", "--preset", "paper", "--plot", str(png), "--csv", str(table)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with table.open() as stream:
        rows = list(csv.DictReader(stream))
    expected = sum(len(c.muscles) * len(c.angles_rad) for c in report.joints)
    assert len(rows) == expected
    knee = report.joint("knee.L")
    row = knee.muscles.index("knee_extensor.L")
    mine = [r for r in rows if r["joint"] == "knee.L" and r["muscle"] == "knee_extensor.L"]
    np.testing.assert_allclose([float(r["moment_arm_m"]) for r in mine],
                               knee.moment_arms_m[row], rtol=1e-8)
    np.testing.assert_allclose([float(r["joint_extending_torque_nm"]) for r in mine],
                               knee.extending_torque_nm, rtol=1e-8)
    assert {r["action"] for r in mine} == {"extensor"}


def test_cli_one_joint_and_a_flipping_model(tmp_path, capsys):
    path, table = tmp_path / "arm.json", tmp_path / "arm.csv"
    save_spec(straight_arm(), path)
    assert main(["moment-arms", "--spec", str(path), "--joint", "elbow", "--csv", str(table)]) == 2
    assert "changes sign" in capsys.readouterr().err
    assert table.exists()
    assert main(["export", "--spec", str(path), "-o", str(tmp_path / "arm.xml")]) == 2
    assert not (tmp_path / "arm.xml").exists()
    assert main(["validate", str(path)]) == 2
    assert main(["evolve", "--spec", str(path), "--out", str(tmp_path / "run")]) == 2
    assert not (tmp_path / "run").exists()
    assert "changes sign" in capsys.readouterr().err
    assert main(["moment-arms", "--spec", str(path), "--joint", "knee", "--csv", str(table)]) == 2
    assert "no joint named knee" in capsys.readouterr().err


def test_the_suggested_wrap_removes_a_flip_and_says_why_it_cannot():
    spec = straight_arm()
    wrap = analysis.suggested_wrap(spec, "biceps")
    assert wrap.joint == "elbow"
    # half the 15 mm the muscle passes above the axis, on that side
    assert math.isclose(wrap.radius_m, 0.0075, rel_tol=1e-9)
    assert wrap.side_point_m[2] > spec.joint("elbow").anchor_m[2]
    spec.muscles[0].wraps = [wrap]
    assert physics_checks.validate_model(spec) == []
    with pytest.raises(ValueError, match="does not cross joint 'knee'"):
        analysis.suggested_wrap(spec, "biceps", "knee")
    through = straight_arm()
    through.muscles[0].path[1] = dataclasses.replace(through.muscles[0].path[1],
                                                     position_m=(0.08, 0.0, 0.1))
    through.muscles[0].path[0] = dataclasses.replace(through.muscles[0].path[0],
                                                     position_m=(-0.03, 0.0, 0.1))
    with pytest.raises(ValueError, match="runs through joint 'elbow'"):
        analysis.suggested_wrap(through, "biceps")


def copies_of_the_paper_frogs_muscles(copies: int):
    """The paper frog with every muscle there `copies` times (renamed, the
    same path): a model whose muscle count grows while its joints stay."""
    spec = paper_frog()
    muscles = []
    for k in range(copies):
        for muscle in paper_frog().muscles:
            stem, side = muscle.name.rsplit(".", 1)
            name = muscle.name if k == 0 else f"{stem}_{k}.{side}"
            muscles.append(dataclasses.replace(muscle, name=name))
    spec.muscles = muscles
    return spec


def test_the_analysis_does_three_times_the_work_for_three_times_the_muscles(monkeypatch):
    """The work is the tendons computed: each measurement (MuJoCo's kinematics
    and tendons) computes every tendon of its model. With three times the
    muscles there are as many measurements, each of three times the tendons:
    every joint and joint pair is swept once for all the muscles it concerns,
    not once per muscle (which made it grow with their square)."""
    tendons_computed = []
    measure = analysis._Sweeper.measure

    def counted(self, probe):
        tendons_computed.append(self.model.ntendon)
        return measure(self, probe)

    monkeypatch.setattr(analysis._Sweeper, "measure", counted)
    measurements, work = [], []
    for copies in (1, 3):
        tendons_computed.clear()
        report = analysis.analyse(copies_of_the_paper_frogs_muscles(copies))
        assert report.flips == ()
        measurements.append(len(tendons_computed))
        work.append(sum(tendons_computed))
    assert measurements[0] == measurements[1], measurements
    assert work[1] == 3 * work[0], work


def test_the_analysis_reports_its_progress_a_sweep_at_a_time():
    """What the command line's progress bar shows: one step per joint swept
    and per joint pair swept together, up to the total."""
    spec = paper_frog()
    steps = []
    analysis.analyse(spec, progress=lambda done, total: steps.append((done, total)))
    total = steps[-1][1]
    assert steps == [(done, total) for done in range(1, total + 1)]
    assert total > len(spec.joints)  # the two-joint muscles' grids too


def test_validate_model_builds_the_probe_once(monkeypatch):
    """The moment-arm sweeps and the stiffness check share one probe (its
    validation, MJCF and compile are most of their cost)."""
    from frog_addon.sim import mjcf

    built = []
    build_probe = mjcf.build_probe

    def counted(spec):
        built.append(spec.name)
        return build_probe(spec)

    monkeypatch.setattr(mjcf, "build_probe", counted)
    monkeypatch.setattr(analysis, "build_probe", counted)
    monkeypatch.setattr(physics_checks, "build_probe", counted)
    assert errors(physics_checks.validate_model(paper_frog())) == []
    assert len(built) == 1
