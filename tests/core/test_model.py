"""The model's JSON form, its validation, and the command line."""

from __future__ import annotations

import copy
import dataclasses
import errno
import json
import os
import re

import mujoco
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from frog_addon.cli.main import main
from frog_addon.model.plausibility import MAX_MUSCLE_BODY_WEIGHTS, RANGES, creature_weight_n
from frog_addon.model.presets import paper_frog
from frog_addon.model.spec import (
    AttachmentPoint,
    Body,
    Eye,
    FrogSpec,
    HingeJoint,
    LightSource,
    SpecFormatError,
    VirtualMuscle,
    WrapCylinder,
    load_spec,
    mirror_name,
    save_spec,
    side_of_name,
    spec_from_json,
    spec_to_json,
)
from frog_addon.model.validation import ModelError, errors, validate
from frog_addon.sim.mjcf import build_model
from frog_addon.sim.variants import preset


def messages(spec) -> list[str]:
    return [str(p) for p in validate(spec)]


def one_problem_containing(spec, *fragments) -> str:
    found = [m for m in messages(spec) if all(f in m for f in fragments)]
    assert found, f"no problem mentions {fragments}: {messages(spec)}"
    return found[0]


# --- JSON ---------------------------------------------------------------------


def test_json_round_trip_is_exact():
    spec = paper_frog()
    assert spec_from_json(spec_to_json(spec)) == spec
    skeleton = paper_frog(control_mode="skeleton", symmetric=False)
    assert spec_from_json(spec_to_json(skeleton)) == skeleton


def test_save_and_load(tmp_path):
    spec = paper_frog()
    path = tmp_path / "frog.json"
    save_spec(spec, path)
    assert load_spec(path) == spec
    assert [p.name for p in tmp_path.iterdir()] == ["frog.json"]  # no temp file left


@pytest.mark.parametrize(
    ("edit", "fragment"),
    [
        (lambda d: d["spec"].__setitem__("name", 3), "spec.name: expected a string"),
        (
            lambda d: d["spec"]["bodies"][0].pop("semi_axes_m"),
            "spec.bodies[0].semi_axes_m: missing",
        ),
        (
            lambda d: d["spec"]["muscles"][3]["path"][0].__setitem__("body", None),
            "spec.muscles[3].path[0].body: expected a string",
        ),
        (
            lambda d: d["spec"]["joints"][1].__setitem__("range_rad", [0.1]),
            "spec.joints[1].range_rad: expected a list of 2 numbers",
        ),
        (lambda d: d["spec"].__setitem__("control_mode", "torque"), "'muscle' or 'skeleton'"),
        (lambda d: d["spec"].__setitem__("colour", "green"), "spec.colour: unknown field"),
        (lambda d: d.__setitem__("schema_version", 99), "'schema_version' is 99"),
        (lambda d: d.__setitem__("schema", "something.else"), "not a frog model file"),
        (lambda d: d["spec"]["environment"].__setitem__("episode_steps", 2.5), "an integer"),
    ],
)
def test_bad_json_names_the_field(edit, fragment):
    document = json.loads(spec_to_json(paper_frog()))
    edit(document)
    with pytest.raises(SpecFormatError) as caught:
        spec_from_json(json.dumps(document))
    assert fragment in str(caught.value)


def test_bad_json_reports_every_problem_at_once():
    document = json.loads(spec_to_json(paper_frog()))
    document["spec"]["name"] = 1
    document["spec"]["bodies"][2]["mass_kg"] = "heavy"
    del document["spec"]["eyes"]
    with pytest.raises(SpecFormatError) as caught:
        spec_from_json(json.dumps(document))
    assert len(caught.value.problems) == 3


def test_not_json_at_all():
    with pytest.raises(SpecFormatError, match="not valid JSON"):
        spec_from_json("{ nope")


def test_left_right_names():
    assert side_of_name("hip.L") == "left" and side_of_name("hip_R") == "right"
    assert side_of_name("torso") == "centre" and side_of_name("LR") == "centre"
    assert mirror_name("knee.L") == "knee.R" and mirror_name("foot-l") == "foot-r"
    assert mirror_name("torso") == "torso"


