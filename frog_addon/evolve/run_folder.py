"""A run's folder: the files an evolution run (run.py) keeps, written whole
and read back checked.

Files in the run folder (JSON and .npz only; nothing is pickled, so a folder
from elsewhere cannot run code when opened):

- ``run.json``: format marker, RunSettings, the SHA-256 of ``spec.json``;
- ``spec.json``: the FrogSpec (model.spec.save_spec); ``model.xml``: its MJCF;
- ``checkpoint.json``: the algorithm's state (``optimizer``; ``esp`` in
  checkpoints from before the other algorithms), the per-generation history,
  and the name and SHA-256 of its arrays file ``checkpoint-<generation>.npz``;
- ``trajectory.json`` + ``trajectory.npz``: the best network replayed
  (sim/trajectory.py), tied to the checkpoint's best network by its SHA-256
  (trajectory_is_current);
- ``mujoco.log``: MuJoCo's warnings while the run worked (only if there were any).

  settings, spec = read_run_folder("runs/x")
  generation, best_genome, history = checkpoint_best("runs/x")

Sharp edges:

- Every file is written whole or not at all (model/files.py). The arrays file
  of each checkpoint has its own name and the JSON that points to it is
  replaced last, so a crash at any moment leaves the previous complete
  checkpoint; older arrays files are deleted afterwards.
- run.json and checkpoint.json carry a SHA-256 of their own content: a hand
  edit or a flipped bit is refused like any corrupt file.
- A missing, corrupt or foreign file raises RunFolderError naming the file; the
  folder is left untouched.
"""

from __future__ import annotations

import contextlib
import os
import shutil
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from ..model import files
from ..model.spec import FrogSpec, SpecFormatError, load_spec
from ..optimize.algorithms import optimizer_from_state_dict
from ..sim.old_folders import (
    never_checkpointed_message,
    trajectory_v2_is_current,
    with_recorded_physics,
)
from ..sim.trajectory import (
    TRAJECTORY_JSON,
    TrajectoryFormatError,
    genome_sha256,
    read_trajectory_meta,
)
from .run_settings import RunSettings

RUN_FORMAT = "frog_addon.run"
CHECKPOINT_FORMAT = "frog_addon.checkpoint"
FORMAT_VERSION = 2
# Version 1 files (before checksums) are still read.
READABLE_VERSIONS = (1, 2)
RUN_FILE = "run.json"
SPEC_FILE = "spec.json"
MODEL_FILE = "model.xml"
CHECKPOINT_FILE = "checkpoint.json"
MUJOCO_LOG_FILE = "mujoco.log"
# Fields a version 1 file (before checksums) never has: one that says version 1
# and has one was turned back by hand, its checksum dropped.
VERSION_2_FIELDS = {"run": ("sha256", "model_sha256"), "checkpoint": ("sha256",)}


class RunFolderError(files.FileFormatError):
    """A run folder's file is missing, corrupt or not ours; the message names it."""


@dataclass
class Checkpoint:
    """What a run goes on from: its algorithm's state and its history."""

    optimizer: object  # algorithms.Esp, Cosyne or Cmaes
    history: list[dict] = field(default_factory=list)
    file_sha256: str | None = None
    """Of the checkpoint.json this state was read from or written to."""


def read_json(path: Path, what: str) -> dict:
    try:
        return files.read_json(path, what)
    except files.FileFormatError as error:
        raise RunFolderError(str(error)) from None


def read_npz(path: Path, sha256: str | None, what: str) -> dict[str, np.ndarray]:
    path = Path(path)
    if not path.is_file():
        raise RunFolderError(f"{path}: missing ({what})")
    if sha256 is not None and files.sha256_of(path) != sha256:
        raise RunFolderError(
            f"{path}: its SHA-256 does not match the one recorded; {what} is corrupt"
        )
    try:
        with np.load(path, allow_pickle=False) as archive:
            return {name: archive[name] for name in archive.files}
    except Exception as error:  # zipfile, ValueError (object arrays), OSError
        raise RunFolderError(f"{path}: not a readable .npz of {what}: {error}") from None


