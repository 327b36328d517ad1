"""Every command line option of a setting agrees with its field
(frog_addon/model/schema.py): its default where the parser has one, and
its help, which prints the field's live default; a field copied into
another settings class (CompareSettings from RunSettings) is the same
setting; validation's environment ranges are the fields'."""

import argparse
import dataclasses

from frog_addon.cli.main import build_parser
from frog_addon.evolve.run_settings import RunSettings
from frog_addon.experiment.settings import CompareSettings
from frog_addon.model import plausibility
from frog_addon.model.schema import default_of, option_help, setting_of, settings_of
from frog_addon.model.spec import Environment

# (subcommand, option, settings class, field)
OPTIONS = (
    ("evolve", "--generations", RunSettings, "generations"),
    ("evolve", "--seed", RunSettings, "seed"),
    ("evolve", "--hidden", RunSettings, "n_hidden"),
    ("evolve", "--subpop-size", RunSettings, "subpop_size"),
    ("evolve", "--trials", RunSettings, "trials_per_neuron"),
    ("evolve", "--stagnation", RunSettings, "stagnation_generations"),
    ("compare", "--generations", CompareSettings, "generations"),
    ("compare", "--hidden", CompareSettings, "n_hidden"),
    ("compare", "--subpop-size", CompareSettings, "subpop_size"),
    ("compare", "--trials", CompareSettings, "trials_per_neuron"),
    ("compare", "--stagnation", CompareSettings, "stagnation_generations"),
    ("compare", "--episode-steps", CompareSettings, "episode_steps"),
)
# Left out on the command line (None) so that another algorithm can refuse them,
# or so that the model's own value (or a resumed run's) is kept.
UNSET_WHEN_LEFT_OUT = {"evolve", ("compare", "--subpop-size"), ("compare", "--trials"),
                       ("compare", "--stagnation"), ("compare", "--episode-steps")}


def _action(command, option):
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return next(a for a in sub.choices[command]._actions if option in a.option_strings)


def test_every_option_of_a_setting_is_its_field():
    for command, option, cls, field in OPTIONS:
        action, info = _action(command, option), setting_of(cls, field)
        where = f"{command} {option} vs {cls.__name__}.{field}"
        if command in UNSET_WHEN_LEFT_OUT or (command, option) in UNSET_WHEN_LEFT_OUT:
            assert action.default is None, where
        else:
            assert action.default == default_of(cls, field), where
        assert info.help in action.help, where
        if default_of(cls, field) is not None:
            assert action.help == option_help(cls, field), where
            assert f"default {default_of(cls, field)}" in action.help, where


def test_each_settings_option_is_the_one_its_record_names():
    # the record's option is what the reproduce command and the evolve
    # command's checks of a resumed run spell
    for command, option, cls, field in OPTIONS:
        assert setting_of(cls, field).option == option, (command, option)
    recorded = {(command, info.option) for command, cls in (("evolve", RunSettings),
                                                            ("compare", CompareSettings))
                for info in settings_of(cls).values() if info.option}
    assert recorded == {(command, option) for command, option, _, _ in OPTIONS}


def test_compare_passes_the_run_settings_on_unchanged():
    for name, info in settings_of(CompareSettings).items():
        if name in {item.name for item in dataclasses.fields(RunSettings)}:
            assert info == setting_of(RunSettings, name), name
            assert default_of(CompareSettings, name) == default_of(RunSettings, name), name


def test_episode_steps_help_prints_the_models_live_default():
    help_text = _action("compare", "--episode-steps").help
    assert f"the model's, {default_of(Environment, 'episode_steps')}" in help_text, help_text


def test_validation_ranges_are_the_environment_fields():
    for name, info in settings_of(Environment).items():
        if info.low is not None:
            assert plausibility.RANGES[name] == (info.low, info.high), name