# --- validation: every bad input gives its message ----------------------------


@pytest.mark.parametrize("name", ["paper", "paper-v1"])
def test_the_paper_frog_is_valid(name):
    assert validate(preset(name)) == []


def test_an_unknown_servo_limit_is_named_with_the_known_ones():
    problems = validate(edited(servo_limit="springy"))
    assert any("servo limit 'springy'" in p.message and "muscle-envelope" in p.message
               for p in problems), problems


def edited(**changes):
    spec = copy.deepcopy(paper_frog())
    for path, value in changes.items():
        target = spec
        *parents, last = path.split("__")
        for part in parents:
            target = target[int(part)] if part.isdigit() else getattr(target, part)
        if last.isdigit():
            target[int(last)] = value
        else:
            setattr(target, last, value)
    return spec


def test_duplicate_and_empty_names():
    spec = paper_frog()
    spec.muscles[1].name = spec.muscles[0].name
    spec.joints[0].name = ""
    one_problem_containing(spec, "muscle 'hip_extensor.L'", "rename all but one")
    one_problem_containing(spec, "joint '#1'", "no name")


def test_tree_problems():
    spec = paper_frog()
    spec.bodies.append(Body("pebble", (0.01, 0.01, 0.01), (1.0, 0.0, 0.0)))
    one_problem_containing(spec, "2 roots", "pebble")
    spec = paper_frog()
    spec.joints[1].child = spec.joints[1].parent  # knee: child is its parent
    one_problem_containing(spec, "child 'thigh.L' is also its parent")
    spec = paper_frog()
    # a loop: the hip joined back under the shank
    spec.joints.append(
        HingeJoint("loop", "shank.L", "torso", (0, 0, 0), (0, 1, 0), (-1.0, 1.0))
    )
    one_problem_containing(spec, "loop")


def test_body_problems():
    spec = paper_frog()
    spec.bodies[3].semi_axes_m = (0.02, 0.0, 0.01)
    spec.bodies[4].semi_axes_m = (0.02, -0.01, 0.01)
    spec.bodies[5].mass_kg = -1.0
    one_problem_containing(spec, f"body '{spec.bodies[3].name}'", "semi-axis must be > 0")
    one_problem_containing(spec, f"body '{spec.bodies[4].name}'", "negatively scaled")
    one_problem_containing(spec, "mass -1.0 kg")


def test_joint_problems():
    spec = paper_frog()
    spec.joints[0].range_rad = (0.5, 0.5)
    spec.joints[1].initial_angle_rad = 3.0
    spec.joints[2].axis = (0.0, 0.0, 0.0)
    one_problem_containing(spec, "joint 'hip.L'", "range", "is empty")
    one_problem_containing(spec, "joint 'knee.L'", "initial angle", "outside its range")
    one_problem_containing(spec, "joint 'ankle.L'", "has no direction")


def test_muscle_problems():
    spec = paper_frog()
    spec.muscles[0].path = spec.muscles[0].path[:1]
    spec.muscles[1].path = [
        AttachmentPoint("thigh.L", (0, 0, 0)),
        AttachmentPoint("thigh.L", (0.01, 0, 0)),
    ]
    spec.muscles[2].path[1] = AttachmentPoint("shank.L", spec.muscles[2].path[0].position_m)
    spec.muscles[3].elastic_k_per_m = -1.0
    spec.muscles[4].viscous_b_s_per_m = -0.1
    spec.muscles[5].max_force_n = 0.0
    spec.muscles[6].natural_length_m = -0.02
    spec.muscles[7].path[0] = AttachmentPoint("", (0, 0, 0))
    spec.muscles[8].wraps = [WrapCylinder("elbow.X", 0.01, (0, 0, 0))]
    one_problem_containing(spec, "'hip_extensor.L'", "1 point(s)")
    one_problem_containing(spec, "'hip_flexor.L'", "all its points are on 'thigh.L'")
    one_problem_containing(spec, "'knee_extensor.L'", "at the same place")
    one_problem_containing(spec, "'knee_flexor.L'", "K (elastic, 1/m) is -1.0")
    one_problem_containing(spec, "'ankle_extensor.L'", "B (viscous, s/m) is -0.1")
    one_problem_containing(spec, "'ankle_flexor.L'", "U (maximum force, N) is 0.0; make it > 0")
    one_problem_containing(spec, "'tmt_extensor.L'", "L (natural length) is -0.02")
    one_problem_containing(spec, "'semimembranosus.L'", "hook the point to a body")
    one_problem_containing(spec, "'plantaris.L'", "joint 'elbow.X', which is no joint")