def read_checked_json(path: Path, kind: str) -> dict:
    """run.json (kind "run") or checkpoint.json ("checkpoint"), its format and
    (from version 2 on) its checksum checked."""
    what, expected_format = {
        "run": ("the run's settings", RUN_FORMAT),
        "checkpoint": ("the run's checkpoint", CHECKPOINT_FORMAT),
    }[kind]
    document = read_json(path, what)
    try:
        files.check_format(path, document, expected_format, READABLE_VERSIONS, kind)
    except files.FileFormatError as error:
        raise RunFolderError(str(error)) from None
    newer = [name for name in VERSION_2_FIELDS[kind] if name in document]
    if document["version"] == 1 and newer:
        raise RunFolderError(
            f"{path}: says format version 1 but has {', '.join(newer)}, which only version 2 "
            f"files have ({what} was edited by hand, its checksum taken out); restore the "
            "file, or start again"
        )
    if document["version"] >= 2:
        try:
            document = files.verified(path, document, what)
        except files.FileFormatError as error:
            raise RunFolderError(str(error)) from None
    return document


def check_new_run_folder(folder) -> None:
    """Refuse (RunFolderError) anything at `folder` but nothing or an empty folder."""
    folder = Path(folder)
    if folder.is_symlink():
        raise RunFolderError(
            f"{folder}: a symbolic link (to {os.readlink(folder)}); give the folder itself, or "
            "another folder for the run"
        )
    if (folder / RUN_FILE).exists() and not (folder / CHECKPOINT_FILE).exists():
        raise RunFolderError(never_checkpointed_message(folder, RUN_FILE, CHECKPOINT_FILE))
    if (folder / RUN_FILE).exists():
        raise RunFolderError(
            f"{folder / RUN_FILE}: the folder already holds a run; resume it (evolve --resume "
            f"{folder}) or choose another folder"
        )
    if folder.exists() and not folder.is_dir():
        raise RunFolderError(f"{folder}: a file, not a folder; choose another folder for the run")
    if folder.is_dir() and any(folder.iterdir()):
        raise RunFolderError(
            f"{folder}: not empty ({files.folder_contents(folder)}) and not a run; choose a new or "
            "empty folder (nothing in it was changed)"
        )


def remove_abandoned_creations(folder: Path) -> None:
    """Delete the half-built run folders that killed creators left beside `folder`:
    each holds its creator's lock while it lives."""
    for candidate in folder.parent.glob(f".{folder.name}.*.tmp"):
        if not candidate.is_dir():
            continue
        if not (candidate / files.LOCK_NAME).exists():
            # killed before it took its lock: nothing in it yet (a live creator
            # that far along fails to take its lock, as it would have anyway)
            with contextlib.suppress(OSError):
                candidate.rmdir()
            continue
        try:
            with files.FolderLock(candidate):
                pass
        except files.FolderBusyError:
            continue
        shutil.rmtree(candidate, ignore_errors=True)


def read_run_folder(folder) -> tuple[RunSettings, FrogSpec]:
    """The settings and model of the run in `folder`; RunFolderError names a bad file."""
    folder = Path(folder)
    run_path = folder / RUN_FILE
    if not run_path.exists() and folder.is_dir():
        raise RunFolderError(
            f"{run_path}: missing; {folder} holds no run (start one with evolve --out)"
        )
    document = read_checked_json(run_path, "run")
    try:
        settings = RunSettings.from_json(document["settings"])
    except (KeyError, TypeError, ValueError) as error:
        raise RunFolderError(f"{run_path}: bad settings: {error}") from None
    spec_path = folder / SPEC_FILE
    if not spec_path.is_file():
        raise RunFolderError(f"{spec_path}: missing (the run's model)")
    if files.sha256_of(spec_path) != document.get("spec_sha256"):
        raise RunFolderError(
            f"{spec_path}: the model changed since the run started (SHA-256 differs from "
            f"{run_path}); restore it or start a new run"
        )
    try:
        spec = load_spec(spec_path)
    except SpecFormatError as error:
        raise RunFolderError(f"{spec_path}: {error}") from None
    if "model_sha256" in document:
        _check_model_file(folder, document["model_sha256"])
        return settings, with_recorded_physics(folder / MODEL_FILE, spec, settings.mode)
    # older runs: model.xml is compared with what the spec builds on resume
    # (check_same_model), only a step and joint limits of the day taken from it
    return settings, with_recorded_physics(folder / MODEL_FILE, spec, settings.mode,
                                           unhashed_model=True)


