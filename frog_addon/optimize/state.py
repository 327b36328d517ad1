"""The exact JSON form of an optimizer's state, which state_dict() writes and
from_state_dict() checks and reads: the format, version and settings first
(`header`, `check_header`), the random generator's state (`rng_to_json`,
`rng_from_json`), infinities as null (`finite_or_none`, `float_or_inf`), and
the arrays' shapes checked (`check_arrays`). Nothing is pickled.

    meta = state.header(STATE_FORMAT, STATE_VERSION, settings) | {"generation": 3}
    state.check_header(meta, "CoSyNE", STATE_FORMAT, (STATE_VERSION,))
"""

from __future__ import annotations

import math

import numpy as np

# Bit generators a saved state may name; anything else is refused rather than
# looked up by name in numpy.
_BIT_GENERATORS = {
    name: getattr(np.random, name) for name in ("PCG64", "PCG64DXSM", "MT19937", "Philox", "SFC64")
}


def header(state_format: str, version: int, settings) -> dict:
    """The start of a state's metadata: its format, version and settings."""
    return {"format": state_format, "version": version, "settings": settings.to_json()}


def check_header(
    meta: dict, name: str, state_format: str, versions: tuple[int, ...], article: str = "a"
) -> None:
    """ValueError unless `meta` is the state of `name`'s algorithm (its
    `state_format`) in one of the `versions` this code reads."""
    if meta.get("format") != state_format:
        raise ValueError(
            f"not {article} {name} state (format {meta.get('format')!r}, want {state_format!r})"
        )
    if meta.get("version") not in versions:
        readable = versions[0] if len(versions) == 1 else f"one of {versions}"
        raise ValueError(f"{name} state version {meta.get('version')!r} is not {readable}")


def check_arrays(what: str, arrays: dict, expected: dict[str, list[tuple]]) -> None:
    """ValueError unless each named array is there with one of its allowed shapes."""
    for name, shapes in expected.items():
        if name not in arrays:
            raise ValueError(f"{what} state lacks the array {name!r}")
        if tuple(np.shape(arrays[name])) not in shapes:
            raise ValueError(
                f"{what} state array {name!r} has shape {np.shape(arrays[name])}, "
                f"want {' or '.join(map(str, shapes))}"
            )


def finite_or_none(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def float_or_inf(value) -> float:
    return math.inf if value is None else float(value)


def rng_to_json(rng: np.random.Generator) -> dict:
    """The generator's bit_generator.state, its numpy scalars and arrays made JSON-able."""

    def plain(value):
        if isinstance(value, dict):
            return {key: plain(item) for key, item in value.items()}
        if isinstance(value, np.ndarray):
            return {"__ndarray__": value.tolist(), "dtype": str(value.dtype)}
        if isinstance(value, np.integer):
            return int(value)
        return value

    return plain(rng.bit_generator.state)


def rng_from_json(state: dict) -> np.random.Generator:
    """The generator rng_to_json() saved, in the same state."""

    def restore(value):
        if isinstance(value, dict):
            if "__ndarray__" in value:
                return np.array(value["__ndarray__"], dtype=value["dtype"])
            return {key: restore(item) for key, item in value.items()}
        return value

    name = state.get("bit_generator")
    if name not in _BIT_GENERATORS:
        raise ValueError(f"the state names an unknown bit generator {name!r}")
    bit_generator = _BIT_GENERATORS[name]()
    bit_generator.state = restore(state)
    return np.random.Generator(bit_generator)
