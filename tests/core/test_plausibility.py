"""Checks that measure a model against itself: a hinge against its bodies'
surfaces, eyes and light against the head, forces against the creature's
weight, a replayed head's speed against what its muscles could give."""

import dataclasses
import math

import numpy as np
import pytest

from frog_addon.evolve.example_runs import load_example, shipped_examples
from frog_addon.model.placement import surface_gap_m
from frog_addon.model.plausibility import (
    MAX_MUSCLE_BODY_WEIGHTS,
    UNSTABLE_MUSCLE_BODY_WEIGHTS,
    creature_weight_n,
)
from frog_addon.model.presets import paper_frog
from frog_addon.model.spec import Body
from frog_addon.model.validation import errors, validate
from frog_addon.sim.metrics import (
    head_top_speed_m_s,
    implausible_speed_message,
    muscle_speed_bound_m_s,
)


def warnings_about(spec, fragment):
    return [p for p in validate(spec) if p.severity == "warning" and fragment in p.message]


def test_the_surface_gap_of_an_ellipsoid():
    body = Body("b", (0.05, 0.01, 0.02), (1.0, 2.0, 3.0),
                quaternion=(math.cos(0.4), 0.0, 0.0, math.sin(0.4)))
    assert surface_gap_m((1.0, 2.0, 3.0), body) == 0.0
    # along each rotated axis, the gap is the distance past the semi-axis
    for local, axis in (((1, 0, 0), 0.05), ((0, 1, 0), 0.01), ((0, 0, 1), 0.02)):
        angle = 0.8
        x, y, z = local
        world = (x * math.cos(angle) - y * math.sin(angle), x * math.sin(angle)
                 + y * math.cos(angle), z)
        point = tuple(c + (axis + 0.028) * w for c, w in zip((1.0, 2.0, 3.0), world, strict=True))
        assert surface_gap_m(point, body) == pytest.approx(0.028, abs=1e-9)
    # off the axes: the distance to the nearest of many surface points
    flat = Body("f", (0.1, 0.01, 0.02), (0.0, 0.0, 0.0))
    theta, phi = np.meshgrid(np.linspace(0, np.pi, 801), np.linspace(0, 2 * np.pi, 801))
    surface = np.stack([0.1 * np.sin(theta) * np.cos(phi), 0.01 * np.sin(theta) * np.sin(phi),
                        0.02 * np.cos(theta)], axis=-1)
    for point in ((0.05, 0.03, 0.0), (0.09, 0.02, 0.03), (-0.2, 0.0, 0.05)):
        nearest = np.min(np.linalg.norm(surface - np.asarray(point), axis=-1))
        assert surface_gap_m(point, flat) == pytest.approx(nearest, abs=2e-5)


def test_a_hinge_28_mm_outside_both_bodies_is_a_warning():
    spec = paper_frog()
    assert warnings_about(spec, "farther from both") == []
    knee = spec.joint("knee.L")
    # along its own axis: the same motion, >= 28 mm outside thigh and shank but
    # nearer their centres than their lengths (what the check measured before)
    index = spec.joints.index(knee)
    x, y, z = knee.anchor_m
    spec.joints[index] = dataclasses.replace(knee, anchor_m=(x, y + 0.036, z))
    bodies = {b.name: b for b in spec.bodies}
    assert all(surface_gap_m(spec.joints[index].anchor_m, bodies[n]) > 0.028
               for n in ("thigh.L", "shank.L"))
    (warning,) = warnings_about(spec, "farther from both")
    assert warning.element == "knee.L"
    assert "mm outside 'thigh.L'" in warning.message and "'shank.L'" in warning.message


def test_eyes_off_the_head_and_a_light_inside_a_body_are_warnings():
    spec = paper_frog()
    assert [p for p in validate(spec) if p.kind in ("eye", "light")] == []
    head = spec.body(spec.head_body)
    eye = spec.eyes[1]
    spec.eyes[1] = dataclasses.replace(eye, body="torso")
    assert warnings_about(spec, "the eyes are on 2 bodies")
    (off,) = [p for p in validate(spec) if p.kind == "eye"]
    assert off.severity == "warning" and off.element == eye.name
    assert "not on the head" in off.message
    spec = paper_frog()
    spec.light = dataclasses.replace(spec.light, position_m=head.position_m)
    (inside,) = [p for p in validate(spec) if p.kind == "light"]
    assert inside.severity == "warning" and f"inside body {head.name!r}" in inside.message


