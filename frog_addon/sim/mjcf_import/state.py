"""What every part of the MJCF reader shares: the compiled model in its
reference pose (qpos0), the report being written, the names given so far
(unique across kinds, as Blender's objects are) and which MuJoCo bodies make
up which kept body; the look-ups by MuJoCo name and id, and whether the file
is the add-on's own export. Each job's mixin (bodies, joints, muscles,
actuators, world, servos) reads and adds to this state; `reader.Reader`
runs them in order.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from ...model import mjcf_names as names
from .report import ImportReport

# Two numbers this close count as the same (recognising the add-on's values).
SAME_REL = 1e-9


def vec(values) -> tuple[float, ...]:
    return tuple(float(v) for v in values)


def mat_to_quat(matrix) -> np.ndarray:
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.asarray(matrix, float).reshape(9))
    return quat


def same(a: float, b: float) -> bool:
    return math.isclose(a, b, rel_tol=SAME_REL, abs_tol=1e-12)


class ReaderState:
    """The reader's state; the attributes below the constructor's are set by
    the job named beside each, before the later jobs read them."""

    joint_name: dict[int, str]  # joints: MuJoCo joint id -> the hinge's name
    _joint_ref: dict[int, float]  # joints: MuJoCo joint id -> its ref (rad)
    _initial_pose: np.ndarray  # reader: the qpos of the "initial" key, else qpos0
    muscle_of_tendon: dict[int, str]  # muscles: tendon id (or -1 - index) -> muscle
    _muscle_actuators: list[str]  # actuators: the muscles with the add-on's law
    _servo_joints: dict[str, tuple[int, ...]]  # actuators: hinge -> its servo
    _limiters: bool  # actuators: the file has muscle-envelope limiters
    _floor: int  # world: the floor plane's geom, or -1

    def __init__(self, model: mujoco.MjModel, mj_spec, report: ImportReport, stem: str):
        self.model = model
        self.mj_spec = mj_spec
        self.report = report
        self.stem = stem
        self.data = mujoco.MjData(model)
        mujoco.mj_forward(model, self.data)  # at qpos0: the reference pose
        self.body_name: dict[int, str] = {}
        self.kept_body: dict[int, int] = {}  # MuJoCo body id -> the kept body it is part of
        self.joint_of_body: dict[int, int] = {}  # kept body -> its hinge (MuJoCo joint id)
        self.addon = self._is_addon_file()
        # Blender gives every element one object, so names are unique across
        # bodies, joints and muscles (MuJoCo's namespaces are per kind)
        self.used_names: set[str] = set()

    # --- names --------------------------------------------------------------

    def _name(self, objtype, index: int, fallback: str) -> str:
        name = mujoco.mj_id2name(self.model, objtype, index)
        return name if name else fallback

    def _site(self, name: str) -> int:
        return mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, name)

    def _is_addon_file(self) -> bool:
        """The add-on's own export: its light, head and torso sites, its root
        joint and its eyes' light sensors."""
        return all(self._site(n) >= 0 for n in (names.LIGHT_SITE, names.HEAD_SITE,
                                                 names.TORSO_SITE)) and mujoco.mj_name2id(
            self.model, mujoco.mjtObj.mjOBJ_JOINT, names.ROOT_JOINT) >= 0 and all(
            self._site(names.eye_site(eye)) >= 0 for eye in self._eye_names()) and bool(
            self._eye_names())

    def _eye_names(self) -> list[str]:
        """The eyes of an add-on file, by its light sensors, in their order."""
        prefix = names.eye_sensor("")
        return [self._name(mujoco.mjtObj.mjOBJ_SENSOR, s, "")[len(prefix):]
                for s in range(self.model.nsensor)
                if self._name(mujoco.mjtObj.mjOBJ_SENSOR, s, "").startswith(prefix)]

    def _unique(self, name: str, kind: str, suffix: str) -> str:
        """`name`, or `name_suffix` (and a number) when another element has it."""
        given, candidate, count = name, name, 1
        while candidate in self.used_names:
            candidate = f"{given}_{suffix}" if count == 1 else f"{given}_{suffix}{count}"
            count += 1
        self.used_names.add(candidate)
        if candidate != given:
            self.report.renamed[candidate] = given
            self.report.changed.append(
                f"{kind} {given!r} renamed {candidate!r}: another element has its name")
        return candidate

    def _joint_label(self, joint: int) -> str:
        kind = mujoco.mjtJoint(self.model.jnt_type[joint]).name[len("mjJNT_"):].lower()
        return f"{self._name(mujoco.mjtObj.mjOBJ_JOINT, joint, f'#{joint}')!r} ({kind})"
