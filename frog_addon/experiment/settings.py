"""What a comparison of the two control modes is run with: `CompareSettings`
(its defaults are the paper's Table 2), `MODES` in the order every table and
figure shows them, the command line that makes the same report, and
`CompareError`, which every part of the experiment raises for what the person
running it can change."""

from __future__ import annotations

import shlex
from dataclasses import asdict, dataclass, replace

from ..evolve.run_settings import RunSettings
from ..model.json_records import dataclass_from_json
from ..model.schema import (
    choice_ids,
    default_of,
    integer_problem,
    same_setting,
    setting,
    setting_of,
    settings_of,
)
from ..model.spec import CONTROL_MODE_CHOICES, Environment

MODES = ("skeleton", "muscle")


class CompareError(Exception):
    """A comparison cannot go on as asked; the message says what to change."""


@dataclass(frozen=True)
class CompareSettings:
    """What both modes are run with; the defaults are the paper's Table 2."""

    # low: each seed's smallest (the command line's --seeds N is 1..N)
    seeds: tuple[int, ...] = setting(
        (1, 2, 3, 4, 5), "Seeds", "The seeds each mode is evolved with", low=0, option="--seeds")
    generations: int = same_setting(RunSettings, "generations")
    algorithm: str = same_setting(RunSettings, "algorithm")
    n_hidden: int = same_setting(RunSettings, "n_hidden")
    subpop_size: int = same_setting(RunSettings, "subpop_size")
    trials_per_neuron: int = same_setting(RunSettings, "trials_per_neuron")
    stagnation_generations: int = same_setting(RunSettings, "stagnation_generations")
    episode_steps: int | None = setting(
        None, "Episode Steps", "Control steps per episode (unset: the model's, "
        f"{default_of(Environment, 'episode_steps')})", low=1, option="--episode-steps")
    modes: tuple[str, ...] = setting(
        MODES, "Modes", "The control modes evolved, each once (the paper's comparison: both)",
        choices=tuple(next(c for c in CONTROL_MODE_CHOICES if c[0] == mode) for mode in MODES),
        option="--mode")
    preset: str = setting(
        "paper", "Preset", "The model both modes evolve (sim.variants.PRESETS): paper, the"
        " shipped frog, or paper-v1, the first model", option="--preset")

    def __post_init__(self):
        from ..sim.variants import PRESETS

        if self.preset not in PRESETS:
            raise CompareError(
                f"unknown preset {self.preset!r}; choose one of {', '.join(PRESETS)}"
            )
        if not self.seeds:
            raise CompareError("give at least one seed")
        if len(set(self.seeds)) != len(self.seeds):
            raise CompareError(f"seeds repeat: {self.seeds}")
        problems = [integer_problem(CompareSettings, "seeds", seed) for seed in self.seeds]
        if self.episode_steps is not None:
            problems.append(integer_problem(CompareSettings, "episode_steps", self.episode_steps))
        if any(problems):
            raise CompareError(next(problem for problem in problems if problem))
        known = choice_ids(CompareSettings, "modes")
        if not self.modes or any(mode not in known for mode in self.modes):
            raise CompareError(f"modes must be among {known}, got {self.modes}")

    def run_settings(self, mode: str, seed: int) -> RunSettings:
        try:
            return RunSettings(
                mode=mode,
                algorithm=self.algorithm,
                symmetric=True,
                n_hidden=self.n_hidden,
                generations=self.generations,
                seed=seed,
                subpop_size=self.subpop_size,
                trials_per_neuron=self.trials_per_neuron,
                stagnation_generations=self.stagnation_generations,
            )
        except ValueError as error:
            raise CompareError(str(error)) from None

    def used(self) -> CompareSettings:
        """These settings with ESP's options at their defaults where the
        algorithm is another, which ignores them: what two reports are
        compared by (a report made when the command line still took them
        for CoSyNE or CMA-ES goes on without them)."""
        return esp_options_ignored(self)

    def to_json(self) -> dict:
        document = asdict(self)
        document["seeds"] = list(self.seeds)
        document["modes"] = list(self.modes)
        return document

    @classmethod
    def from_json(cls, document: dict) -> CompareSettings:
        return dataclass_from_json(cls, document, "comparison settings")


# The options ESP alone uses (their records say so).
ESP_FIELDS = tuple(name for name, info in settings_of(CompareSettings).items()
                   if info.algorithm == "esp")


def esp_options_ignored(settings):
    """`settings` (CompareSettings or RunSettings) with ESP's options at their
    defaults unless its algorithm is ESP."""
    if settings.algorithm == "esp":
        return settings
    return replace(settings, **{name: getattr(type(settings), name) for name in ESP_FIELDS})


def command_line(folder, settings: CompareSettings, report_only: bool = False) -> str:
    """The command that makes (or resumes) this report, every option spelled out
    (--threads left out: it never changes results)."""

    def option(name):  # each setting's option is its field's record's
        return setting_of(CompareSettings, name).option

    def given(*names):
        return [part for name in names for part in (option(name), str(getattr(settings, name)))]

    seeds = settings.seeds
    parts = (
        [option("seeds"), str(len(seeds))]
        if seeds == tuple(range(1, len(seeds) + 1))
        else ["--seed-list", ",".join(str(seed) for seed in seeds)]
    )
    parts += given("generations", "n_hidden")
    if settings.algorithm == "esp":  # the others refuse ESP's options
        parts += given(*ESP_FIELDS)
    else:
        parts += given("algorithm")
    if settings.episode_steps is not None:
        parts += given("episode_steps")
    if settings.preset != CompareSettings.preset:
        parts += given("preset")
    if settings.modes != MODES:
        for mode in settings.modes:
            parts += [option("modes"), mode]
    if report_only:
        parts.append("--report-only")
    parts += ["--out", str(folder)]
    return "python -m frog_addon compare " + " ".join(shlex.quote(part) for part in parts)
