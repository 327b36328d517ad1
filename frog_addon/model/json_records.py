"""Dataclasses as strict JSON: what the core saves as JSON (a model file, run,
comparison and optimizer settings) is a tree of dataclasses, written field by
field and read back as strictly as the type hints say.

    document = encode(settings)          # dicts and lists of numbers, strings, booleans
    assert dataclass_from_json(type(settings), document, "settings") == settings

An unknown, missing or mistyped field is reported with its path
(`muscles[3].path[0].body: expected a string, got the number 3`); `decode`
collects every such problem rather than stopping at the first. Nothing here
knows the frog: the optimizers use it as much as the model does.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from typing import Literal

from .messages import shortened


def dataclass_from_json(cls, document: object, what: str):
    """`cls`, a dataclass, from its JSON object, as strictly as a model file:
    an unknown, missing or mistyped field is a ValueError naming each one
    (`what.field: ...`); the dataclass's own checks run as it is made."""
    problems: list[str] = []
    value = decode(cls, document, what, problems)
    if problems:
        raise ValueError("; ".join(problems))
    return value


def encode(value):
    """A dataclass (or a list or tuple of them) as JSON-able dicts and lists."""
    if dataclasses.is_dataclass(value):
        return {f.name: encode(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, list | tuple):
        return [encode(v) for v in value]
    return value


_HINTS: dict[type, dict[str, object]] = {}


def _hints(cls) -> dict[str, object]:
    if cls not in _HINTS:
        _HINTS[cls] = typing.get_type_hints(cls)
    return _HINTS[cls]


def _type_name(tp) -> str:
    origin = typing.get_origin(tp)
    if origin is Literal:
        return " or ".join(repr(a) for a in typing.get_args(tp))
    if origin in (typing.Union, types.UnionType):
        return " or ".join(_type_name(a) for a in typing.get_args(tp))
    if origin is tuple:
        args = typing.get_args(tp)
        if args[-1] is Ellipsis:
            return f"a list of {_type_name(args[0])}s"
        return f"a list of {len(args)} {_type_name(args[0])}s"
    if origin is list:
        return f"a list of {_type_name(typing.get_args(tp)[0])}"
    if tp is type(None):
        return "null"
    if dataclasses.is_dataclass(tp):
        return f"an object ({tp.__name__})"
    return {float: "number", int: "integer", str: "string", bool: "true/false"}.get(tp, str(tp))


def decode(tp, value, path: str, problems: list[str]):
    """Turn JSON `value` into `tp`, appending a message per mismatch."""
    origin = typing.get_origin(tp)
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, dict):
            problems.append(f"{path}: expected {_type_name(tp)}, got {_json_kind(value)}")
            return None
        hints = _hints(tp)
        known = {f.name for f in dataclasses.fields(tp)}
        before = len(problems)
        for key in value:
            if key not in known:
                problems.append(f"{path}.{key}: unknown field (known: {', '.join(sorted(known))})")
        arguments = {}
        for f in dataclasses.fields(tp):
            if f.name in value:
                field_path = f"{path}.{f.name}"
                arguments[f.name] = decode(hints[f.name], value[f.name], field_path, problems)
            elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                problems.append(f"{path}.{f.name}: missing field ({_type_name(hints[f.name])})")
        if len(problems) > before:
            return None  # keep collecting problems elsewhere, but build nothing here
        return tp(**arguments)
    if origin in (typing.Union, types.UnionType):
        options = typing.get_args(tp)
        if value is None and type(None) in options:
            return None
        real = [o for o in options if o is not type(None)]
        if len(real) == 1:
            return decode(real[0], value, path, problems)
        problems.append(f"{path}: expected {_type_name(tp)}, got {_json_kind(value)}")
        return None
    if origin is Literal:
        if value not in typing.get_args(tp):
            problems.append(f"{path}: expected {_type_name(tp)}, got {value!r}")
            return None
        return value
    if origin is tuple and typing.get_args(tp)[-1] is Ellipsis:
        item_type = typing.get_args(tp)[0]
        if not isinstance(value, list):
            problems.append(f"{path}: expected {_type_name(tp)}, got {_json_kind(value)}")
            return None
        return tuple(decode(item_type, v, f"{path}[{i}]", problems) for i, v in enumerate(value))
    if origin is tuple:
        args = typing.get_args(tp)
        if not isinstance(value, list) or len(value) != len(args):
            problems.append(f"{path}: expected {_type_name(tp)}, got {_json_kind(value)}")
            return None
        return tuple(
            decode(a, v, f"{path}[{i}]", problems)
            for i, (a, v) in enumerate(zip(args, value, strict=True))
        )
    if origin is list:
        (item_type,) = typing.get_args(tp)
        if not isinstance(value, list):
            problems.append(f"{path}: expected {_type_name(tp)}, got {_json_kind(value)}")
            return None
        return [decode(item_type, v, f"{path}[{i}]", problems) for i, v in enumerate(value)]
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            problems.append(f"{path}: expected a number, got {_json_kind(value)}")
            return None
        try:
            number = float(value)
        except OverflowError:  # an integer of hundreds of digits
            number = math.inf
        if not math.isfinite(number):
            problems.append(f"{path}: expected a finite number, got {_json_kind(value)}")
            return None
        return number
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            problems.append(f"{path}: expected an integer, got {_json_kind(value)}")
            return None
        return value
    if tp is bool:
        if not isinstance(value, bool):
            problems.append(f"{path}: expected true or false, got {_json_kind(value)}")
            return None
        return value
    if tp is str:
        if not isinstance(value, str):
            problems.append(f"{path}: expected a string, got {_json_kind(value)}")
            return None
        return value
    raise TypeError(f"no JSON decoding for {tp!r}")


def _json_kind(value) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return f"{str(value).lower()}"
    if isinstance(value, int) and value.bit_length() > 64:
        return f"an integer of about {int(value.bit_length() * math.log10(2)) + 1} digits"
    if isinstance(value, int | float):
        return f"the number {value!r}"
    if isinstance(value, str):
        return f"the string {shortened(repr(value))}"
    if isinstance(value, list):
        return f"a list of {len(value)}"
    if isinstance(value, dict):
        return "an object"
    return type(value).__name__
