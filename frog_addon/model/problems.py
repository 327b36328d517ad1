"""What a check of a model reports: a `Problem` (an error, which blocks
export, or a warning, which does not), and `ModelError`, which carries the
errors of a model that cannot be exported or simulated."""

from __future__ import annotations

from dataclasses import dataclass

from .messages import problem_lines

SEVERITIES = ("error", "warning")


@dataclass(frozen=True)
class Problem:
    """One thing to fix: `kind` and `element` name the object ('muscle',
    'hip.L'), `message` says what is wrong and what to change; `severity`
    is 'error' (blocks export) or 'warning' (does not)."""

    kind: str
    element: str
    message: str
    severity: str = "error"

    def __str__(self) -> str:
        prefix = "warning: " if self.severity == "warning" else ""
        if self.element:
            return f"{prefix}{self.kind} {self.element!r}: {self.message}"
        return f"{prefix}{self.kind}: {self.message}"


def errors(problems: list[Problem]) -> list[Problem]:
    """The problems that block export (not the warnings)."""
    return [p for p in problems if p.severity != "warning"]


class ModelError(ValueError):
    """The model has problems; `problems` lists every one."""

    def __init__(self, problems: list[Problem]):
        self.problems = list(problems)
        super().__init__(
            f"the model has {len(self.problems)} problem(s):\n{problem_lines(self.problems)}"
        )