def test_world_problems():
    spec = paper_frog()
    spec.light = None
    spec.eyes = []
    one_problem_containing(spec, "no light source")
    one_problem_containing(spec, "no eyes")
    spec = paper_frog()
    spec.eyes[1] = dataclasses.replace(spec.eyes[1], side="left")
    one_problem_containing(spec, "2 left eye(s)")


def test_symmetry_problems():
    spec = paper_frog()
    spec.muscles = [m for m in spec.muscles if m.name != "plantaris.R"]
    spec.joints[0].name = "hip.Left"  # a centre name now: no partner needed
    one_problem_containing(spec, "muscle 'plantaris.L'", "no mirror partner 'plantaris.R'")
    one_problem_containing(spec, "joint 'hip.R'", "no mirror partner 'hip.L'")
    spec.symmetric = False
    assert not any("mirror partner" in m for m in messages(spec))


def test_every_problem_is_reported_not_only_the_first():
    spec = paper_frog()
    spec.light = None
    spec.muscles[0].max_force_n = -5.0
    spec.joints[3].range_rad = (1.0, -1.0)
    spec.bodies[6].semi_axes_m = (0.0, 0.0, 0.0)
    assert len(validate(spec)) == 4


def test_nothing_invalid_reaches_mujoco():
    spec = paper_frog()
    spec.bodies[2].semi_axes_m = (0.0, 0.01, 0.01)
    with pytest.raises(ModelError) as caught:
        build_model(spec)
    assert "semi-axis" in str(caught.value)


# --- random models (hypothesis) ------------------------------------------------


@st.composite
def creatures(draw):
    """A random valid creature: a tree of ellipsoids, hinges, muscles over
    each joint, eyes on the root, a light."""
    count = draw(st.integers(2, 6))
    coordinate = st.floats(-0.3, 0.3)
    size = st.floats(0.005, 0.08)
    bodies, joints, muscles = [], [], []
    for index in range(count):
        bodies.append(
            Body(
                f"b{index}",
                (draw(size), draw(size), draw(size)),
                (draw(coordinate), draw(coordinate), draw(st.floats(0.0, 0.5))),
                mass_kg=draw(st.none() | st.floats(0.01, 2.0)),
            )
        )
    for index in range(1, count):
        parent = draw(st.integers(0, index - 1))
        low = draw(st.floats(-3.0, 0.0))
        high = draw(st.floats(0.01, 3.0))
        axis = draw(
            st.tuples(coordinate, coordinate, coordinate).filter(
                lambda a: sum(x * x for x in a) > 1e-3
            )
        )
        joints.append(
            HingeJoint(
                f"j{index}", f"b{parent}", f"b{index}", bodies[index].position_m, axis,
                (low, high), initial_angle_rad=draw(st.floats(low, high)),
                damping_nms_per_rad=draw(st.floats(0.0, 0.1)),
            )
        )
        a = bodies[parent].position_m
        b = bodies[index].position_m
        muscles.append(
            VirtualMuscle(
                f"m{index}", "centre",
                [AttachmentPoint(f"b{parent}", a), AttachmentPoint(f"b{index}",
                 (b[0] + 0.01, b[1], b[2] + 0.02))],
                elastic_k_per_m=draw(st.floats(0.0, 50.0)),
                viscous_b_s_per_m=draw(st.floats(0.0, 5.0)),
                max_force_n=draw(st.floats(0.001, 1.0)),  # scaled to the weight below
                tendon_stiffness_n_per_m=draw(st.floats(0.0, 100.0)),
            )
        )
    root = bodies[0].position_m
    eyes = [
        Eye("eye.L", "left", "b0", (root[0], root[1] + 0.01, root[2])),
        Eye("eye.R", "right", "b0", (root[0], root[1] - 0.01, root[2])),
    ]
    spec = FrogSpec(
        "random", bodies, joints, muscles, LightSource((5.0, 0.0, 0.1)), eyes, "b0",
        control_mode=draw(st.sampled_from(["muscle", "skeleton"])),
    )
    # valid means plausible for this creature too: U up to the strongest
    # animal muscle's share of its weight (validation's warning bound)
    weight = creature_weight_n(spec)
    for muscle in muscles:
        muscle.max_force_n *= MAX_MUSCLE_BODY_WEIGHTS * weight
    return spec


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(creatures())
def test_random_valid_models_always_compile(spec):
    assert validate(spec) == []
    compiled = build_model(spec)
    assert compiled.model.nbody == len(spec.bodies) + 1
    data = mujoco.MjData(compiled.model)
    mujoco.mj_resetDataKeyframe(compiled.model, data, compiled.layout.initial_key)
    mujoco.mj_forward(compiled.model, data)
    assert compiled.model.nu == (
        len(spec.muscles) if spec.control_mode == "muscle" else len(spec.joints)
    )


