"""MJCF import (sim/mjcf_import/): the add-on's own exports come back as the
same MJCF; foreign models (gymnasium's, from the installed package) compile
after import and export with MuJoCo's bodies, joints, ranges, masses and
inertias; every element the add-on cannot hold is named, and --strict refuses."""

import importlib.util
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from frog_addon.cli.main import main
from frog_addon.model.spec import load_spec
from frog_addon.sim import mjcf
from frog_addon.sim.mjcf_import import MJCFImportError, import_mjcf
from frog_addon.sim.variants import PRESETS

FOREIGN = ("hopper", "walker2d", "half_cheetah", "ant", "swimmer", "humanoid")


def gymnasium_assets() -> Path:
    """gymnasium's MuJoCo models, from the installed package (not imported:
    only its files are needed)."""
    found = importlib.util.find_spec("gymnasium")
    assert found is not None, (
        "gymnasium is not installed: it is in requirements/*.txt; run tools/setup_venvs.sh")
    return Path(found.origin).parent / "envs" / "mujoco" / "assets"


@pytest.mark.parametrize("mode", ["muscle", "skeleton"])
@pytest.mark.parametrize("preset", list(PRESETS))
def test_every_preset_comes_back_as_the_same_mjcf(preset, mode, tmp_path):
    compiled = mjcf.build_model(PRESETS[preset](mode, symmetric=(preset != "paper-v1")), mode)
    path = mjcf.write_mjcf(compiled, tmp_path / "frog.xml")
    spec, report = import_mjcf(path, strict=True)
    again = mjcf.build_model(spec, mode)
    # numbers to 1e-9 relative, every element and attribute (mjcf_differences)
    assert mjcf.mjcf_differences(compiled.xml, again.xml, limit=100) == []
    assert report.unsupported == []
    assert spec.control_mode == mode


def _principal(model, body):
    return np.sort(model.body_inertia[body])


@pytest.mark.parametrize("name", FOREIGN)
def test_foreign_models_keep_masses_inertias_joints_and_ranges(name, tmp_path):
    path = gymnasium_assets() / f"{name}.xml"
    original = mujoco.MjModel.from_xml_path(str(path))
    spec, report = import_mjcf(path)
    exported = mjcf.build_model(spec)
    model = exported.model
    # an unnamed body is named body<id> (ant's legs)
    body_id = {original.body(i).name or f"body{i}": i for i in range(1, original.nbody)}
    assert {b.name for b in spec.bodies} <= set(body_id)
    data0, data1 = mujoco.MjData(original), mujoco.MjData(model)
    mujoco.mj_forward(original, data0)
    mujoco.mj_forward(model, data1)
    # the exported root sits where the original's centre of mass was: compare
    # every body's centre of mass relative to the root's
    root0, root1 = body_id[spec.bodies[0].name], model.body(spec.bodies[0].name).id
    for body in spec.bodies:
        i, j = body_id[body.name], model.body(body.name).id
        assert math.isclose(model.body_mass[j], original.body_mass[i], rel_tol=1e-6)
        np.testing.assert_allclose(_principal(model, j), _principal(original, i), rtol=1e-6,
                                   atol=1e-9)
        np.testing.assert_allclose(data1.xipos[j] - data1.xipos[root1],
                                   data0.xipos[i] - data0.xipos[root0], atol=1e-6)
    for joint in spec.joints:
        # half_cheetah's joints share their bodies' names: Blender needs one each
        i = original.joint(report.renamed.get(joint.name, joint.name)).id
        j = model.joint(joint.name).id
        assert original.jnt_type[i] == mujoco.mjtJoint.mjJNT_HINGE
        if original.jnt_limited[i]:
            ref = original.qpos0[original.jnt_qposadr[i]]
            np.testing.assert_allclose(model.jnt_range[j], original.jnt_range[i] - ref, atol=1e-6)
        np.testing.assert_allclose(data1.xaxis[j], data0.xaxis[i], atol=1e-6)
        np.testing.assert_allclose(data1.xanchor[j] - data1.xipos[root1],
                                   data0.xanchor[i] - data0.xipos[root0], atol=1e-6)
        assert math.isclose(model.jnt_stiffness[j], original.jnt_stiffness[i], abs_tol=1e-9)
        assert math.isclose(model.dof_damping[model.jnt_dofadr[j]],
                            original.dof_damping[original.jnt_dofadr[i]], abs_tol=1e-9)
    # every hinge of the file is imported or named as not imported
    hinges = {original.joint(i).name for i in range(original.njnt)
              if original.jnt_type[i] == mujoco.mjtJoint.mjJNT_HINGE}
    named = " ".join(report.unsupported + report.changed)
    imported = {report.renamed.get(j.name, j.name) for j in spec.joints}
    assert all(h in imported or repr(h) in named for h in hinges)
    assert "equivalent-inertia ellipsoid" in report.message()


