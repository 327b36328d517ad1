"""Spatial tendons through sites as `VirtualMuscle`s, their wrapping
cylinders on a hinge's axis as `WrapCylinder`s; a skeleton-mode add-on
file's muscles from their named sites (it holds no tendons). K and B are
the presets' rule; U is DEFAULT_MAX_FORCE_N until the file's actuator
gives it (actuators.py), and the report names every muscle left at it.
"""

from __future__ import annotations

import dataclasses
import graphlib

import mujoco
import numpy as np

from ...model import mjcf_names as names
from ...model.messages import listed
from ...model.presets import muscle_coefficients
from ...model.spec import (
    AttachmentPoint,
    Body,
    HingeJoint,
    VirtualMuscle,
    WrapCylinder,
    side_of_name,
)
from .state import ReaderState, vec

# A foreign muscle without a strength in the file gets this U (N).
DEFAULT_MAX_FORCE_N = 1.0


class Muscles(ReaderState):
    def _muscles(self, bodies: list[Body], joints: list[HingeJoint]) -> list[VirtualMuscle]:
        m, d = self.model, self.data
        self.muscle_of_tendon: dict[int, str] = {}
        muscles = []
        hinge_by_pair = {frozenset((j.parent, j.child)): j for j in joints}
        if self.addon and m.ntendon == 0:
            return self._site_muscles(joints)
        for tendon in range(m.ntendon):
            name = self._unique(self._name(mujoco.mjtObj.mjOBJ_TENDON, tendon, f"tendon{tendon}"),
                                "tendon", "muscle")
            start, count = m.tendon_adr[tendon], m.tendon_num[tendon]
            types = [m.wrap_type[i] for i in range(start, start + count)]
            if any(t == mujoco.mjtWrap.mjWRAP_JOINT for t in types):
                self.report.unsupported.append(
                    f"fixed tendon {name!r}: the add-on's tendons are muscles' paths")
                continue
            if any(t == mujoco.mjtWrap.mjWRAP_PULLEY for t in types):
                self.report.unsupported.append(f"tendon {name!r}: pulleys (branching paths)")
                continue
            path, wraps = [], []
            for i in range(start, start + count):
                objid = int(m.wrap_objid[i])
                if m.wrap_type[i] == mujoco.mjtWrap.mjWRAP_SITE:
                    body = self.kept_body.get(int(m.site_bodyid[objid]))
                    if body is None:
                        break
                    path.append(AttachmentPoint(self.body_name[body], vec(d.site_xpos[objid])))
                else:
                    wrap = self._wrap(name, objid, int(m.wrap_prm[i]), path, hinge_by_pair)
                    if wrap is not None:
                        wraps.append(wrap)
            else:
                muscles.append(self._muscle(name, tendon, path, wraps))
                self.muscle_of_tendon[tendon] = name
                continue
            self.report.unsupported.append(
                f"tendon {name!r}: it reaches a body outside the creature")
        return muscles

    def _site_muscles(self, joints: list[HingeJoint]) -> list[VirtualMuscle]:
        """A skeleton-mode add-on file's muscles: no tendons, but each muscle's
        points are sites named muscle/index and its wraps geoms muscle/wrapN
        with their side sites. Muscles in an order that keeps every body's
        sites in the file's order (the writer's: muscle by muscle)."""
        m, d = self.model, self.data
        eyes = set(self._eye_names())
        points: dict[str, dict[int, AttachmentPoint]] = {}
        sequences: dict[int, list[str]] = {}
        for site in range(m.nsite):
            site_name = self._name(mujoco.mjtObj.mjOBJ_SITE, site, "")
            muscle, _, index = site_name.rpartition("/")
            if not (muscle and index.isdigit()) or site_name in {names.eye_site(e) for e in eyes}:
                continue
            body = self.kept_body[int(m.site_bodyid[site])]
            points.setdefault(muscle, {})[int(index)] = AttachmentPoint(
                self.body_name[body], vec(d.site_xpos[site]))
            sequence = sequences.setdefault(body, [])
            if muscle not in sequence:
                sequence.append(muscle)
        sorter = graphlib.TopologicalSorter({name: set() for name in points})
        for sequence in sequences.values():
            for before, after in zip(sequence, sequence[1:], strict=False):
                sorter.add(after, before)
        first = {name: i for i, name in enumerate(points)}
        ready, order = [], []
        sorter.prepare()
        while sorter.is_active():
            ready = sorted(sorter.get_ready(), key=first.__getitem__)
            order += ready
            sorter.done(*ready)
        muscles = []
        for name in order:
            path = [points[name][i] for i in sorted(points[name])]
            wraps = []
            for index in range(len(joints) + 1):
                geom = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, names.wrap_geom(name, index))
                if geom < 0:
                    break
                side = self._site(names.wrap_side_site(name, index))
                owner = self.body_name[self.kept_body[int(m.geom_bodyid[geom])]]
                joint = next(j for j in joints if j.parent == owner and np.allclose(
                    j.anchor_m, d.geom_xpos[geom], rtol=0, atol=1e-9))
                wraps.append(WrapCylinder(joint.name, float(m.geom_size[geom][0]),
                                          vec(d.site_xpos[side])))
            self.muscle_of_tendon[-1 - len(muscles)] = name
            muscles.append(self._muscle_from(name, path, wraps, 0.0, 0.0))
        return muscles

    def _wrap(self, tendon, geom, side_site, path, hinge_by_pair) -> WrapCylinder | None:
        """A wrapping geom as a WrapCylinder: a cylinder on the axis of the
        hinge that the path's last point and the next one span."""
        m, d = self.model, self.data
        geom_name = self._name(mujoco.mjtObj.mjOBJ_GEOM, geom, f"#{geom}")
        kind = mujoco.mjtGeom(m.geom_type[geom]).name[len("mjGEOM_"):].lower()
        nxt = self._next_site_body(tendon, geom)
        joint = hinge_by_pair.get(frozenset((path[-1].body, nxt))) if path and nxt else None
        if kind == "cylinder" and joint is not None and side_site >= 0:
            axis = d.geom_xmat[geom].reshape(3, 3)[:, 2]
            offset = d.geom_xpos[geom] - np.asarray(joint.anchor_m)
            along = np.cross(offset, np.asarray(joint.axis) / np.linalg.norm(joint.axis))
            owner = self.kept_body.get(int(m.geom_bodyid[geom]))
            if abs(abs(float(axis @ joint.axis) / np.linalg.norm(joint.axis)) - 1) < 1e-9 \
                    and np.linalg.norm(along) < 1e-9 and owner is not None \
                    and self.body_name[owner] == joint.parent:
                return WrapCylinder(joint.name, float(m.geom_size[geom][0]),
                                    vec(d.site_xpos[side_site]))
        self.report.unsupported.append(
            f"wrapping {kind} {geom_name!r} of tendon {tendon!r}: the add-on wraps only around"
            " a cylinder on a hinge's axis (the tendon is imported without it)")
        return None

    def _next_site_body(self, tendon_name, geom) -> str | None:
        m = self.model
        tendon = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_TENDON, tendon_name)
        if tendon < 0:
            return None
        start, count = m.tendon_adr[tendon], m.tendon_num[tendon]
        seen = False
        for i in range(start, start + count):
            if seen and m.wrap_type[i] == mujoco.mjtWrap.mjWRAP_SITE:
                body = self.kept_body.get(int(m.site_bodyid[m.wrap_objid[i]]))
                return self.body_name.get(body) if body is not None else None
            if m.wrap_type[i] != mujoco.mjtWrap.mjWRAP_SITE and m.wrap_objid[i] == geom:
                seen = True
        return None

    def _muscle(self, name, tendon, path, wraps) -> VirtualMuscle:
        m = self.model
        spring = m.tendon_lengthspring[tendon]
        stiffness = float(m.tendon_stiffness[tendon])
        muscle = self._muscle_from(name, path, wraps, stiffness, float(m.tendon_damping[tendon]))
        natural = None
        if stiffness > 0 and spring[0] == 0.0:
            natural = float(spring[1])  # the add-on's dead band 0..L
        elif stiffness > 0:
            self.report.changed.append(
                f"tendon {name!r}: its spring's rest length {listed(vec(spring))} m became"
                " the add-on's: it resists stretch beyond the muscle's natural length only")
        return dataclasses.replace(muscle, natural_length_m=natural)

    def _muscle_from(self, name, path, wraps, stiffness, damping) -> VirtualMuscle:
        elastic_k, viscous_b = muscle_coefficients(path)
        return VirtualMuscle(
            name=name, side=side_of_name(name), path=path, elastic_k_per_m=elastic_k,
            viscous_b_s_per_m=viscous_b, max_force_n=DEFAULT_MAX_FORCE_N,
            tendon_stiffness_n_per_m=stiffness, tendon_damping_ns_per_m=damping, wraps=wraps,
        )