CORRUPTIONS = [
    lambda s: setattr(s.bodies[0], "semi_axes_m", (0.0, 0.01, 0.01)),
    lambda s: setattr(s.bodies[-1], "mass_kg", 0.0),
    lambda s: setattr(s.joints[0], "range_rad", (1.0, -1.0)),
    lambda s: setattr(s.joints[0], "initial_angle_rad", 10.0),
    lambda s: setattr(s.joints[0], "child", s.joints[0].parent),
    lambda s: setattr(s.joints[0], "parent", "nowhere"),
    lambda s: setattr(s.joints[0], "axis", (0.0, 0.0, 0.0)),
    lambda s: setattr(s.muscles[0], "elastic_k_per_m", -1.0),
    lambda s: setattr(s.muscles[0], "max_force_n", 0.0),
    lambda s: setattr(s.muscles[0], "path", s.muscles[0].path[:1]),
    lambda s: setattr(s.muscles[0], "natural_length_m", 0.0),
    lambda s: s.bodies.append(dataclasses.replace(s.bodies[0], name="extra")),
    lambda s: s.joints.append(dataclasses.replace(s.joints[0], name="again")),
    lambda s: setattr(s, "light", None),
    lambda s: setattr(s, "eyes", []),
    lambda s: setattr(s, "head_body", "nobody"),
    lambda s: setattr(s.bodies[1], "name", s.bodies[0].name),
    lambda s: setattr(s.environment, "substeps", 0),
]


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(creatures(), st.lists(st.sampled_from(range(len(CORRUPTIONS))), min_size=1, max_size=3))
def test_random_invalid_models_give_the_validation_error(spec, corruption_ids):
    for index in corruption_ids:
        CORRUPTIONS[index](spec)
    problems = validate(spec)
    assert problems
    with pytest.raises(ModelError):
        build_model(spec)


# --- command line ---------------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "mode", "actuators"),
    [
        ("paper", "muscle", 22),
        ("paper", "skeleton", 42),  # each servo with its two envelope limiters
        ("paper-v1", "muscle", 22),
        ("paper-v1", "skeleton", 14),
    ],
)
def test_cli_exports_the_paper_frog(tmp_path, capsys, name, mode, actuators):
    out = tmp_path / f"frog_{mode}.xml"
    assert main(["export", "--preset", name, "--mode", mode, "-o", str(out)]) == 0
    model = mujoco.MjModel.from_xml_path(str(out))
    assert model.nu == actuators
    assert f"{actuators} actuators" in capsys.readouterr().out
    assert out.read_text() == build_model(preset(name, mode)).xml