def test_humanoid_names_every_joint_and_tendon_it_cannot_hold():
    _, report = import_mjcf(gymnasium_assets() / "humanoid.xml")
    for element in ("'abdomen_y' (hinge)", "'right_hip_z' (hinge)", "fixed tendon 'left_hipknee'",
                    "actuator 'left_shoulder2'"):
        assert any(element in line for line in report.unsupported), element
    with pytest.raises(MJCFImportError, match="--strict"):
        import_mjcf(gymnasium_assets() / "humanoid.xml", strict=True)


PLANTED = """
<mujoco model="planted">
  <worldbody>
    <geom name="ground" type="plane" size="5 5 0.1"/>
    <geom name="wall" type="box" pos="3 0 0.5" size="0.1 1 0.5"/>
    <body name="torso" pos="0 0 0.5">
      <freejoint name="root"/>
      <geom name="torso_geom" type="capsule" size="0.05 0.2" euler="0 90 0"/>
      <geom name="hip_wrap" type="cylinder" size="0.02 0.02" pos="-0.2 0 0" zaxis="0 1 0"
            contype="0" conaffinity="0" mass="0"/>
      <site name="s_side" pos="-0.2 0 0.05"/>
      <site name="s0" pos="0.1 0 0.05"/>
      <site name="lonely" pos="0 0 0.1"/>
      <body name="thigh" pos="-0.2 0 0">
        <joint name="hip" type="hinge" axis="0 1 0" range="-60 60" ref="20" stiffness="2"
               springref="20" damping="0.1"/>
        <geom name="thigh_geom" type="ellipsoid" size="0.1 0.03 0.03" pos="-0.1 0 0" mass="0.5"/>
        <site name="s1" pos="-0.15 0 0.03"/>
      </body>
      <body name="slider" pos="0.2 0 0">
        <joint name="slide_x" type="slide" axis="1 0 0" range="-0.1 0.1"/>
        <geom type="box" size="0.03 0.03 0.03"/>
      </body>
      <body name="ball_arm" pos="0 0.1 0">
        <joint name="shoulder_ball" type="ball"/>
        <geom type="sphere" size="0.03"/>
        <site name="s2" pos="0 0.05 0"/>
      </body>
      <body name="twojoints" pos="0 -0.1 0">
        <joint name="j_a" type="hinge" axis="1 0 0" range="-30 30"/>
        <joint name="j_b" type="hinge" axis="0 0 1"/>
        <geom type="sphere" size="0.03"/>
      </body>
    </body>
    <body name="second" pos="2 0 0.3">
      <freejoint name="second_root"/>
      <geom type="sphere" size="0.05"/>
      <site name="pulley_site" pos="0 0 0.05"/>
    </body>
    <flexcomp name="sheet" type="grid" count="2 2 1" spacing="0.05 0.05 0.05" pos="0 -1 1"
              dim="2"/>
  </worldbody>
  <equality>
    <weld name="glue" body1="second" body2="torso"/>
  </equality>
  <tendon>
    <spatial name="hip_muscle">
      <site site="s0"/>
      <geom geom="hip_wrap" sidesite="s_side"/>
      <site site="s1"/>
    </spatial>
    <spatial name="ball_muscle">
      <site site="s0"/>
      <site site="s2"/>
    </spatial>
    <spatial name="to_second">
      <site site="s0"/>
      <site site="pulley_site"/>
    </spatial>
    <fixed name="coupling"><joint joint="hip" coef="1"/><joint joint="j_a" coef="1"/></fixed>
  </tendon>
  <actuator>
    <motor name="hip_motor" joint="hip" gear="10" ctrlrange="-1 1"/>
    <position name="j_a_servo" joint="j_a" kp="50" forcerange="-3 3"/>
    <motor name="slide_motor" joint="slide_x" gear="5"/>
    <motor name="site_thruster" site="s0" gear="1 0 0 0 0 0"/>
    <muscle name="real_muscle" tendon="ball_muscle"/>
  </actuator>
</mujoco>
"""

