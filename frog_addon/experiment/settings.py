"""What a comparison of the two control modes is run with: `CompareSettings`
(its defaults are the paper's Table 2), `MODES` in the order every table and
figure shows them, the command line that makes the same report, and
`CompareError`, which every part of the experiment raises for what the person
running it can change."""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

from ..evolve.run_settings import RunSettings
from ..model.json_records import dataclass_from_json
from ..model.schema import default_of, same_setting, setting, setting_of
from ..model.spec import Environment

MODES = ("skeleton", "muscle")


class CompareError(Exception):
    """A comparison cannot go on as asked; the message says what to change."""


@dataclass(frozen=True)
class CompareSettings:
    """What both modes are run with; the defaults are the paper's Table 2."""

    seeds: tuple[int, ...] = (1, 2, 3, 4, 5)
    generations: int = same_setting(RunSettings, "generations")
    algorithm: str = RunSettings.algorithm
    """Evolution algorithm of every run (optimize.algorithms.ALGORITHMS)."""
    n_hidden: int = same_setting(RunSettings, "n_hidden")
    subpop_size: int = same_setting(RunSettings, "subpop_size")
    trials_per_neuron: int = same_setting(RunSettings, "trials_per_neuron")
    stagnation_generations: int = same_setting(RunSettings, "stagnation_generations")
    episode_steps: int | None = setting(
        None, "Episode Steps", "Control steps per episode (unset: the model's, "
        f"{default_of(Environment, 'episode_steps')})", low=1, option="--episode-steps")
    modes: tuple[str, ...] = MODES
    preset: str = "paper"
    """The model both modes evolve (a name in sim.variants.PRESETS)."""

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
        unknown = [mode for mode in self.modes if mode not in MODES]
        if unknown or not self.modes:
            raise CompareError(f"modes must be among {MODES}, got {self.modes}")
        if self.episode_steps is not None and self.episode_steps < 1:
            raise CompareError(f"episode_steps must be >= 1, got {self.episode_steps}")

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


ESP_FIELDS = ("subpop_size", "trials_per_neuron", "stagnation_generations")


def esp_options_ignored(settings):
    """`settings` (CompareSettings or RunSettings) with ESP's options at their
    defaults unless its algorithm is ESP."""
    if settings.algorithm == "esp":
        return settings
    return replace(settings, **{name: getattr(type(settings), name) for name in ESP_FIELDS})


def command_line(folder, settings: CompareSettings, report_only: bool = False) -> str:
    """The command that makes (or resumes) this report, every option spelled out
    (--threads left out: it never changes results)."""
    import shlex

    seeds = settings.seeds
    parts = (
        ["--seeds", str(len(seeds))]
        if seeds == tuple(range(1, len(seeds) + 1))
        else ["--seed-list", ",".join(str(seed) for seed in seeds)]
    )
    def given(*names):  # each setting's option (its field's record) and value
        return [part for name in names for part in
                (setting_of(CompareSettings, name).option, str(getattr(settings, name)))]

    parts += given("generations", "n_hidden")
    if settings.algorithm == "esp":  # the others refuse ESP's options
        parts += given("subpop_size", "trials_per_neuron", "stagnation_generations")
    if settings.algorithm != "esp":
        parts += ["--algorithm", settings.algorithm]
    if settings.episode_steps is not None:
        parts += given("episode_steps")
    if settings.preset != CompareSettings.preset:
        parts += ["--preset", settings.preset]
    if settings.modes != MODES:
        for mode in settings.modes:
            parts += ["--mode", mode]
    if report_only:
        parts.append("--report-only")
    parts += ["--out", str(folder)]
    return "python -m frog_addon compare " + " ".join(shlex.quote(part) for part in parts)
