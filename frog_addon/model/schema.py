"""One record per user-facing setting, kept on the core's dataclass field.

A setting's default, plausible range, unit, label and help live once, in the
field's metadata; validation's ranges, the Blender properties (defaults,
slider limits, tooltips) and the command line's defaults and help are
derived from it, so none of them can drift from the core:

    @dataclass
    class Environment:
        friction: float = setting(0.8, "Friction", "Sliding friction ...", low=1e-3, high=10.0)

    info = setting_of(Environment, "friction")   # Setting(label="Friction", ...)
    default_of(Environment, "friction")          # 0.8
    bounds(Environment, "friction")              # (0.001, 10.0)

The range is what validation accepts (`plausibility.RANGES`) and what a
settings class's own check refuses beyond (`first_problem`); the Blender
fields use it as slider limits only, so a typed bad value is kept and named
by Validate, never clamped silently. A text setting's `choices` are the
Blender enum's items and the command line's choices; `start` is what a new
element starts with where the field has no default; `algorithm` marks an
option only one optimizer uses (ESP's subpopulations): the Evolution panel
lists it for that one only, and the settings check it only then.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

_KEY = "frog_setting"


@dataclass(frozen=True)
class Setting:
    """What a person is told about a setting: its `label`, one sentence of
    `help`, its `unit` (SI, "" for none) and the plausible range [low, high]
    that validation accepts (None: unbounded on that side); `option`, the
    command line's option that sets it ("" where none does); `choices`, a
    text setting's (identifier, label, help) items, the only values it takes;
    `start`, what a new element starts with in the editor where the field has
    no default (a muscle's K) or None for "unset"; `algorithm`, the one
    optimizer that uses it ("" where every one does)."""

    label: str
    help: str
    unit: str = ""
    low: float | None = None
    high: float | None = None
    option: str = ""
    choices: tuple[tuple[str, str, str], ...] = ()
    start: object = None
    algorithm: str = ""


def setting(default, label: str, help: str, unit: str = "", low=None, high=None, option="",
            choices=(), start=None, algorithm=""):
    """A dataclass field with `default` and its Setting record in the metadata."""
    info = Setting(label, help, unit, low, high, option, tuple(choices), start, algorithm)
    return dataclasses.field(default=default, metadata={_KEY: info})


def same_setting(cls, name: str):
    """A field that is `cls`'s setting `name` again (its default and record),
    for a dataclass that passes the setting on (CompareSettings to RunSettings)."""
    item = _field(cls, name)
    return dataclasses.field(default=item.default, metadata=item.metadata)


def _field(cls, name: str) -> dataclasses.Field:
    for item in dataclasses.fields(cls):
        if item.name == name:
            return item
    raise KeyError(f"{cls.__name__} has no field {name!r}")


def setting_of(cls, name: str) -> Setting:
    """The Setting record of `cls`'s field `name` (KeyError if it has none)."""
    info = _field(cls, name).metadata.get(_KEY)
    if info is None:
        raise KeyError(f"{cls.__name__}.{name} is not a setting (no Setting record)")
    return info


def default_of(cls, name: str):
    """The default value of `cls`'s field `name`."""
    return _field(cls, name).default


def bounds(cls, name: str) -> tuple:
    """(low, high) of the setting: what validation accepts."""
    info = setting_of(cls, name)
    return info.low, info.high


def settings_of(cls) -> dict[str, Setting]:
    """Every field of `cls` that is a setting, by name, in field order."""
    return {item.name: item.metadata[_KEY] for item in dataclasses.fields(cls)
            if _KEY in item.metadata}


def choice_ids(cls, name: str) -> tuple[str, ...]:
    """The identifiers of `cls`'s text setting `name`, in order."""
    return tuple(item[0] for item in setting_of(cls, name).choices)


def start_of(cls, name: str):
    """What a new element starts with in the editor: the field's default, or
    its record's `start` where the field has none (or is None: unset)."""
    default = default_of(cls, name)
    start = setting_of(cls, name).start
    return default if start is None or default not in (dataclasses.MISSING, None) else start


def integer_problem(cls, name: str, value) -> str | None:
    """What is wrong with `value` as `cls`'s integer setting `name` (not an
    integer, or outside the field's range), in the words of an error, or None."""
    low, high = bounds(cls, name)
    where = f"{cls.__name__}.{name}"
    if isinstance(value, bool) or int(value) != value:
        return f"{where} must be an integer, got {value!r}"
    if (low is None or value >= low) and (high is None or value <= high):
        return None
    if high is not None:
        return f"{where} must be in [{low}, {high}], got {value!r}"
    wanted = {0: "an integer >= 0", 1: "a positive integer"}.get(low, f"at least {low}")
    return f"{where} must be {wanted}, got {value!r}"


def choice_problem(cls, name: str, value) -> str | None:
    """What is wrong with `value` as `cls`'s text setting `name` (not one of
    its choices), or None."""
    ids = choice_ids(cls, name)
    if value in ids:
        return None
    return f"{cls.__name__}.{name} must be {' or '.join(map(repr, ids))}, got {value!r}"


def first_problem(settings) -> str | None:
    """The first of `settings`' fields (a dataclass of settings) that its
    record refuses: a text outside its choices, an integer outside its range;
    a setting of another algorithm than `settings.algorithm` (which ignores
    it) is left alone. None where every one is fine."""
    cls = type(settings)
    algorithm = getattr(settings, "algorithm", "")
    for name, info in settings_of(cls).items():
        if info.algorithm not in ("", algorithm):
            continue
        value = getattr(settings, name)
        if info.choices:
            problem = choice_problem(cls, name, value)
        elif info.low is not None:
            problem = integer_problem(cls, name, value)
        else:
            continue
        if problem is not None:
            return problem
    return None


def with_unit(info: Setting) -> str:
    """The help of a setting with its unit: "Downward acceleration of gravity (m/s^2)"."""
    return f"{info.help} ({info.unit})" if info.unit else info.help


def describe(info: Setting, shown_default: str) -> str:
    """The help of a setting with its unit and live default, for a tooltip or
    a command line's help: "Sliding friction ...; default 0.8"."""
    return f"{with_unit(info)}; default {shown_default}"


def option_help(cls, name: str) -> str:
    """A command line option's help for `cls`'s setting `name`, its default
    the field's: "Generations to evolve; default 100"."""
    info, default = setting_of(cls, name), default_of(cls, name)
    return describe(info, default_text(default))


def default_text(default) -> str:
    """A default as help prints it: 0.8, 100, on/off, muscle."""
    if isinstance(default, bool):
        return "on" if default else "off"
    if isinstance(default, tuple):
        return ", ".join(map(default_text, default))
    return f"{default:g}" if isinstance(default, float) else str(default)


def choices_help(cls, name: str) -> str:
    """A command line option's help for `cls`'s text setting `name`: its help,
    each choice's and the default: "Evolution algorithm. esp: ...; default esp"."""
    info = setting_of(cls, name)
    items = "; ".join(f"{ident}: {text}" for ident, _, text in info.choices)
    return f"{info.help}. {items}; default {default_text(default_of(cls, name))}"
