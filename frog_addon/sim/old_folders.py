"""Folders written by earlier versions: the one place that knows how they
differ from today's and how they are still read, replayed and continued.

What differs, by the format versions the files record:

- a run folder whose spec.json leaves the physics substeps or the joint
  limits to the mode's default and was evolved at an earlier default: its
  model.xml records them, so the run goes on, replays and bakes on the
  physics it was evolved on (`with_recorded_physics`; from a run.json without
  a SHA-256 of its model.xml only the defaults of then,
  RUN_UNHASHED_MODEL_SUBSTEPS and MuJoCo's own limits); a comparison refuses
  to put new runs beside such a run (`evolved_with_other_physics`);
- an example run of version 1 whose spec.json records no substeps: made at
  today's default or at the muscle frog's earlier one
  (EXAMPLE_V1_EARLIER_MUSCLE_SUBSTEPS), whichever gives its recorded fitness
  (`example_specs_to_try`); one that records no joint limits was made with
  MuJoCo's own (`example_with_limits_of_then`);
- a run.json without a checkpoint.json, which only code that did not yet
  create run folders atomically could leave (`never_checkpointed_message`);
- trajectory.json of version 1 (no floor contacts: never current, replayed
  again) and version 2 (no SHA-256 of the network it shows: current when
  saved after the last checkpoint, `trajectory_v2_is_current`).

    spec = with_recorded_physics(folder / "model.xml", spec, mode)
    for spec in example_specs_to_try(example.spec, mode): ...

tests/core/test_old_folders.py and tests/blender/test_old_folders.py read,
resume, replay, report and bake folders of those formats
(tests/fixtures/run_format_v1).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import replace
from pathlib import Path

from ..model.spec import FrogSpec, JointLimits
from . import physics_options
from .physics_options import MUJOCO_JOINT_LIMITS, same_joint_limits

# The substeps per control step that runs whose run.json records no SHA-256
# of model.xml (written before it did) were evolved at besides today's, by
# mode: the defaults of then. Any other step in such a model.xml is an edit.
RUN_UNHASHED_MODEL_SUBSTEPS = {"muscle": (7,), "skeleton": ()}
# The muscle frog's earlier default physics step, which version-1 examples
# whose spec.json records no substeps may have been made at.
EXAMPLE_V1_EARLIER_MUSCLE_SUBSTEPS = 7
# Trajectory arrays added in version 2 (absent from version 1 files: loaded as None).
TRAJECTORY_ARRAYS_SINCE_V2 = ("floor_contact",)


def recorded_substeps(recorded: str, control_step_s: float) -> int | None:
    """The physics substeps per control step of the MJCF `recorded` (a run
    folder's model.xml): its `<option timestep>` into `control_step_s`; None
    when it has none that divides the control step."""
    try:
        option = ET.fromstring(recorded).find("option")
        timestep = float(option.get("timestep")) if option is not None else math.nan
    except (ET.ParseError, TypeError, ValueError):
        return None
    if not math.isfinite(timestep) or timestep <= 0:
        return None
    count = round(control_step_s / timestep)
    return count if count >= 1 and math.isclose(count * timestep, control_step_s,
                                                rel_tol=1e-9) else None


def recorded_joint_limits(recorded: str) -> JointLimits | None:
    """The joint limits of the MJCF `recorded` (a run folder's model.xml): its
    first hinge's solreflimit, solimplimit and margin, MuJoCo's defaults
    where it leaves them out (as every model before the joint-limit study
    did); None when it has no readable hinge."""
    try:
        hinge = next((j for j in ET.fromstring(recorded).iter("joint")
                      if j.get("type") == "hinge"), None)
        if hinge is None:
            return None
        default = MUJOCO_JOINT_LIMITS

        def numbers(key, fallback):
            text = hinge.get(key)
            return fallback if text is None else tuple(float(v) for v in text.split())

        solref, solimp = numbers("solreflimit", default.solref), numbers("solimplimit",
                                                                          default.solimp)
        (margin,) = numbers("margin", (default.margin_rad,))
        if len(solref) != 2 or len(solimp) != 5:
            return None
        return JointLimits(solref=solref, solimp=solimp, margin_rad=margin)
    except (ET.ParseError, ValueError):
        return None


def with_recorded_physics(model_path: Path, spec: FrogSpec, mode: str,
                          unhashed_model: bool = False) -> FrogSpec:
    """`spec` stepped and limited as the run was evolved: a spec that leaves
    the substeps or the joint limits to the mode's default gets those its
    model.xml (`model_path`) records, so that a run started before a default
    changed (the muscle frog's earlier 7 substeps, MuJoCo's own joint limits
    before the joint-limit study) goes on, replays and bakes on its own
    physics. `unhashed_model` (a model.xml no checksum vouches for): only the
    defaults of then (RUN_UNHASHED_MODEL_SUBSTEPS, MuJoCo's limits); anything
    else is an edit, which resuming names."""
    env = spec.environment
    if env.substeps is not None and env.joint_limits is not None:
        return spec
    try:
        recorded = Path(model_path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError):
        return spec  # going on with the run checks the file and says what is wrong
    if env.substeps is None:
        substeps = recorded_substeps(recorded, env.control_step_s)
        if substeps is not None and substeps != physics_options.substeps(spec, mode) and (
                not unhashed_model or substeps in RUN_UNHASHED_MODEL_SUBSTEPS[mode]):
            env = replace(env, substeps=substeps)
    if env.joint_limits is None:
        limits = recorded_joint_limits(recorded)
        if limits is not None and not same_joint_limits(
                limits, physics_options.joint_limits(spec, mode)) and (
                not unhashed_model or same_joint_limits(limits, MUJOCO_JOINT_LIMITS)):
            env = replace(env, joint_limits=limits)
    return spec if env == spec.environment else replace(spec, environment=env)


def evolved_with_other_physics(saved: FrogSpec, wanted: FrogSpec) -> bool:
    """Whether a run's model `saved` (stepped and limited as read from its
    folder) is the model `wanted` but for the substeps and joint limits it was
    evolved with."""
    from ..model.spec import spec_to_json

    stepped = replace(saved, environment=replace(
        saved.environment, substeps=wanted.environment.substeps,
        joint_limits=wanted.environment.joint_limits))
    return spec_to_json(stepped) == spec_to_json(wanted)


def example_specs_to_try(spec: FrogSpec, mode: str) -> list[FrogSpec]:
    """The models an example run with `spec` may have been made on, besides
    `spec` itself: at the earlier muscle default when its spec.json records no
    substeps."""
    if spec.environment.substeps is not None or mode != "muscle":
        return []
    return [replace(spec, environment=replace(
        spec.environment, substeps=EXAMPLE_V1_EARLIER_MUSCLE_SUBSTEPS))]


def never_checkpointed_message(folder: Path, run_file: str, checkpoint_file: str) -> str:
    """The message for a run.json without a checkpoint.json: only code that
    did not yet create run folders atomically could leave one, cut off
    between the two files."""
    return (
        f"{folder}: holds a run that never saved its first checkpoint ({run_file}, no "
        f"{checkpoint_file}: it was cut off while being created, by a version before run "
        "folders were made atomically); nothing was evolved in it, so nothing is lost by "
        "deleting the folder and starting the run again, or choose another folder"
    )


def trajectory_v2_is_current(trajectory_json: Path, checkpoint_json: Path) -> bool:
    """A version 2 trajectory, which records no SHA-256 of its network, by the
    rule of the code that wrote it: current when saved after the last
    checkpoint (file times)."""
    return trajectory_json.stat().st_mtime >= checkpoint_json.stat().st_mtime


def example_with_limits_of_then(spec: FrogSpec) -> FrogSpec:
    """An example's spec.json that leaves the joint limits unset was written
    before examples recorded them, when every model had MuJoCo's own: its
    spec says so, and its replay uses them."""
    if spec.environment.joint_limits is not None:
        return spec
    return replace(spec, environment=replace(spec.environment,
                                             joint_limits=MUJOCO_JOINT_LIMITS))