def _check_model_file(folder: Path, recorded_sha256) -> None:
    path = folder / MODEL_FILE
    if not path.is_file():
        raise RunFolderError(
            f"{path}: missing (the MJCF the run was evolved on); restore it, or start a new run"
        )
    if files.sha256_of(path) != recorded_sha256:
        raise RunFolderError(
            f"{path}: changed since the run started (its SHA-256 differs from the one "
            f"{folder / RUN_FILE} records); the run's physics is read from it, so an edit "
            "would change what the run evolved on: restore it, or start a new run"
        )


def check_same_model(folder: Path, xml: str, mode: str) -> None:
    """Refuse to go on with a run whose model.xml (the MJCF it was evolved on,
    physics included) differs from `xml`, what this code builds from its
    spec.json and `mode`: e.g. a muscle run started before the physics
    settings per mode."""
    from ..sim.mjcf import mjcf_differences

    path = folder / MODEL_FILE
    try:
        recorded = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise RunFolderError(
            f"{path}: missing (the MJCF the run was evolved on, which going on with the run "
            "is checked against); restore it, or start a new run"
        ) from None
    except (OSError, UnicodeDecodeError) as error:
        raise RunFolderError(f"{path}: cannot read the run's MJCF: {error}") from None
    differences = mjcf_differences(recorded, xml)
    if differences:
        raise RunFolderError(
            f"{path}: this version of frog_addon builds another model from the run's "
            f"spec.json than the one the run was evolved on ({'; '.join(differences)}); a run "
            "cannot go on, or be replayed, with other physics: go on with the frog_addon "
            "version that started it, or start a new run on its model (evolve --spec "
            f"{folder / SPEC_FILE} --mode {mode} --out NEW_FOLDER)"
        )


def read_history(folder) -> list[dict]:
    """The per-generation history of the run in `folder` (its checkpoint.json,
    format and checksum checked; RunFolderError otherwise), without loading
    the algorithm's arrays."""
    document = read_checked_json(Path(folder) / CHECKPOINT_FILE, "checkpoint")
    history = document.get("history")
    if not isinstance(history, list):
        raise RunFolderError(f"{Path(folder) / CHECKPOINT_FILE}: no history list")
    return history


def _read_checkpoint_files(folder: Path) -> tuple[Path, dict, str, dict]:
    """(path, checkpoint.json's document, the key of its algorithm's state,
    that state's arrays), both files' checksums checked."""
    path = folder / CHECKPOINT_FILE
    if not path.exists() and (folder / RUN_FILE).exists():
        raise RunFolderError(never_checkpointed_message(folder, RUN_FILE, CHECKPOINT_FILE))
    document = read_checked_json(path, "checkpoint")
    _check_versions(folder, document)
    arrays_name = document.get("arrays")
    if not isinstance(arrays_name, str) or Path(arrays_name).name != arrays_name:
        raise RunFolderError(f"{path}: 'arrays' must name a file in the run folder")
    if not isinstance(document.get("arrays_sha256"), str):
        raise RunFolderError(f"{path}: no SHA-256 of its arrays; the checkpoint is damaged")
    arrays = read_npz(folder / arrays_name, document["arrays_sha256"], "the checkpoint's arrays")
    # Checkpoints from before the other algorithms name the state "esp".
    key = "optimizer" if "optimizer" in document else "esp"
    prefix = f"{key}/"
    state_arrays = {k.removeprefix(prefix): v for k, v in arrays.items() if k.startswith(prefix)}
    return path, document, key, state_arrays


def _check_versions(folder: Path, checkpoint: dict) -> None:
    """Refuse a checkpoint of version 1 beside a run.json of version 2: the run
    was made or continued by a version that writes checksums, so the
    checkpoint was turned back by hand."""
    if checkpoint["version"] >= 2 or not (folder / RUN_FILE).is_file():
        return
    run = read_json(folder / RUN_FILE, "the run's settings")
    if run.get("version") == FORMAT_VERSION:
        raise RunFolderError(
            f"{folder / CHECKPOINT_FILE}: says format version 1, but {folder / RUN_FILE} is of "
            f"version {FORMAT_VERSION}, whose runs write checkpoints of version "
            f"{FORMAT_VERSION} only (edited by hand, its checksum taken out); restore the file, "
            "or start again"
        )


def _checked_history(path: Path, document: dict, generation: int) -> list[dict]:
    history = document.get("history")
    if not isinstance(history, list) or len(history) != generation:
        raise RunFolderError(f"{path}: its history does not have one entry per generation")
    return history


