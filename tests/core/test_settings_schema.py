"""Every command line option of a setting agrees with its field
(frog_addon/model/schema.py): its default, choices and help, which prints
the field's live default; every option of every command is either one of
them or listed below as no setting, so a new option must be one or the
other; a field copied into another settings class (CompareSettings from
RunSettings) is the same setting; validation's ranges and the settings'
own checks are the fields'."""

import argparse
import dataclasses

import pytest

from frog_addon.cli.main import build_parser
from frog_addon.evolve.run_settings import ALGORITHM_CHOICES, RunSettings, SessionSettings
from frog_addon.experiment.settings import MODES, CompareError, CompareSettings
from frog_addon.model import plausibility
from frog_addon.model.schema import (
    bounds,
    choice_ids,
    default_of,
    default_text,
    first_problem,
    integer_problem,
    option_help,
    setting_of,
    settings_of,
    start_of,
)
from frog_addon.model.spec import (
    CONTROL_MODES,
    SERVO_LIMITS,
    Body,
    Environment,
    FrogSpec,
    HingeJoint,
    VirtualMuscle,
    WrapCylinder,
)
from frog_addon.optimize.algorithms import ALGORITHMS

# How an option stands for its field when it is left out:
DEFAULT = "the field's default"
UNSET = "None: the model's own, a resumed run's, or refused for another algorithm"
COUNT = "--seeds N stands for the seeds 1..N"
OFF_SWITCH = "a flag that turns the (on by default) setting off"
# (command, option) -> (settings class, field, how)
SETTING_OPTIONS = {
    **{(command, "--mode"): (FrogSpec, "control_mode", UNSET)
       for command in ("export", "evolve", "moment-arms")},
    ("evolve", "--asymmetric"): (FrogSpec, "symmetric", OFF_SWITCH),
    **{("evolve", setting_of(RunSettings, name).option): (RunSettings, name, UNSET)
       for name in ("generations", "seed", "algorithm", "n_hidden", "subpop_size",
                    "trials_per_neuron", "stagnation_generations")},
    ("evolve", "--lesion-test"): (RunSettings, "lesion_test", DEFAULT),
    ("evolve", "--threads"): (SessionSettings, "threads", DEFAULT),
    ("evolve", "--backend"): (SessionSettings, "backend", DEFAULT),
    ("replay", "--threads"): (SessionSettings, "threads", DEFAULT),
    ("compare", "--seeds"): (CompareSettings, "seeds", COUNT),
    **{("compare", setting_of(CompareSettings, name).option): (CompareSettings, name, DEFAULT)
       for name in ("generations", "algorithm", "n_hidden", "preset")},
    **{("compare", setting_of(CompareSettings, name).option): (CompareSettings, name, UNSET)
       for name in ("modes", "subpop_size", "trials_per_neuron", "stagnation_generations",
                    "episode_steps")},
    ("compare", "--threads"): (SessionSettings, "threads", DEFAULT),
    ("compare", "--backend"): (SessionSettings, "backend", DEFAULT),
}
# Options that set no setting: which model, which files and folders, what to
# do, and the Ray and GPU backends' own connection options (ray_backend.py,
# warp_backend.py).
NOT_SETTINGS = {
    "model": {"--preset", "--spec"},
    "files and folders": {"-o", "--output", "--out", "--resume", "file", "run", "--plot",
                          "--csv", "--seed-list", "--description", "--commit", "--command"},
    "what the command does": {"--no-replay", "--report-only", "--joint", "--strict",
                              "--runs-as-tasks"},
    "the backends' connection": {"--device", "--address", "--chunk-size", "--actors",
                                 "--ray-timeout"},
}


def _commands() -> dict:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices


def _actions():
    """(command, option, action) of every option of every command but --help."""
    for command, parser in _commands().items():
        for action in parser._actions:
            if not isinstance(action, argparse._HelpAction):
                for option in action.option_strings or [action.dest]:
                    yield command, option, action


def _action(command, option):
    return next(a for c, o, a in _actions() if (c, o) == (command, option))