# One of each kind the add-on cannot hold, as the report names it.
PLANTED_UNSUPPORTED = (
    "joint 'slide_x' (slide)",
    "joint 'shoulder_ball' (ball)",
    "joint 'j_b' (hinge) on body 'twojoints': a second joint",
    "body 'second' and what hangs from it (a second creature",
    "equality constraint glue (weld)",
    "flex sheet",
    "fixed tendon 'coupling'",
    "tendon 'to_second': it reaches a body outside the creature",
    "actuator 'slide_motor': drives joint 'slide_x' (slide), which is not imported",
    "actuator 'site_thruster': drives a site transmission",
    "actuator 'real_muscle' on tendon 'ball_muscle': not the add-on's muscle law",
    "geom 'wall' fixed to the world",
)


def test_each_unsupported_kind_is_named_and_the_rest_imported(tmp_path):
    path = tmp_path / "planted.xml"
    path.write_text(PLANTED)
    spec, report = import_mjcf(path)
    message = report.message()
    for item in PLANTED_UNSUPPORTED:
        assert item in message, item
    assert len(report.unsupported) >= len(PLANTED_UNSUPPORTED)
    assert "sites on no tendon not kept (lonely)" in message
    assert [j.name for j in spec.joints] == ["hip", "j_a"]
    # angles count from the modelled pose (the hinge's ref, 20 degrees)
    assert spec.joint("hip").range_rad == pytest.approx((math.radians(-80), math.radians(40)))
    assert spec.joint("hip").stiffness_nm_per_rad == 2.0
    assert spec.joint("hip").servo_max_torque_nm == pytest.approx(10.0)  # gear x ctrl
    assert spec.joint("j_a").servo_max_torque_nm == pytest.approx(3.0)  # the force limit
    (hip_muscle,) = [m for m in spec.muscles if m.name == "hip_muscle"]
    assert [w.joint for w in hip_muscle.wraps] == ["hip"]
    # the wrapped tendon's length as MuJoCo has it, in the file and after export
    lengths = []
    for model in (mujoco.MjModel.from_xml_path(str(path)), mjcf.build_probe(spec).model):
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        lengths.append(float(data.ten_length[model.tendon("hip_muscle").id]))
    assert lengths[1] == pytest.approx(lengths[0], rel=1e-6)
    with pytest.raises(MJCFImportError) as refused:
        import_mjcf(path, strict=True)
    for item in PLANTED_UNSUPPORTED:
        assert item in str(refused.value) or "more" in str(refused.value), item


def test_a_composite_is_named_where_mujoco_refuses_it(tmp_path):
    path = tmp_path / "rope.xml"
    path.write_text("<mujoco><worldbody><composite type='cable' prefix='rope' count='4 1 1'/>"
                    "</worldbody></mujoco>")
    with pytest.raises(MJCFImportError, match="composite 'rope'"):
        import_mjcf(path)


def test_cli_imports_and_bad_input_is_an_error_line(tmp_path, capsys):
    for name in FOREIGN:
        out = tmp_path / f"{name}.json"
        assert main(["import-mjcf", str(gymnasium_assets() / f"{name}.xml"), "-o", str(out)]) == 0
        assert f"wrote {out}" in capsys.readouterr().out
        mjcf.build_model(load_spec(out))  # the JSON written compiles
    assert main(["import-mjcf", str(gymnasium_assets() / "hopper.xml"), "-o", str(out)]) == 0
    spec = load_spec(out)
    assert [j.name for j in spec.joints] == ["thigh_joint", "leg_joint", "foot_joint"]
    captured = capsys.readouterr()
    assert "rootx' (slide)" in captured.err and "camera 'track'" in captured.err
    not_xml = tmp_path / "notes.txt"
    not_xml.write_text("hello")
    not_mjcf = tmp_path / "other.xml"
    not_mjcf.write_text("<robot name='r'/>")
    broken = tmp_path / "broken.xml"
    broken.write_text("<mujoco><worldbody><geom type='bogus'/></worldbody></mujoco>")
    for path, words in ((tmp_path / "none.xml", "no such file"), (not_xml, "not MJCF"),
                        (not_mjcf, "not MJCF: its top element is <robot>"),
                        (broken, "MuJoCo cannot load it: XML Error")):
        target = tmp_path / "never.json"
        assert main(["import-mjcf", str(path), "-o", str(target)]) == 2
        error = capsys.readouterr().err
        assert error.startswith("error: ") and words in error and "Traceback" not in error
        assert not target.exists()
    humanoid = gymnasium_assets() / "humanoid.xml"
    assert main(["import-mjcf", str(humanoid), "-o", str(tmp_path / "h.json"), "--strict"]) == 2
    assert "--strict" in capsys.readouterr().err