def load_checkpoint(folder: Path) -> Checkpoint:
    path, document, key, state_arrays = _read_checkpoint_files(folder)
    try:
        optimizer = optimizer_from_state_dict(document[key], state_arrays)
    except (KeyError, TypeError, ValueError) as error:
        raise RunFolderError(f"{path}: bad {key} state: {error}") from None
    history = _checked_history(path, document, optimizer.generation)
    return Checkpoint(optimizer, history, files.sha256_of(path))


def checkpoint_best(folder) -> tuple[int, np.ndarray | None, list[dict]]:
    """(generations evaluated, the best genome so far or None before the
    first, the history) of the run's checkpoint, read from its files without
    rebuilding the algorithm: a CMA-ES state is rebuilt by replaying every
    generation through pycma (minutes for the frog), which asking whether a
    trajectory is current, or reporting a finished run, does not need. Going
    on with the run (resume) checks the whole state."""
    path, document, key, state_arrays = _read_checkpoint_files(Path(folder))
    meta = document.get(key)
    generation = meta.get("generation") if isinstance(meta, dict) else None
    if not isinstance(generation, int) or isinstance(generation, bool) or generation < 0:
        raise RunFolderError(f"{path}: bad {key} state: no generation count")
    history = _checked_history(path, document, generation)
    if generation == 0:
        return 0, None, history
    best = state_arrays.get("best_genome")
    if best is None:
        raise RunFolderError(f"{path}: bad {key} state: no best genome")
    return generation, np.asarray(best, dtype=np.float64), history


def trajectory_is_current(folder) -> bool:
    """True when the folder's trajectory shows the best network of its checkpoint
    (not an earlier one): from trajectory version 3 on, by the SHA-256 of that
    network (trajectory.genome_sha256); in a version 2 file, which has none, by
    the rule of the code that wrote it: saved after the last checkpoint (file
    times). A version 1 file (no floor contacts) is never current."""
    folder = Path(folder)
    try:
        meta = read_trajectory_meta(folder)
    except TrajectoryFormatError:
        return False
    generation, best_genome, _ = checkpoint_best(folder)
    if generation == 0:
        return False
    arrays = folder / str(meta.get("arrays", "trajectory.npz"))
    if not arrays.is_file():
        return False  # its arrays deleted: replayed again (exact), not a blocked bake
    if meta["version"] >= 3:
        return meta.get("genome_sha256") == genome_sha256(best_genome)
    if meta["version"] == 2:
        return trajectory_v2_is_current(folder / TRAJECTORY_JSON, folder / CHECKPOINT_FILE)
    return False


def write_run_file(folder: Path, settings: RunSettings) -> None:
    """run.json of a new run, after its spec.json and model.xml."""
    files.write_checked_json(
        folder / RUN_FILE,
        {
            "format": RUN_FORMAT,
            "version": FORMAT_VERSION,
            "settings": asdict(settings),
            "spec_sha256": files.sha256_of(folder / SPEC_FILE),
            "model_sha256": files.sha256_of(folder / MODEL_FILE),
        },
    )


def save_checkpoint(folder: Path, optimizer, history: list[dict]) -> str:
    """The optimizer's state and the history as the folder's checkpoint (its
    arrays file first, checkpoint.json last), then the older arrays files
    deleted; the SHA-256 of the checkpoint.json written."""
    meta, arrays = optimizer.state_dict()
    arrays_name = f"checkpoint-{optimizer.generation:06d}.npz"
    arrays_path = folder / arrays_name
    files.write_npz(arrays_path, {f"optimizer/{k}": v for k, v in arrays.items()})
    path = folder / CHECKPOINT_FILE
    files.write_checked_json(
        path,
        {
            "format": CHECKPOINT_FORMAT,
            "version": FORMAT_VERSION,
            "arrays": arrays_name,
            "arrays_sha256": files.sha256_of(arrays_path),
            "optimizer": meta,
            "history": history,
        },
    )
    sha256 = files.sha256_of(path)
    remove_old_arrays(folder, optimizer.generation)
    return sha256


def remove_old_arrays(folder: Path, generation: int) -> None:
    """Delete the arrays files of earlier checkpoints (a kill may have left one)."""
    current = f"checkpoint-{generation:06d}.npz"
    for old in folder.glob("checkpoint-*.npz"):
        if old.name != current:
            old.unlink(missing_ok=True)