def test_every_option_is_a_setting_or_listed_as_none():
    not_settings = set().union(*NOT_SETTINGS.values())
    unknown = {(command, option) for command, option, _ in _actions()
               if (command, option) not in SETTING_OPTIONS and option not in not_settings}
    assert unknown == set(), "give each its field's record (model/schema.py) or list it"
    missing = set(SETTING_OPTIONS) - {(command, option) for command, option, _ in _actions()}
    assert missing == set()


def test_every_option_of_a_setting_is_its_field():
    for (command, option), (cls, field, how) in SETTING_OPTIONS.items():
        action, info, default = _action(command, option), setting_of(cls, field), default_of(
            cls, field)
        where = f"{command} {option} vs {cls.__name__}.{field}"
        assert info.option == option, where  # what the reproduce command spells
        if action.help == argparse.SUPPRESS:  # replay --threads: taken, not shown
            assert action.default == default
            continue
        assert info.help in action.help, where
        if how == DEFAULT:
            assert action.default == default, where
        elif how == UNSET:
            assert action.default is None, where
        elif how == COUNT:
            assert action.default == len(default) and default == tuple(range(1, len(default) + 1))
        else:
            assert default is True and action.const is True and action.default is False, where
        if info.choices:
            assert tuple(action.choices) == choice_ids(cls, field), where
        if how == DEFAULT and default is not None and not info.choices:
            assert action.help == option_help(cls, field), where
        if how == COUNT:
            assert f"default {len(default)}" in action.help, where
        elif how != OFF_SWITCH and default is not None:
            assert f"default {default_text(default)}" in action.help, where


def test_the_compare_reports_command_spells_its_records_options():
    from frog_addon.experiment.settings import command_line

    settings = CompareSettings(seeds=(1, 2), algorithm="cmaes", episode_steps=30,
                               preset="paper-v1", modes=("muscle",))
    words = command_line("out", settings).split()
    for name in ("seeds", "generations", "algorithm", "n_hidden", "episode_steps", "preset",
                 "modes"):
        assert setting_of(CompareSettings, name).option in words, name
    # and the command line reads back the same settings
    arguments = build_parser().parse_args(words[3:])
    assert (arguments.seeds, arguments.algorithm, arguments.episode_steps, arguments.preset,
            arguments.mode) == (2, "cmaes", 30, "paper-v1", ["muscle"])


def test_compare_passes_the_run_settings_on_unchanged():
    for name, info in settings_of(CompareSettings).items():
        if name in {item.name for item in dataclasses.fields(RunSettings)}:
            assert info == setting_of(RunSettings, name), name
            assert default_of(CompareSettings, name) == default_of(RunSettings, name), name


def test_a_run_takes_the_models_control_and_symmetry_settings():
    for name, field in (("mode", "control_mode"), ("symmetric", "symmetric")):
        assert setting_of(RunSettings, name) == setting_of(FrogSpec, field)
        assert default_of(RunSettings, name) == default_of(FrogSpec, field)


def test_the_choices_are_the_cores_own():
    assert choice_ids(FrogSpec, "control_mode") == CONTROL_MODES
    assert choice_ids(FrogSpec, "servo_limit") == SERVO_LIMITS
    assert choice_ids(RunSettings, "algorithm") == ALGORITHMS
    assert tuple(item[0] for item in ALGORITHM_CHOICES) == ALGORITHMS
    assert choice_ids(CompareSettings, "modes") == MODES == default_of(CompareSettings, "modes")
    for cls in (FrogSpec, RunSettings, CompareSettings, SessionSettings):
        for name, info in settings_of(cls).items():
            if info.choices and isinstance(default_of(cls, name), str):
                assert default_of(cls, name) in choice_ids(cls, name), name


def test_episode_steps_help_prints_the_models_live_default():
    help_text = _action("compare", "--episode-steps").help
    assert f"the model's, {default_of(Environment, 'episode_steps')}" in help_text, help_text


# --- validation and the settings' own checks take their ranges from the fields

