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

The range is what validation accepts (`plausibility.RANGES`); the Blender
fields use it as slider limits only, so a typed bad value is kept and named
by Validate, never clamped silently.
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
    command line's option that sets it ("" where none does)."""

    label: str
    help: str
    unit: str = ""
    low: float | None = None
    high: float | None = None
    option: str = ""


def setting(default, label: str, help: str, unit: str = "", low=None, high=None, option=""):
    """A dataclass field with `default` and its Setting record in the metadata."""
    info = Setting(label, help, unit, low, high, option)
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


def describe(info: Setting, default_text: str) -> str:
    """The help of a setting with its unit and live default, for a tooltip or
    a command line's help: "Sliding friction ... (default 0.8)"."""
    unit = f" ({info.unit})" if info.unit else ""
    return f"{info.help}{unit}; default {default_text}"


def option_help(cls, name: str) -> str:
    """A command line option's help for `cls`'s setting `name`, its default
    the field's: "Generations to evolve; default 100"."""
    info, default = setting_of(cls, name), default_of(cls, name)
    return describe(info, f"{default:g}" if isinstance(default, float) else str(default))