def test_muscle_forces_are_measured_against_the_creatures_weight():
    spec = paper_frog()
    weight = creature_weight_n(spec)
    assert weight == pytest.approx(0.54716 * 9.80665, rel=1e-4)
    assert not [p for p in validate(spec) if "creature's weight" in p.message]
    muscle = spec.muscles[0]
    for factor, severity in ((0.9 * MAX_MUSCLE_BODY_WEIGHTS, None),
                             (1.5 * MAX_MUSCLE_BODY_WEIGHTS, "warning"),
                             (2.0 * UNSTABLE_MUSCLE_BODY_WEIGHTS, "error")):
        spec.muscles[0] = dataclasses.replace(muscle, max_force_n=factor * weight)
        found = [p for p in validate(spec) if "creature's weight" in p.message]
        assert [p.severity for p in found] == ([severity] if severity else [])
        if found:
            assert found[0].element == muscle.name and "make it at most" in found[0].message
    # the limit itself is plausible, and the value the message suggests, typed back, is too
    for heavier in (1.0, 1.9188, 3.7, 19.2):  # weights whose limit / weight rounds up
        spec = paper_frog()
        spec.bodies[0] = dataclasses.replace(
            spec.bodies[0], mass_kg=(spec.bodies[0].mass_kg or 0.1) * heavier)
        limit = MAX_MUSCLE_BODY_WEIGHTS * creature_weight_n(spec)
        spec.muscles[0] = dataclasses.replace(muscle, max_force_n=limit)
        assert not [p for p in validate(spec) if "creature's weight" in p.message]
        spec.muscles[0] = dataclasses.replace(muscle, max_force_n=limit * 1.01)
        (found,) = [p for p in validate(spec) if "creature's weight" in p.message]
        suggested = float(found.message.rsplit("make it at most ", 1)[1].split(" N")[0])
        assert 0.99 * limit <= suggested <= limit
        spec.muscles[0] = dataclasses.replace(muscle, max_force_n=suggested)
        assert not [p for p in validate(spec) if "creature's weight" in p.message]
    # the same U on a creature ten times lighter is ten times stronger
    spec = paper_frog()
    spec.muscles[0] = dataclasses.replace(muscle, max_force_n=0.5 * UNSTABLE_MUSCLE_BODY_WEIGHTS
                                          * weight)
    assert not errors(validate(spec))
    spec.bodies = [dataclasses.replace(b, mass_kg=None, density_kg_m3=b.density_kg_m3 / 10)
                   if b.mass_kg is None else dataclasses.replace(b, mass_kg=b.mass_kg / 10)
                   for b in spec.bodies]
    assert [p.element for p in errors(validate(spec))] == [muscle.name]


def test_a_head_faster_than_its_muscles_can_throw_it_is_named():
    example = load_example(next(p for p in shipped_examples() if p.name == "paper-muscle"))
    trajectory = example.replay()
    bound = muscle_speed_bound_m_s(example.spec)
    assert head_top_speed_m_s(trajectory) < bound / 5
    assert implausible_speed_message(trajectory, example.spec) is None
    # the head flying 21.7 m in 0.5 s, as on an unstable model
    head = trajectory.head_position_m.copy()
    frames = round(0.5 / trajectory.control_step_s)
    head[-frames:, 0] += np.linspace(0.0, 21.7, frames)
    flying = dataclasses.replace(trajectory, head_position_m=head)
    message = implausible_speed_message(flying, example.spec)
    assert message is not None and "numerically unstable" in message
    assert f"({bound:.3g} m/s)" in message


def test_a_run_where_every_simulation_diverged_says_so_not_best_inf(tmp_path, capsys):
    from frog_addon.cli.main import main
    from frog_addon.model.spec import save_spec

    spec = paper_frog()
    spec.environment.episode_steps = 30
    weight = creature_weight_n(spec)
    # every muscle at 50 body weights: below the warning, but the probe's
    # every episode diverged (docs/model.md, "Plausible strength")
    spec.muscles = [dataclasses.replace(m, max_force_n=50 * weight) for m in spec.muscles]
    assert not errors(validate(spec))
    path = tmp_path / "strong.json"
    save_spec(spec, path)
    status = main(["evolve", "--spec", str(path), "--out", str(tmp_path / "run"),
                   "--generations", "1", "--hidden", "2", "--subpop-size", "4", "--trials", "1",
                   "--threads", "1"])
    captured = capsys.readouterr()
    assert status == 3
    assert "no best fitness (every simulation diverged)" in captured.out
    assert "inf" not in captured.out
    assert "the model is unstable" in captured.err


def test_a_joint_too_stiff_for_the_physics_step_is_refused():
    from frog_addon.sim.physics_checks import (
        STIFFNESS_UNSTABLE,
        STIFFNESS_WARNING,
        stiffness_ratios,
        validate_model,
    )

    spec = paper_frog()
    ratios = stiffness_ratios(spec)
    assert max(ratio for ratio, _ in ratios.values()) < 0.02  # the shipped frog: far below
    assert not [p for p in validate_model(spec) if "physics step" in p.message]
    _, unit = ratios["tmt.L"]
    index = next(i for i, j in enumerate(spec.joints) if j.name == "tmt.L")
    for factor, severity in ((0.5 * (STIFFNESS_WARNING + STIFFNESS_UNSTABLE), "warning"),
                             (2 * STIFFNESS_UNSTABLE, "error")):
        spec.joints[index] = dataclasses.replace(spec.joints[index],
                                                 stiffness_nm_per_rad=factor * unit)
        found = [p for p in validate_model(spec) if "physics step" in p.message]
        assert [(p.element, p.severity) for p in found] == [("tmt.L", severity)]
        assert "make it at most" in found[0].message
