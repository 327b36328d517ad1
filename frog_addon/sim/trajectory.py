"""The best controller replayed: what the frog did, frame by frame.

A Trajectory holds, per control frame, every body's world pose, the joint
angles, the actuators' controls, lengths and forces, the head position,
which feet touch the floor and whether any part of the frog does. It is what
the Blender bake consumes, and it loads with numpy and json alone (no
MuJoCo), so a machine that only renders can read it.

  trajectory = replay(compiled, genome, symmetric=True)     # needs mujoco
  save_trajectory(trajectory, "runs/x")                      # trajectory.json + .npz
  trajectory = load_trajectory("runs/x")                     # numpy + json only
  trajectory.body_position_m[frame, trajectory.body_index("torso")]
  relabelled_trajectory(trajectory, "muscle/", (0, 0.2, 0))  # beside another frog

A run's best network is replayed and saved by EvolutionRun.replay_best().

Frames: frame 0 is the initial keyframe, frame t (1..episode_steps) the state
after control step t, at time t * control_step_s. `control[t]` is the control
applied during step t (frame 0 holds zeros: nothing was applied yet).

Units and conventions: metres, radians, seconds; quaternions are MuJoCo's
(w, x, y, z), world frame. In muscle mode `control` is the muscle activation z
in [0, 1], `actuator_length` the muscle (tendon) length in metres and
`actuator_force` its force in newtons (negative: a pull); in skeleton mode
`control` is the servo command in [-1, 1], `actuator_length` the joint angle
(rad) and `actuator_force` the servo torque (N m).

`floor_contact[t]` (version 2) is True when any frog geom touches the floor
at frame t: what metrics.py counts airborne phases from. Version 1 files
(without it) still load, with `floor_contact = None`.

Sharp edges: keep mujoco imports out of this module's top level (replay()
imports it when called), so that loading stays MuJoCo-free. The replay's
fitness equals the batch evaluation's for the same genome, bit for bit.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..model.files import (
    FileFormatError,
    check_format,
    make_parent_folder,
    read_json,
    sha256_of,
    verified,
    write_checked_json,
    write_npz,
)
from ..sim.old_folders import TRAJECTORY_ARRAYS_SINCE_V2

TRAJECTORY_FORMAT = "frog_addon.trajectory"
TRAJECTORY_VERSION = 3
# Versions load_trajectory reads; version 1 lacks floor_contact, versions 1 and
# 2 the genome's and the arrays' checksums.
READABLE_VERSIONS = (1, 2, 3)
TRAJECTORY_JSON = "trajectory.json"
TRAJECTORY_NPZ = "trajectory.npz"

_ARRAYS = (
    "time_s",
    "body_position_m",
    "body_quaternion_wxyz",
    "joint_angle_rad",
    "control",
    "actuator_length",
    "actuator_force",
    "head_position_m",
    "foot_contact",
    "light_position_m",
)


class TrajectoryFormatError(FileFormatError):
    """A trajectory file is missing, corrupt or not ours; the message names it."""


@dataclass
class Trajectory:
    mode: str
    control_step_s: float
    fitness: float
    """The head's distance to the light summed over the control steps (m)."""
    body_names: tuple[str, ...]
    joint_names: tuple[str, ...]
    actuator_names: tuple[str, ...]
    foot_names: tuple[str, ...]
    time_s: np.ndarray  # (F,)
    body_position_m: np.ndarray  # (F, bodies, 3)
    body_quaternion_wxyz: np.ndarray  # (F, bodies, 4)
    joint_angle_rad: np.ndarray  # (F, joints)
    control: np.ndarray  # (F, actuators)
    actuator_length: np.ndarray  # (F, actuators)
    actuator_force: np.ndarray  # (F, actuators)
    head_position_m: np.ndarray  # (F, 3)
    foot_contact: np.ndarray  # (F, feet) bool
    light_position_m: np.ndarray  # (3,)
    floor_contact: np.ndarray | None = None
    """(F,) bool: any frog geom touches the floor; None in version 1 files."""
    genome_sha256: str | None = None
    """genome_sha256() of the network replayed: ties the trajectory to the
    checkpoint whose best network it shows (None in files before version 3)."""

    @property
    def n_frames(self) -> int:
        return len(self.time_s)

    def body_index(self, name: str) -> int:
        try:
            return self.body_names.index(name)
        except ValueError:
            raise KeyError(
                f"no body {name!r} in the trajectory; bodies: {self.body_names}"
            ) from None


def genome_sha256(genome: np.ndarray) -> str:
    """The SHA-256 of a genome's float64 values (shape included)."""
    genome = np.ascontiguousarray(genome, dtype=np.float64)
    return hashlib.sha256(repr(genome.shape).encode() + genome.tobytes()).hexdigest()


