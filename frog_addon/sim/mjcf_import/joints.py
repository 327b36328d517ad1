"""The kept bodies' hinges as `HingeJoint`s: world anchor and axis, the
range and initial angle counted from the hinge's `ref`, stiffness and
damping; in an add-on file's order (its angle sensors'), with what the
add-on keeps in another form (armature, friction loss, springref) reported.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from ...model import mjcf_names as names
from ...model.plausibility import RANGES
from ...model.spec import HingeJoint
from .. import mjcf_writer
from .state import ReaderState, same, vec


class Joints(ReaderState):
    def _joints(self) -> list[HingeJoint]:
        m, d = self.model, self.data
        order = list(self.joint_of_body.items())
        sensor_order = self._sensor_order(names.angle_sensor, [
            self._name(mujoco.mjtObj.mjOBJ_JOINT, j, "") for _, j in order])
        if sensor_order is not None:
            order = [order[i] for i in sensor_order]
        joints = []
        self.joint_name: dict[int, str] = {}
        self._joint_ref: dict[int, float] = {}
        for body, joint in order:
            name = self._unique(self._name(mujoco.mjtObj.mjOBJ_JOINT, joint,
                                           f"{self.body_name[body]}_hinge"), "joint", "joint")
            ref = float(m.qpos0[m.jnt_qposadr[joint]])
            if m.jnt_limited[joint]:
                low, high = (float(v) - ref for v in m.jnt_range[joint])
            else:
                low, high = RANGES["angle_rad"]
                self.report.changed.append(
                    f"joint {name!r}: unlimited; given the range [-2 pi, 2 pi]")
            dof = m.jnt_dofadr[joint]
            self._joint_notes(joint, name, ref, dof)
            initial = float(self._initial_pose[m.jnt_qposadr[joint]]) - ref
            if not low <= initial <= high:
                initial = min(max(initial, low), high)
                self.report.changed.append(
                    f"joint {name!r}: its reference angle is outside its range; episodes start"
                    f" at {math.degrees(initial):.6g} deg, the nearest limit")
            joints.append(HingeJoint(
                name=name, parent=self.body_name[self.kept_body[int(m.body_parentid[body])]],
                child=self.body_name[body], anchor_m=vec(d.xanchor[joint]),
                axis=vec(d.xaxis[joint]), range_rad=(low, high), initial_angle_rad=initial,
                stiffness_nm_per_rad=float(m.jnt_stiffness[joint]),
                damping_nms_per_rad=float(m.dof_damping[dof]),
            ))
            self.joint_name[joint] = name
            self._joint_ref[joint] = ref
        return joints

    def _joint_notes(self, joint: int, name: str, ref: float, dof: int) -> None:
        m = self.model
        armature = float(m.dof_armature[dof])
        if not same(armature, mjcf_writer.JOINT_ARMATURE_KG_M2) and armature != 0.0:
            self.report.changed.append(
                f"joint {name!r}: armature {armature:.6g} kg m^2 became the add-on's"
                f" {mjcf_writer.JOINT_ARMATURE_KG_M2:g}")
        if m.dof_frictionloss[dof] > 0:
            self.report.changed.append(
                f"joint {name!r}: friction loss {m.dof_frictionloss[dof]:.6g} N m not kept")
        if m.jnt_stiffness[joint] > 0 and not same(float(m.qpos_spring[m.jnt_qposadr[joint]]),
                                                     ref):
            self.report.changed.append(
                f"joint {name!r}: its spring pulls towards its reference angle, not its springref")

    def _sensor_order(self, sensor_name, element_names) -> list[int] | None:
        """The order of `element_names` by the add-on's sensors named
        sensor_name(element), when every element has one (an add-on file)."""
        ids = [mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SENSOR, sensor_name(n))
               if n else -1 for n in element_names]
        if not ids or min(ids) < 0:
            return None
        return sorted(range(len(ids)), key=ids.__getitem__)

    def _initial_qpos(self) -> np.ndarray:
        key = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_KEY, "initial")
        return self.model.key_qpos[key].copy() if key >= 0 else self.model.qpos0.copy()
