"""Blender properties derived from the core's settings (frog_addon/model/schema.py):
the label, default, slider limits, choices and tooltip (with the live
default) come from the field, so the UI cannot drift from the core or offer
a value validation refuses. Limits are soft only: a typed bad value is kept
and named by Validate, never clamped silently (docs/blender.md).

A field without a default (a muscle's K) starts a new element at its
record's `start`. Lengths are in the scene's units, which are the core's
metres at the scene's default unit scale 1 (the adapter converts them);
angles are radians inside and degrees in the UI (Blender's ANGLE subtype)."""

import math

from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, StringProperty

from ..frog_addon.model.schema import default_text, setting_of, start_of

# How a tooltip names a field's unit where Blender shows it otherwise.
_SHOWN_UNITS = {"LENGTH": "scene units: m at unit scale 1"}


def _limits(info) -> dict:
    limits = {}
    if info.low is not None:
        limits["soft_min"] = info.low
    if info.high is not None:
        limits["soft_max"] = info.high
    return limits


def _unit(info, unit: str = "") -> str:
    """" (m)": the record's unit as a tooltip names it (`unit`, Blender's)."""
    shown = _SHOWN_UNITS.get(unit, info.unit)
    return f" ({shown})" if shown else ""


def _description(info, default: str, unit: str = "") -> str:
    """The record's help, its unit as the UI shows it, the live default."""
    return f"{info.help}{_unit(info, unit)}; default {default}"


def float_property(cls, name: str, **extra):
    """A FloatProperty of `cls`'s float setting `name`."""
    info, default = setting_of(cls, name), start_of(cls, name)
    return FloatProperty(name=info.label, default=default,
                         description=_description(info, f"{default:g}", extra.get("unit", "")),
                         **_limits(info), **extra)


def angle_property(cls, name: str, end: int | None = None, **extra):
    """A FloatProperty (radians, shown in degrees) of `cls`'s angle setting
    `name`, or of one `end` (0: the smallest, 1: the largest) of its range."""
    info, default = setting_of(cls, name), start_of(cls, name)
    label = info.label
    if end is not None:
        # the joint's box names the range: "Minimum" is short enough for the sidebar
        default, label = default[end], ("Minimum", "Maximum")[end]
    return FloatProperty(name=label, default=default, subtype="ANGLE",
                         description=f"{info.help}; default {math.degrees(default):g} degrees",
                         **_limits(info), **extra)


def int_property(cls, name: str, **extra):
    """An IntProperty of `cls`'s integer setting `name`."""
    info, default = setting_of(cls, name), start_of(cls, name)
    return IntProperty(name=info.label, default=default, description=_description(info, str(
        default)), **_limits(info), **extra)


def bool_property(cls, name: str, **extra):
    """A BoolProperty of `cls`'s boolean setting `name`."""
    info, default = setting_of(cls, name), start_of(cls, name)
    return BoolProperty(name=info.label, default=default,
                        description=_description(info, default_text(default)), **extra)


def string_property(cls, name: str, **extra):
    """A StringProperty of `cls`'s text setting `name` (no choices)."""
    info, default = setting_of(cls, name), start_of(cls, name)
    return StringProperty(name=info.label, default=default,
                          description=_description(info, repr(default)), **extra)


def enum_property(cls, name: str, only: tuple[str, ...] = (), **extra):
    """An EnumProperty of `cls`'s text setting `name`, its items the record's
    choices (`only` these, where Blender offers fewer than the command line)."""
    info, default = setting_of(cls, name), start_of(cls, name)
    items = tuple(item for item in info.choices if not only or item[0] in only)
    return EnumProperty(name=info.label, items=items, default=default,
                        description=_description(info, default), **extra)


def unset_is_zero_property(cls, name: str, zero_means: str, **extra):
    """A FloatProperty of `cls`'s optional float setting `name` (default None),
    0 standing for None: `zero_means` says what the core then takes."""
    info = setting_of(cls, name)
    return FloatProperty(name=info.label, default=0.0, soft_min=0.0, soft_max=info.high,
                         description=f"{info.help}{_unit(info, extra.get('unit', ''))}; 0 (the"
                         f" default): {zero_means}", **extra)