def replay(compiled, genome: np.ndarray, symmetric: bool = True) -> Trajectory:
    """Run one network (neuron genomes (H, L)) on one MjData and record it."""
    import mujoco

    from ..sim.controller import ElmanNetworks
    from ..sim.evaluation import ControlIO

    model, layout = compiled.model, compiled.layout
    io = ControlIO.of(layout, symmetric)
    genome = np.asarray(genome, dtype=np.float64)
    shape = io.network_shape(genome.shape[0])
    network = ElmanNetworks.from_neuron_genomes(shape, genome[None], io.output_kind)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, layout.initial_key)
    mujoco.mj_forward(model, data)

    frames = layout.episode_steps + 1
    body_ids = np.asarray(layout.body_ids)
    foot_ids = np.asarray(layout.foot_geom_ids)
    joint_adr = np.asarray(layout.joint_qposadr)
    record = {
        "body_position_m": np.zeros((frames, len(body_ids), 3)),
        "body_quaternion_wxyz": np.zeros((frames, len(body_ids), 4)),
        "joint_angle_rad": np.zeros((frames, len(joint_adr))),
        "control": np.zeros((frames, model.nu)),
        "actuator_length": np.zeros((frames, model.nu)),
        "actuator_force": np.zeros((frames, model.nu)),
        "head_position_m": np.zeros((frames, 3)),
        "foot_contact": np.zeros((frames, len(foot_ids)), dtype=bool),
        "floor_contact": np.zeros(frames, dtype=bool),
    }
    head = layout.head_sensor_adr

    def capture(frame: int) -> None:
        record["body_position_m"][frame] = data.xpos[body_ids]
        record["body_quaternion_wxyz"][frame] = data.xquat[body_ids]
        record["joint_angle_rad"][frame] = data.qpos[joint_adr]
        record["control"][frame] = data.ctrl if frame else 0.0
        record["actuator_length"][frame] = data.actuator_length
        record["actuator_force"][frame] = data.actuator_force
        record["head_position_m"][frame] = data.sensordata[head : head + 3]
        touching = set()
        for geom1, geom2 in data.contact.geom[: data.ncon]:
            if geom1 == layout.floor_geom_id:
                touching.add(int(geom2))
            elif geom2 == layout.floor_geom_id:
                touching.add(int(geom1))
        record["foot_contact"][frame] = [int(g) in touching for g in foot_ids]
        record["floor_contact"][frame] = bool(touching)

    capture(0)
    fitness = 0.0
    for step in range(1, frames):
        inputs = io.inputs(data.sensordata[None], data.qpos[None])
        data.ctrl[:] = io.controls(network.step(inputs))[0]
        for _ in range(layout.substeps):
            mujoco.mj_step(model, data)
        # the batch evaluation reads sensors after position/velocity stages at
        # the new state; mj_forward gives the same values here
        mujoco.mj_forward(model, data)
        if not np.isfinite(data.qpos).all() or data.warning.number.any():
            fitness = math.inf
        if math.isfinite(fitness):
            fitness += float(io.head_distance(data.sensordata[None])[0])
        capture(step)

    return Trajectory(
        mode=layout.mode,
        control_step_s=layout.control_step_s,
        fitness=fitness,
        body_names=tuple(layout.body_names),
        joint_names=tuple(layout.joint_names),
        actuator_names=tuple(layout.actuator_names),
        foot_names=tuple(model.geom(int(g)).name for g in foot_ids),
        time_s=np.arange(frames) * layout.control_step_s,
        light_position_m=np.asarray(layout.light_position_m, dtype=np.float64).copy(),
        genome_sha256=genome_sha256(genome),
        **record,
    )


def relabelled_trajectory(trajectory: Trajectory, prefix: str, offset_m) -> Trajectory:
    """The trajectory of a frog whose elements are named `prefix` + name and
    which stands `offset_m` away (see model.spec.relabelled)."""
    offset = np.asarray(offset_m, dtype=float)
    return replace(
        trajectory,
        body_names=tuple(prefix + n for n in trajectory.body_names),
        joint_names=tuple(prefix + n for n in trajectory.joint_names),
        actuator_names=tuple(prefix + n for n in trajectory.actuator_names),
        foot_names=tuple(prefix + n for n in trajectory.foot_names),
        body_position_m=trajectory.body_position_m + offset,
        head_position_m=trajectory.head_position_m + offset,
        light_position_m=trajectory.light_position_m + offset,
    )


def _paths(path) -> tuple[Path, Path]:
    """(json, npz) for a run folder or for either file's path."""
    path = Path(path)
    if path.suffix in (".json", ".npz") and not path.is_dir():
        return path.with_suffix(".json"), path.with_suffix(".npz")
    return path / TRAJECTORY_JSON, path / TRAJECTORY_NPZ


