"""Blender properties derived from the core's settings (frog_addon/model/schema.py):
the label, default, slider limits and tooltip (with the live default) come
from the field, so the UI cannot drift from the core or offer a value
validation refuses. Limits are soft only: a typed bad value is kept and
named by Validate, never clamped silently (docs/blender.md)."""

from bpy.props import BoolProperty, FloatProperty, IntProperty

from ..frog_addon.model.schema import default_of, describe, setting_of


def _limits(info) -> dict:
    limits = {}
    if info.low is not None:
        limits["soft_min"] = info.low
    if info.high is not None:
        limits["soft_max"] = info.high
    return limits


def float_property(cls, name: str, **extra):
    """A FloatProperty of `cls`'s float setting `name`; `default` only for a
    field that has none (a muscle's K, B and U: what a new one starts with)."""
    info, default = setting_of(cls, name), extra.pop("default", default_of(cls, name))
    return FloatProperty(name=info.label, default=default,
                         description=describe(info, f"{default:g}"), **_limits(info), **extra)


def int_property(cls, name: str, **extra):
    """An IntProperty of `cls`'s integer setting `name`."""
    info, default = setting_of(cls, name), default_of(cls, name)
    return IntProperty(name=info.label, default=default, description=describe(info, str(default)),
                       **_limits(info), **extra)


def bool_property(cls, name: str, **extra):
    """A BoolProperty of `cls`'s boolean setting `name`."""
    info, default = setting_of(cls, name), default_of(cls, name)
    return BoolProperty(name=info.label, default=default,
                        description=describe(info, "on" if default else "off"), **extra)


def unset_is_zero_property(cls, name: str, zero_means: str, **extra):
    """A FloatProperty of `cls`'s optional float setting `name` (default None),
    0 standing for None: `zero_means` says what the core then takes."""
    info = setting_of(cls, name)
    unit = f" ({info.unit})" if info.unit else ""
    return FloatProperty(name=info.label, default=0.0, soft_min=0.0, soft_max=info.high,
                         description=f"{info.help}{unit}; 0 (the default): {zero_means}",
                         **extra)