def test_cli_round_trips_a_spec_and_validates_it(tmp_path, capsys):
    path = tmp_path / "frog.json"
    assert main(["spec", "--preset", "paper", "-o", str(path)]) == 0
    assert main(["validate", str(path)]) == 0
    # (warnings, if any, are counted after the muscles)
    assert "valid (16 bodies, 14 hinges, 22 muscles" in capsys.readouterr().out
    out = tmp_path / "frog.xml"
    assert main(["export", "--spec", str(path), "-o", str(out)]) == 0
    assert mujoco.MjModel.from_xml_path(str(out)).nu == 22


def test_cli_refuses_an_invalid_model_and_keeps_the_old_file(tmp_path, capsys):
    spec = paper_frog()
    spec.muscles[0].elastic_k_per_m = -3.0
    path = tmp_path / "bad.json"
    save_spec(spec, path)
    out = tmp_path / "frog.xml"
    out.write_text("previous export")
    assert main(["export", "--spec", str(path), "-o", str(out)]) == 2
    assert out.read_text() == "previous export"
    assert "K (elastic, 1/m) is -3.0" in capsys.readouterr().err
    assert main(["validate", str(path)]) == 2


def test_cli_reports_unreadable_files(tmp_path, capsys):
    assert main(["validate", str(tmp_path / "missing.json")]) == 2
    assert "cannot read the file" in capsys.readouterr().err
    assert main(["export", "-o", str(tmp_path / "x.xml")]) == 2
    assert "exactly one of --preset" in capsys.readouterr().err


def test_a_fifo_a_device_or_a_folder_as_the_model_file_is_an_error_line(tmp_path, capsys):
    """Not a hang (a FIFO no one writes to) nor a MemoryError (/dev/zero)."""
    fifo = tmp_path / "model.json"
    os.mkfifo(fifo)
    for path, kind in ((fifo, "a FIFO, not a regular file"),
                       ("/dev/zero", "a character device, not a regular file"),
                       (tmp_path, "cannot read the file: Is a directory")):
        assert main(["validate", str(path)]) == 2
        assert kind in capsys.readouterr().err
        assert main(["export", "--spec", str(path), "-o", str(tmp_path / "x.xml")]) == 2
        assert kind in capsys.readouterr().err
    assert not (tmp_path / "x.xml").exists()


def test_cli_export_targets_it_cannot_write_are_one_error_line(tmp_path, capsys, monkeypatch):
    a_file = tmp_path / "frog.json"
    a_file.write_text("{}")
    (tmp_path / "folder.xml").mkdir()
    for target, named, words in (
        (a_file / "x.xml", a_file, "a part of the path is a file, not a folder"),
        (tmp_path / "folder.xml", tmp_path / "folder.xml", "it is a folder; give a file's path"),
    ):
        assert main(["export", "--preset", "paper", "-o", str(target)]) == 2
        err = capsys.readouterr().err
        last = err.splitlines()[-1]  # after the paper frog's warnings
        assert last.startswith("error: ") and f", {named};" in last and words in last, err
        assert "Traceback" not in err
    real_open = os.open

    def read_only(path, flags, *args, **kwargs):  # root may write anywhere: as a user may not
        if flags & os.O_CREAT:
            raise PermissionError(errno.EACCES, "Permission denied", str(path))
        return real_open(path, flags, *args, **kwargs)

    monkeypatch.setattr(os, "open", read_only)
    assert main(["export", "--preset", "paper", "-o", str(tmp_path / "x.xml")]) == 2
    assert capsys.readouterr().err.splitlines()[-1] == (
        f"error: Permission denied, {tmp_path / 'x.xml'}; check the permissions there, or "
        "choose another path"
    )


# --- what validates exports: extreme numbers and names ----------------------------

EXTREME_FLOATS = (
    st.floats(allow_nan=True, allow_infinity=True)
    | st.sampled_from([0.0, -0.0, 5e-324, 1e-300, 1e-12, 1e-6, 1e6, 1e12, 1e300, -1e300])
    | st.sampled_from(sorted({bound for pair in RANGES.values() for bound in pair}))
)


