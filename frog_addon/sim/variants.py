"""The named presets: what `--preset NAME` and Blender's *Create Paper Frog*
build. "paper" is the frog the project ships, "paper-v1" the first model
(kept so that earlier figures can be regenerated; docs/model.md).

    spec = preset("paper-v1", "skeleton")     # any name in PRESETS
"""

from __future__ import annotations

from ..model.presets import paper_frog, paper_frog_v1
from ..model.spec import FrogSpec

# name -> builder(control_mode, symmetric); "paper" is the default everywhere
PRESETS = {
    "paper": paper_frog,
    "paper-v1": paper_frog_v1,
}
DEFAULT_PRESET = "paper"


def preset(name: str, control_mode: str = "muscle", symmetric: bool = True) -> FrogSpec:
    """The preset `name` (a key of PRESETS) in `control_mode`."""
    if name not in PRESETS:
        raise ValueError(f"unknown preset {name!r}; choose one of {', '.join(PRESETS)}")
    return PRESETS[name](control_mode, symmetric)
