"""The file's actuators on what was imported: the add-on's muscle law on a
tendon gives the muscle its K, B, U (and maximum pull) exactly; a motor or
position actuator on a hinge becomes the hinge's servo cap (its peak
torque); every other actuator is reported as not imported.
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np

from ...model import mjcf_names as names
from ...model.muscle import DEFAULT_MAX_PULL_PER_U
from ...model.plausibility import RANGES
from ...model.spec import HingeJoint, VirtualMuscle
from .. import mjcf
from .muscles import DEFAULT_MAX_FORCE_N
from .state import ReaderState, same


class Actuators(ReaderState):
    def _actuators(self, joints: list[HingeJoint], muscles: list[VirtualMuscle]) -> None:
        m = self.model
        self._muscle_actuators: list[str] = []
        self._servo_joints: dict[str, tuple[int, ...]] = {}
        self._limiters = False
        joints_by_name = {j.name: i for i, j in enumerate(joints)}
        muscles_by_name = {mu.name: i for i, mu in enumerate(muscles)}
        actuated = set()
        initial_lengths = self._tendon_lengths(self._initial_pose)
        for act in range(m.nu):
            name = self._name(mujoco.mjtObj.mjOBJ_ACTUATOR, act, f"actuator{act}")
            trn, target = m.actuator_trntype[act], int(m.actuator_trnid[act, 0])
            if trn == mujoco.mjtTrn.mjTRN_TENDON and target in self.muscle_of_tendon:
                index = muscles_by_name[self.muscle_of_tendon[target]]
                law = self._addon_muscle_law(act, float(initial_lengths[target]))
                if law is None:
                    self.report.unsupported.append(
                        f"actuator {name!r} on tendon {muscles[index].name!r}: not the add-on's"
                        " muscle law (a general actuator with an affine gain, ctrl 0..1);"
                        " the tendon is a muscle of strength"
                        f" {DEFAULT_MAX_FORCE_N:g} N")
                else:
                    muscles[index] = dataclasses.replace(muscles[index], **law)
                    self._muscle_actuators.append(muscles[index].name)
                actuated.add(target)
                continue
            if trn == mujoco.mjtTrn.mjTRN_JOINT and target in self.joint_name:
                joint_name = self.joint_name[target]
                if name.endswith((names.POSITIVE_LIMIT_SUFFIX, names.NEGATIVE_LIMIT_SUFFIX)) \
                        and self.addon:
                    self._limiters = True
                    continue
                index = joints_by_name[joint_name]
                if self.addon:
                    self._servo_joints[joint_name] = (act,)
                    continue
                torque = self._servo_torque(act, name, joint_name)
                if torque is not None:
                    self._servo_joints[joint_name] = (act,)
                    joints[index] = dataclasses.replace(joints[index], servo_max_torque_nm=torque)
                continue
            if trn == mujoco.mjtTrn.mjTRN_JOINT:
                what = f"joint {self._joint_label(target)}, which is not imported"
            elif trn == mujoco.mjtTrn.mjTRN_TENDON:
                tendon = self._name(mujoco.mjtObj.mjOBJ_TENDON, target, f"#{target}")
                what = f"tendon {tendon!r}, which is not imported"
            else:
                what = f"a {mujoco.mjtTrn(trn).name[len('mjTRN_'):].lower()} transmission"
            self.report.unsupported.append(f"actuator {name!r}: drives {what}")
        for tendon, muscle in self.muscle_of_tendon.items():
            if tendon not in actuated and not self.addon:
                self.report.changed.append(
                    f"tendon {muscle!r}: passive in the file; it becomes a muscle (with an"
                    f" actuator) of strength {DEFAULT_MAX_FORCE_N:g} N")

    def _tendon_lengths(self, qpos) -> np.ndarray:
        data = mujoco.MjData(self.model)
        data.qpos[:] = qpos
        mujoco.mj_forward(self.model, data)
        return data.ten_length.copy()

    def _addon_muscle_law(self, act: int, length: float) -> dict | None:
        """K, B, U (and the maximum pull) of the add-on's muscle actuator:
        ctrl (g0 + g1 l + g2 dl/dt), g0 = -U (1 - K L), g1 = -U K, g2 = -U B,
        with L the tendon's length in the initial pose (the same law for any
        other L with U and K to match)."""
        m = self.model
        if not (m.actuator_gaintype[act] == mujoco.mjtGain.mjGAIN_AFFINE
                and m.actuator_biastype[act] == mujoco.mjtBias.mjBIAS_NONE
                and m.actuator_dyntype[act] == mujoco.mjtDyn.mjDYN_NONE
                and tuple(m.actuator_ctrlrange[act]) == (0.0, 1.0)
                and m.actuator_gear[act, 0] == 1.0):
            return None
        g0, g1, g2 = (float(v) for v in m.actuator_gainprm[act, :3])
        tendon = int(m.actuator_trnid[act, 0])
        natural = None
        if m.tendon_stiffness[tendon] > 0 and m.tendon_lengthspring[tendon][0] == 0.0:
            natural = float(m.tendon_lengthspring[tendon][1])
        used = length if natural is None else natural
        force = -g0 - g1 * used
        if not force > 0 or g1 > 0 or g2 > 0:
            return None
        low, high = m.actuator_forcerange[act]
        pull = -float(low) if m.actuator_forcelimited[act] and high == 0.0 and low < 0 else None
        if pull is not None and same(pull, DEFAULT_MAX_PULL_PER_U * force):
            pull = None
        return {"max_force_n": force, "elastic_k_per_m": -g1 / force,
                "viscous_b_s_per_m": -g2 / force, "max_pull_n": pull,
                "natural_length_m": natural}

    def _servo_torque(self, act: int, name: str, joint: str) -> float | None:
        """A hinge actuator's peak torque (N m): a motor's gear times its
        largest control, a position servo's force limit; None (reported) for
        other kinds."""
        m = self.model
        gain, bias = m.actuator_gaintype[act], m.actuator_biastype[act]
        gear = abs(float(m.actuator_gear[act, 0]))
        control = float(np.max(np.abs(m.actuator_ctrlrange[act]))) if m.actuator_ctrllimited[act] \
            else math.inf
        limit = float(np.max(np.abs(m.actuator_forcerange[act]))) \
            if m.actuator_forcelimited[act] else math.inf
        if gain == mujoco.mjtGain.mjGAIN_FIXED and bias == mujoco.mjtBias.mjBIAS_NONE:
            torque = min(gear * float(m.actuator_gainprm[act, 0]) * control, limit)
            kind = "motor"
        elif gain == mujoco.mjtGain.mjGAIN_FIXED and bias == mujoco.mjtBias.mjBIAS_AFFINE \
                and m.actuator_biasprm[act, 1] < 0:
            kp = float(m.actuator_gainprm[act, 0]) * gear
            torque = min(limit, kp * mjcf.SERVO_FULL_TORQUE_ERROR_RAD)
            kind = "position servo"
        else:
            self.report.unsupported.append(
                f"actuator {name!r} on hinge {joint!r}: no add-on equivalent (the add-on drives"
                " a hinge by its position servo or by muscles)")
            return None
        if not math.isfinite(torque) or torque <= 0:
            self.report.unsupported.append(
                f"actuator {name!r} on hinge {joint!r}: a {kind} without a finite torque")
            return None
        torque = min(torque, RANGES["servo_max_torque_nm"][1])
        self.report.changed.append(
            f"actuator {name!r} ({kind}) on hinge {joint!r}: the add-on's position servo,"
            f" capped at its peak torque {torque:.6g} N m")
        return torque
