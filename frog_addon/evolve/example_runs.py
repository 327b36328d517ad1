"""Example runs: an evolved controller with its model, shipped so that a jump
can be replayed and baked without evolving (the repository's examples/runs/).

    save_example("reports/x/runs/muscle-seed3", "examples/runs/paper-muscle",
                 description="...", source={"commit": "...", "command": "..."})
    example = load_example("examples/runs/paper-muscle")
    trajectory = example.replay()     # ExampleError unless it is the recorded fitness, bit for bit
    shipped_examples()                # the folders under examples/runs, by name

A folder holds `example.json` (what it is, the run's settings, the fitness
ESP recorded for the network as the float's exact decimal, where it came
from), `spec.json` (the model, as `model.save_spec` writes it) and
`network.npz` (the network's neuron genomes, (hidden neurons, genome length)).
Nothing here evolves: a replay is one episode, well under a second.

Sharp edge: the replay is bit-identical to the evaluation that recorded the
fitness only on the numerics it was made with (MuJoCo's version and the
portable network nonlinearities of docs/engine.md); a replay that differs is
refused, never shown as the example.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from ..model import files
from ..model.spec import FrogSpec, SpecFormatError, load_spec, save_spec
from ..sim.old_folders import example_specs_to_try, example_with_limits_of_then
from .run import EvolutionRun
from .run_folder import RunFolderError, read_json, read_npz
from .run_settings import RunSettings

EXAMPLE_FORMAT = "frog_addon.example_run"
EXAMPLE_VERSION = 1
EXAMPLE_FILE = "example.json"
SPEC_FILE = "spec.json"
NETWORK_FILE = "network.npz"
# The examples the repository ships; the extension zip carries them too.
SHIPPED_EXAMPLES_DIR = Path(__file__).resolve().parents[2] / "examples" / "runs"


class ExampleError(Exception):
    """An example run is missing, corrupt or does not replay as recorded."""


@dataclass
class ExampleRun:
    folder: Path
    description: str
    settings: RunSettings
    spec: FrogSpec
    genome: np.ndarray
    fitness: float
    """What ESP recorded for the network (summed head-to-light distance, m), or
    for a network evolved elsewhere its replay's on this model
    (`save_network_example`)."""
    source: dict
    """Where it came from: the commit, the command, the run's generation."""

    @property
    def name(self) -> str:
        return self.folder.name

    def replay(self):
        """The network's episode as a `trajectory.Trajectory`, checked to give
        the recorded fitness to the last bit.

        An example whose spec.json leaves the physics step unset (written
        before examples recorded it) was made at the muscle frog's default of
        its day (old_folders.example_specs_to_try): one that does not replay
        as recorded at today's default is replayed at the earlier one; if that
        gives the recorded fitness bit for bit, the example was made there, and
        `spec` records it from then on (so a scene built from it, or a run
        evolved from it, uses it too)."""
        from ..sim.mjcf import substeps

        trajectory = self._replay_on(self.spec)
        if trajectory.fitness == self.fitness:
            return trajectory
        tried = ""
        for earlier in example_specs_to_try(self.spec, self.settings.mode):
            at_earlier = self._replay_on(earlier)
            if at_earlier.fitness == self.fitness:
                self.spec = earlier
                return at_earlier
            tried = (f" (and at the {earlier.environment.substeps} earlier "
                     f"substeps: {at_earlier.fitness!r}; today's default is "
                     f"{substeps(self.spec, 'muscle')})")
        raise ExampleError(
            f"{self.folder}: the replay's fitness {trajectory.fitness!r} is not the recorded "
            f"{self.fitness!r}{tried}; this MuJoCo or numpy computes differently from the one "
            "that made the example (docs/engine.md, floating-point portability)"
        )

    def _replay_on(self, spec: FrogSpec):
        from ..sim.mjcf import build_model
        from ..sim.trajectory import replay

        return replay(build_model(spec, self.settings.mode), self.genome, self.settings.symmetric)


def save_example(run_folder, folder, description: str, source: dict) -> Path:
    """Write the best network of the finished run in `run_folder` as an example
    run into `folder` (made if needed); returns the folder."""
    check_example_folder(folder)
    run = EvolutionRun.resume(run_folder, nthread=1)
    if run.optimizer.generation == 0 or not math.isfinite(run.best_fitness):
        raise ExampleError(f"{run_folder}: no evaluated network to ship")
    if run.optimizer.generation < run.settings.generations:
        raise ExampleError(
            f"{run_folder}: the run is not finished ({run.optimizer.generation}/"
            f"{run.settings.generations} generations); finish it first (evolve --resume "
            f"{run_folder})"
        )
    return _write_example(
        folder, run.spec, run.settings, run.best_genome, float(run.best_fitness), description,
        {**source, "generation": run.optimizer.generation,
         "evaluations": run.optimizer.evaluations},
    )