def save_trajectory(trajectory: Trajectory, path) -> tuple[Path, Path]:
    """Write trajectory.json + trajectory.npz into a folder (or next to a given
    .json/.npz path), each atomically (files.py); the .json records the SHA-256
    of the .npz and of its own content."""
    json_path, npz_path = _paths(path)
    for target in (json_path, npz_path):
        if target.is_dir():
            raise TrajectoryFormatError(f"{target}: a folder; give the trajectory another path")
    make_parent_folder(json_path)
    arrays = {name: getattr(trajectory, name) for name in _ARRAYS}
    for name in TRAJECTORY_ARRAYS_SINCE_V2:
        if getattr(trajectory, name) is not None:
            arrays[name] = getattr(trajectory, name)
    write_npz(npz_path, arrays)
    write_checked_json(
        json_path,
        {
            "format": TRAJECTORY_FORMAT,
            "version": TRAJECTORY_VERSION,
            "arrays": npz_path.name,
            "arrays_sha256": sha256_of(npz_path),
            "genome_sha256": trajectory.genome_sha256,
            "mode": trajectory.mode,
            "control_step_s": trajectory.control_step_s,
            "fitness": trajectory.fitness if math.isfinite(trajectory.fitness) else None,
            "n_frames": trajectory.n_frames,
            "body_names": list(trajectory.body_names),
            "joint_names": list(trajectory.joint_names),
            "actuator_names": list(trajectory.actuator_names),
            "foot_names": list(trajectory.foot_names),
        },
    )
    return json_path, npz_path


def read_trajectory_meta(path) -> dict:
    """trajectory.json's content (a run folder or the .json/.npz path), its
    format checked; TrajectoryFormatError otherwise."""
    json_path, _ = _paths(path)
    if not json_path.exists() and json_path.parent.is_dir():
        raise TrajectoryFormatError(f"{json_path}: missing; replay the run first")
    try:
        meta = read_json(json_path, "a trajectory")
        check_format(json_path, meta, TRAJECTORY_FORMAT, READABLE_VERSIONS, "trajectory")
    except FileFormatError as error:
        raise TrajectoryFormatError(str(error)) from None
    newer = [name for name in ("sha256", "genome_sha256", "arrays_sha256") if name in meta]
    if meta["version"] < 3 and newer:
        raise TrajectoryFormatError(
            f"{json_path}: says trajectory version {meta['version']} but has "
            f"{', '.join(newer)}, which only version 3 files have (edited by hand); replay "
            "the run again"
        )
    if meta["version"] >= 3:
        try:
            meta = verified(json_path, meta, "a trajectory")
        except FileFormatError as error:
            raise TrajectoryFormatError(f"{error}; replay the run again") from None
    return meta


def load_trajectory(path) -> Trajectory:
    """Read a trajectory saved by save_trajectory (a run folder or the .json/.npz path)."""
    json_path, npz_path = _paths(path)
    meta = read_trajectory_meta(json_path)
    newer = TRAJECTORY_ARRAYS_SINCE_V2 if meta["version"] >= 2 else ()
    arrays_name = meta.get("arrays", npz_path.name)
    if not isinstance(arrays_name, str) or Path(arrays_name).name != arrays_name:
        raise TrajectoryFormatError(
            f"{json_path}: 'arrays' must name a file beside it, not {arrays_name!r}"
        )
    npz_path = json_path.parent / arrays_name
    if not npz_path.is_file():
        raise TrajectoryFormatError(f"{npz_path}: missing (the arrays of {json_path})")
    if meta["version"] >= 3 and sha256_of(npz_path) != meta.get("arrays_sha256"):
        raise TrajectoryFormatError(
            f"{npz_path}: its SHA-256 differs from the one {json_path} records (damaged, or "
            "from another replay); replay the run again"
        )
    try:
        with np.load(npz_path, allow_pickle=False) as archive:
            arrays = {name: archive[name] for name in _ARRAYS + newer}
    except Exception as error:  # zipfile errors, missing keys, object arrays
        raise TrajectoryFormatError(
            f"{npz_path}: not readable trajectory arrays: {error}"
        ) from None
    try:
        trajectory = Trajectory(
            mode=str(meta["mode"]),
            control_step_s=float(meta["control_step_s"]),
            fitness=math.inf if meta["fitness"] is None else float(meta["fitness"]),
            body_names=tuple(meta["body_names"]),
            joint_names=tuple(meta["joint_names"]),
            actuator_names=tuple(meta["actuator_names"]),
            foot_names=tuple(meta["foot_names"]),
            genome_sha256=meta.get("genome_sha256"),
            **arrays,
        )
    except (KeyError, TypeError, ValueError) as error:
        raise TrajectoryFormatError(f"{json_path}: incomplete trajectory: {error}") from None
    _check_shapes(trajectory, json_path)
    return trajectory


def _check_shapes(t: Trajectory, source: Path) -> None:
    n = t.n_frames
    expected = {
        "body_position_m": (n, len(t.body_names), 3),
        "body_quaternion_wxyz": (n, len(t.body_names), 4),
        "joint_angle_rad": (n, len(t.joint_names)),
        "control": (n, len(t.actuator_names)),
        "actuator_length": (n, len(t.actuator_names)),
        "actuator_force": (n, len(t.actuator_names)),
        "head_position_m": (n, 3),
        "foot_contact": (n, len(t.foot_names)),
        "light_position_m": (3,),
        "floor_contact": (n,),
    }
    for name, shape in expected.items():
        if getattr(t, name) is not None and getattr(t, name).shape != shape:
            raise TrajectoryFormatError(
                f"{source}: array {name!r} has shape {getattr(t, name).shape}, want {shape}"
            )
