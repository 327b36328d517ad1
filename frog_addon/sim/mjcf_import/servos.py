"""A skeleton-mode add-on file's muscle strengths: such a file holds
servos, not muscles' U; each muscle's U (and U B for a muscle-envelope
servo) is solved from the muscles' moment arms so that every servo keeps
the file's torque lines, else each servo keeps its torque cap.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from ...model import mjcf_names as names
from ...model.spec import FrogSpec
from .. import mjcf
from .state import ReaderState


class ServoStrengths(ReaderState):
    def _with_servo_strengths(self, spec: FrogSpec) -> FrogSpec:
        """Solve each muscle's U (and U B) so that every servo's torque lines
        are the file's, from the muscles' moment arms in the initial pose."""
        targets = self._servo_lines(spec)
        if not spec.muscles:
            return self._explicit_servo_caps(spec, targets)
        probe = mjcf.build_probe(spec)
        data = mujoco.MjData(probe.model)
        data.qpos[:] = probe.initial_qpos
        mujoco.mj_forward(probe.model, data)
        arms = mjcf.tendon_jacobian(probe.model, data)
        rows_u, rows_ub, want_u, want_ub = [], [], [], []
        for joint in spec.joints:
            dof = probe.model.joint(joint.name).dofadr[0]
            (t_pos, c_pos), (t_neg, c_neg) = targets[joint.name]
            arm = np.array([arms[probe.model.tendon(mu.name).id, dof] for mu in spec.muscles])
            for sign, torque, slope in ((True, t_pos, c_pos), (False, t_neg, c_neg)):
                # an arm about a joint the muscle does not cross is rounding noise
                pulls = np.where(((arm < 0) == sign) & (np.abs(arm) > 1e-9), np.abs(arm), 0.0)
                if not pulls.any():
                    continue
                rows_u.append(pulls)
                want_u.append(torque)
                rows_ub.append(pulls * np.abs(arm))
                want_ub.append(slope)
        strengths = positive_solution(np.array(rows_u), np.array(want_u))
        envelope = spec.servo_limit == "muscle-envelope"
        slopes = positive_solution(np.array(rows_ub), np.array(want_ub)) if envelope \
            else strengths
        if strengths is None or slopes is None:
            self.report.changed.append(
                "the servos' strengths are not those of positive muscles: each servo keeps its"
                " torque cap, the muscles the strength of 1 N")
            return self._explicit_servo_caps(spec, targets)
        spec.muscles = [
            dataclasses.replace(mu, max_force_n=float(u),
                                viscous_b_s_per_m=float(ub / u) if envelope
                                else mu.viscous_b_s_per_m)
            for mu, u, ub in zip(spec.muscles, strengths, slopes, strict=True)
        ]
        self.report.changed.append(
            "the file is a skeleton-mode export: it holds servos, not muscle strengths; each"
            " muscle's U" + (" and B" if envelope else "") + " is solved to give the same servos"
            " (K is the presets' rule)")
        return spec

    def _servo_lines(self, spec: FrogSpec) -> dict[str, tuple[tuple[float, float], ...]]:
        """Per joint, ((T+, c+), (T-, c-)) as the file's servo (and limiters) say."""
        m = self.model
        lines = {}
        for joint in spec.joints:
            (act,) = self._servo_joints.get(joint.name, (-1,))
            if spec.servo_limit == "muscle-envelope":
                servo = m.actuator(joint.name)
                kp, kv = -servo.biasprm[1], -servo.biasprm[2]
                mid = servo.biasprm[0] / kp
                plus = m.actuator(joint.name + names.POSITIVE_LIMIT_SUFFIX).biasprm
                minus = m.actuator(joint.name + names.NEGATIVE_LIMIT_SUFFIX).biasprm
                lines[joint.name] = ((plus[0] + kp * mid, kv - plus[2]),
                                     (-(minus[0] + kp * mid), kv - minus[2]))
            else:
                low, high = m.actuator_forcerange[act]
                lines[joint.name] = ((float(high), 0.0), (float(-low), 0.0))
        return lines

    def _explicit_servo_caps(self, spec, targets) -> FrogSpec:
        spec.joints = [
            dataclasses.replace(j, servo_max_torque_nm=float(max(targets[j.name][0][0],
                                                                  targets[j.name][1][0])))
            for j in spec.joints
        ]
        return spec


def positive_solution(rows: np.ndarray, wanted: np.ndarray) -> np.ndarray | None:
    """x > 0 with rows @ x == wanted (to rounding), or None: each muscle's
    share of its joints' torques when each gives its equations alone (the
    mean of wanted / the row's sum), moved by the least change that meets all
    equations. A muscle in no equation keeps the mean share."""
    if rows.size == 0:
        return None
    alone = np.where(rows > 0, (wanted / rows.sum(axis=1))[:, None], np.nan)
    counted = (rows > 0).sum(axis=0)
    prior = np.where(counted > 0, np.nansum(alone, axis=0) / np.maximum(counted, 1),
                     np.nanmean(alone))
    solution = prior + np.linalg.pinv(rows) @ (wanted - rows @ prior)
    residual = np.abs(rows @ solution - wanted)
    if solution.min() <= 0 or residual.max() > 1e-12 * max(1.0, np.abs(wanted).max()):
        return None
    return solution