RANGE_KEYS = {  # validation's key -> the field whose range it is
    "angle_rad": (HingeJoint, "range_rad"),
    "wrap_radius_m": (WrapCylinder, "radius_m"),
    "mass_kg": (Body, "mass_kg"),
    "density_kg_m3": (Body, "density_kg_m3"),
    "servo_max_torque_nm": (HingeJoint, "servo_max_torque_nm"),
    "joint_stiffness_nm_per_rad": (HingeJoint, "stiffness_nm_per_rad"),
    "joint_damping_nms_per_rad": (HingeJoint, "damping_nms_per_rad"),
    **{name: (cls, name) for cls in (VirtualMuscle, Environment)
       for name, info in settings_of(cls).items() if info.low is not None},
}
# Validation's ranges of numbers no one sets alone (a point's coordinates, a
# body's semi-axes from its mesh, an axis's length, the physics step).
NOT_A_SETTINGS_RANGE = {"coordinate_m", "semi_axis_m", "direction_norm", "physics_step_s"}
# Validation holds the initial angle inside the joint's own range, itself
# inside angle_rad: both fields have that range.
WITHIN = {(HingeJoint, "initial_angle_rad"): (HingeJoint, "range_rad")}


def test_validation_ranges_are_the_fields():
    assert set(plausibility.RANGES) == set(RANGE_KEYS) | NOT_A_SETTINGS_RANGE
    for key, (cls, field) in RANGE_KEYS.items():
        assert plausibility.RANGES[key] == bounds(cls, field), key
    # every model setting with a range has its validation range
    for cls in (Body, HingeJoint, VirtualMuscle, WrapCylinder, Environment):
        for name, info in settings_of(cls).items():
            if info.low is not None and (cls, name) not in WITHIN:
                assert (cls, name) in RANGE_KEYS.values(), (cls.__name__, name)
    for (cls, name), (home, field) in WITHIN.items():
        assert bounds(cls, name) == bounds(home, field)


@pytest.mark.parametrize("cls", [RunSettings, SessionSettings])
def test_a_settings_own_checks_are_its_records_ranges_and_choices(cls):
    for name, info in settings_of(cls).items():
        if info.choices:
            with pytest.raises(ValueError, match=f"{cls.__name__}.{name} must be"):
                cls(**{name: "nonsense"})
            for choice in choice_ids(cls, name):
                assert first_problem(cls(**{name: choice})) is None
        elif info.low is not None:
            esp_only = {"algorithm": "esp"} if info.algorithm else {}
            cls(**{name: info.low}, **esp_only)  # the lowest is taken
            with pytest.raises(ValueError, match=f"{cls.__name__}.{name} must be"):
                cls(**{name: info.low - 1}, **esp_only)


def test_an_esp_option_below_its_range_is_left_to_esp_when_another_algorithm_runs():
    low = bounds(RunSettings, "subpop_size")[0]
    assert RunSettings(algorithm="cosyne", subpop_size=low - 1).subpop_size == low - 1


def test_a_comparisons_seeds_and_episode_steps_are_checked_by_their_records():
    for field, value in (("seeds", (-1,)), ("episode_steps", 0)):
        with pytest.raises(CompareError, match=f"CompareSettings.{field} must be"):
            CompareSettings(**{field: value})
    assert integer_problem(CompareSettings, "seeds", 0) is None


def test_a_new_element_starts_where_the_editor_starts_it():
    # the fields with no default say what a new one starts with, in their range
    for cls, name in ((Body, "mass_kg"), (HingeJoint, "range_rad"),
                      (VirtualMuscle, "elastic_k_per_m"), (VirtualMuscle, "viscous_b_s_per_m"),
                      (VirtualMuscle, "max_force_n"), (WrapCylinder, "radius_m")):
        start, (low, high) = start_of(cls, name), bounds(cls, name)
        assert start is not None, name
        assert all(low <= value <= high for value in (start if isinstance(start, tuple)
                                                      else (start,))), name
    assert start_of(FrogSpec, "name") == "frog"
    assert start_of(Environment, "friction") == default_of(Environment, "friction")