def numeric_fields(spec):
    """(RANGES key or None, get, set) of every number of the paper frog a person could type."""
    fields = []

    def add(key, owner, name, index=None):
        def get():
            value = getattr(owner, name)
            return value if index is None else value[index]

        def put(new):
            if index is None:
                setattr(owner, name, new)
            else:
                value = list(getattr(owner, name))
                value[index] = new
                setattr(owner, name, tuple(value))

        fields.append((key, get, put))

    for body in spec.bodies[:3]:
        for k in range(3):
            add("semi_axis_m", body, "semi_axes_m", k)
            add("coordinate_m", body, "position_m", k)
        for k in range(4):
            add(None, body, "quaternion", k)
        add("mass_kg", body, "mass_kg")
        add("density_kg_m3", body, "density_kg_m3")
    for joint in spec.joints[:2]:
        for k in range(3):
            add(None, joint, "axis", k)
            add("coordinate_m", joint, "anchor_m", k)
        for k in range(2):
            add("angle_rad", joint, "range_rad", k)
        add("angle_rad", joint, "initial_angle_rad")
        add("joint_stiffness_nm_per_rad", joint, "stiffness_nm_per_rad")
        add("joint_damping_nms_per_rad", joint, "damping_nms_per_rad")
        add("servo_max_torque_nm", joint, "servo_max_torque_nm")
    for muscle in spec.muscles[:2]:
        for name in ("elastic_k_per_m", "viscous_b_s_per_m", "max_force_n", "natural_length_m",
                     "max_pull_n", "tendon_stiffness_n_per_m", "tendon_damping_ns_per_m"):
            add(name, muscle, name)
        for k in range(3):
            add("coordinate_m", muscle.path[0], "position_m", k)
    for k in range(3):
        add("coordinate_m", spec.light, "position_m", k)
    for k in range(4):
        add(None, spec.eyes[0], "quaternion", k)
    for name in ("gravity_m_s2", "friction", "control_step_s", "light_distance_m"):
        add(name, spec.environment, name)
    return fields


@st.composite
def extreme_frogs(draw):
    """The paper frog with a few numbers (extreme, or at the edges of their
    plausible range), integers and names changed."""
    spec = paper_frog(control_mode=draw(st.sampled_from(["muscle", "skeleton"])))
    spec.environment.episode_steps = 5
    fields = numeric_fields(spec)
    for _ in range(draw(st.integers(1, 4))):
        key, _get, put = fields[draw(st.integers(0, len(fields) - 1))]
        in_range = st.nothing() if key is None else st.floats(*RANGES[key])
        put(draw(EXTREME_FLOATS | in_range))
    if draw(st.booleans()):
        which = draw(st.sampled_from(["episode_steps", "substeps"]))
        setattr(spec.environment, which, draw(st.integers(-10, 10**13) | st.integers(1, 1000)))
    if draw(st.booleans()):
        kind = draw(st.sampled_from(["bodies", "joints", "muscles", "eyes"]))
        items = getattr(spec, kind)
        item = items[draw(st.integers(0, len(items) - 1))]
        item.name = draw(
            st.sampled_from(["world", "floor", "root", "light", "head", "torso", "eye", "0"])
            | st.text(max_size=12)
        )
    return spec


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(extreme_frogs())
def test_a_model_that_validates_exports_and_simulates(spec):
    problems = errors(validate(spec))  # warnings do not stop an export
    if problems:
        with pytest.raises(ModelError):
            build_model(spec)
        return
    compiled = build_model(spec)
    # every written number is finite (names are the user's: an eye may be "INF")
    numbers = re.sub(r'name="[^"]*"', "", compiled.xml).lower()
    assert "nan" not in numbers and "inf" not in numbers
    data = mujoco.MjData(compiled.model)
    mujoco.mj_resetDataKeyframe(compiled.model, data, compiled.layout.initial_key)
    mujoco.mj_forward(compiled.model, data)
    assert np.isfinite(data.qpos).all() and np.isfinite(data.qacc).all()


