"""What an MJCF import tells its caller: the error that refuses a file
(`MJCFImportError`, one line per problem) and the report of an imported one
(`ImportReport`: what was left out, what was kept in another form, what was
renamed, and the file's lights and cameras, which are the scene's).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ...model.messages import problem_lines


class MJCFImportError(ValueError):
    """An MJCF file that cannot be imported: `problems` says why, one line each."""

    def __init__(self, problems: list[str], source: str):
        self.problems = list(problems)
        self.source = source
        super().__init__(f"{source} cannot be imported:\n{problem_lines(self.problems)}")


@dataclass
class SceneLight:
    """An MJCF `<light>` in world coordinates (reference pose)."""

    name: str
    position_m: tuple[float, float, float]
    direction: tuple[float, float, float]
    directional: bool


@dataclass
class SceneCamera:
    """An MJCF `<camera>` in world coordinates (reference pose); quaternion
    wxyz of MuJoCo's camera frame (looking along its -z, up its +y)."""

    name: str
    position_m: tuple[float, float, float]
    quaternion: tuple[float, float, float, float]
    fovy_deg: float


@dataclass
class ImportReport:
    """What an import kept in another form (`changed`) and what the add-on
    cannot hold and left out (`unsupported`), each line naming the element."""

    source: str
    unsupported: list[str] = field(default_factory=list)
    changed: list[str] = field(default_factory=list)
    lights: list[SceneLight] = field(default_factory=list)
    cameras: list[SceneCamera] = field(default_factory=list)
    renamed: dict[str, str] = field(default_factory=dict)
    """The new name -> the file's, of each element renamed (names are unique
    across kinds in the add-on, per kind in MuJoCo)."""

    def message(self) -> str:
        """One message listing every unsupported element, then the changes."""
        lines = []
        if self.unsupported:
            lines.append(f"not imported ({len(self.unsupported)}): the add-on cannot hold")
            lines += [f"  - {item}" for item in self.unsupported]
        if self.changed:
            lines.append(f"imported in another form ({len(self.changed)}):")
            lines += [f"  - {item}" for item in self.changed]
        if not lines:
            return f"{self.source}: imported as it is"
        return f"{self.source}:\n" + "\n".join(lines)