def save_network_example(folder, spec: FrogSpec, settings: RunSettings, genome: np.ndarray,
                         description: str, source: dict) -> Path:
    """Write a network evolved elsewhere (not in a run folder of this model and
    physics, e.g. lab/physics_ablation.py's) as an example run into `folder`.
    The fitness recorded with it is its replay's on `spec` as this code
    builds it, so a load replays to it bit for bit; `source` must say where
    the network came from."""
    from ..sim.mjcf import build_model
    from ..sim.trajectory import replay

    genome = np.asarray(genome, dtype=np.float64)
    fitness = replay(build_model(spec, settings.mode), genome, settings.symmetric).fitness
    if not math.isfinite(fitness):
        raise ExampleError("the network's episode diverged on this model: nothing to ship")
    return _write_example(folder, spec, settings, genome, float(fitness), description, source)


def _write_example(folder, spec: FrogSpec, settings: RunSettings, genome: np.ndarray,
                   fitness: float, description: str, source: dict) -> Path:
    from ..sim.mjcf import joint_limits, substeps

    folder = Path(folder)
    check_example_folder(folder)
    folder.mkdir(parents=True, exist_ok=True)
    # The physics step and the joint limits written out, so that a later
    # default cannot change what the example replays to.
    stepped = replace(spec, environment=replace(
        spec.environment, substeps=substeps(spec, settings.mode),
        joint_limits=joint_limits(spec, settings.mode)))
    save_spec(stepped, folder / SPEC_FILE)
    files.write_npz(folder / NETWORK_FILE, {"genome": genome})
    files.write_json(
        folder / EXAMPLE_FILE,
        {
            "format": EXAMPLE_FORMAT,
            "version": EXAMPLE_VERSION,
            "description": description,
            "settings": asdict(settings),
            "fitness": fitness,
            "source": source,
        },
    )
    return folder


def _holds_an_example(folder: Path) -> bool:
    try:
        document = files.read_json(folder / EXAMPLE_FILE, "an example run")
    except files.FileFormatError:
        return False
    return document.get("format") == EXAMPLE_FORMAT


def check_example_folder(folder) -> None:
    """ExampleError unless `folder` is new, empty or an example run (whose
    files an example written there replaces): never anyone else's example.json."""
    try:
        files.check_output_folder(folder, _holds_an_example, "the example run",
                                  "an example run of frog_addon")
    except files.FileFormatError as error:
        raise ExampleError(str(error)) from None


def load_example(folder) -> ExampleRun:
    folder = Path(folder)
    path = folder / EXAMPLE_FILE
    try:
        document = read_json(path, "the example run's description")
        if (document.get("format"), document.get("version")) != (EXAMPLE_FORMAT, EXAMPLE_VERSION):
            raise ExampleError(
                f"{path}: not a frog_addon example run of version {EXAMPLE_VERSION} "
                f"(format {document.get('format')!r}, version {document.get('version')!r})"
            )
        settings = RunSettings.from_json(document["settings"])
        genome = read_npz(folder / NETWORK_FILE, None, "the example's network")["genome"]
        spec = example_with_limits_of_then(load_spec(folder / SPEC_FILE))
        fitness = float(document["fitness"])
        return ExampleRun(folder, str(document["description"]), settings, spec,
                          np.asarray(genome, dtype=np.float64), fitness,
                          dict(document.get("source", {})))
    except (RunFolderError, SpecFormatError, OSError) as error:
        raise ExampleError(str(error)) from None
    except (KeyError, TypeError, ValueError) as error:
        raise ExampleError(f"{path}: bad field: {error}") from None


def is_example(folder) -> bool:
    return (Path(folder) / EXAMPLE_FILE).is_file()


def shipped_examples() -> list[Path]:
    """The example runs shipped with the add-on, sorted by name."""
    if not SHIPPED_EXAMPLES_DIR.is_dir():
        return []
    return sorted(p for p in SHIPPED_EXAMPLES_DIR.iterdir() if is_example(p))