@pytest.mark.parametrize("end", [0, 1])
def test_every_number_at_the_ends_of_its_range_exports(end):
    for index in range(len(numeric_fields(paper_frog()))):
        spec = paper_frog()
        key, get, put = numeric_fields(spec)[index]
        if key is None or get() is None:
            continue
        put(RANGES[key][end])
        problems = [str(p) for p in errors(validate(spec))]
        # a number that changes another one's meaning may make that one wrong
        # (a range's end beyond the initial angle, a body's mass from its size)
        if problems:
            assert all(("outside" in p or "range" in p or "empty" in p) for p in problems), (
                key, problems)
            continue
        build_model(spec)


@pytest.mark.parametrize(
    "edit, fragment",
    [
        (lambda s: setattr(s.joints[0], "axis", (0.0, 1e300, 1e300)), "has length 1.41421e+300"),
        (lambda s: setattr(s.bodies[1], "mass_kg", 1e-300), "mass is 1e-300, outside the"
         " plausible range [1e-05, 10000] kg"),
        (lambda s: setattr(s.bodies[1], "semi_axes_m", (1e-300, 0.01, 0.01)),
         "[0.001, 10] m"),
        (lambda s: setattr(s.bodies[1], "quaternion", (0.0, 0.0, 0.0, 0.0)), "quaternion is zero"),
        (lambda s: setattr(s.environment, "episode_steps", 10**12), "[1, 100000]"),
        (lambda s: setattr(s.environment, "substeps", 10**6), "[1, 1000]"),
        (lambda s: setattr(s.muscles[0], "max_force_n", 1e9), "[1e-06, 100000] N"),
        (lambda s: setattr(s.joints[0], "range_rad", (-1e6, 1e6)), "beyond a full turn"),
        (lambda s: (setattr(s.eyes[0], "name", "0"), setattr(s.muscles[0], "name", "eye")),
         "MuJoCo site 'eye/0' would be both eye '0' and muscle 'eye''s point 1"),
        (lambda s: setattr(s.joints[0], "name", "root"), "MuJoCo joint 'root'"),
        # a muscle-envelope servo's limiter is an actuator named after its joint
        (lambda s: (setattr(s, "symmetric", False),
                    setattr(s.joints[1], "name", s.joints[0].name + "/positive_limit")),
         "MuJoCo actuator (skeleton mode) 'hip.L/positive_limit' would be both joint 'hip.L''s"
         " positive limiter and joint 'hip.L/positive_limit''s servo"),
        (lambda s: setattr(s.bodies[3], "name", "floor"), "MuJoCo geom 'floor'"),
        (lambda s: setattr(s.bodies[3], "name", "tab\there"), "control characters"),
    ],
)
def test_what_the_exporter_and_simulator_cannot_take_is_a_problem(edit, fragment):
    spec = paper_frog()
    edit(spec)
    problems = [str(p) for p in validate(spec)]
    assert any(fragment in p for p in problems), problems
    with pytest.raises(ModelError):
        build_model(spec)


def test_a_problem_list_of_a_huge_model_stays_short():
    spec = paper_frog()
    spec.bodies += [Body(f"pebble{i}", (0.0, 0.01, 0.01), (1.0, 0.0, 0.0))
                    for i in range(30_000)]
    problems = validate(spec)
    assert len(problems) > 30_000 and all(len(str(p)) < 400 for p in problems)
    message = str(ModelError(problems))
    assert len(message) < 20_000 and "more (fix these first)" in message


def test_absurd_json_numbers_and_nesting_are_format_errors(tmp_path):
    text = spec_to_json(paper_frog())
    huge = text.replace('"mass_kg": null', '"mass_kg": 1' + "0" * 400, 1)
    with pytest.raises(SpecFormatError, match="integer of about 401 digits"):
        spec_from_json(huge)
    with pytest.raises(SpecFormatError, match="nested too deeply"):
        spec_from_json("[" * 200_000 + "]" * 200_000)
    with pytest.raises(SpecFormatError, match="not readable JSON"):
        spec_from_json('{"a": ' + "1" * 5000 + "}")
