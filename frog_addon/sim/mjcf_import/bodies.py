"""The creature's body tree from the compiled model: its root (the heaviest
moving subtree of the world), the bodies kept (a massless body without a
hinge merged into its parent) and each as a `Body`: an ellipsoid that
carries its body's mass as it is, anything else as its equivalent-inertia
ellipsoid (the same mass, centre of mass and inertia).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from ...model.geometry import quat_multiply
from ...model.messages import listed
from ...model.plausibility import RANGES
from ...model.spec import Body
from .report import MJCFImportError
from .state import ReaderState, mat_to_quat, same, vec


class BodyTree(ReaderState):
    def _subtree_mass(self, body: int) -> float:
        return float(self.model.body_subtreemass[body])

    def _root_body(self) -> int:
        m = self.model
        world_children = [b for b in range(1, m.nbody) if m.body_parentid[b] == 0]
        moving = [b for b in world_children if self._moves(b)]
        static = [b for b in world_children if b not in moving]
        for body in static:
            self.report.unsupported.append(
                f"body {self._name(mujoco.mjtObj.mjOBJ_BODY, body, f'#{body}')!r}"
                " (fixed to the world, with what hangs from it): the add-on's world is its floor")
        if not moving:
            raise MJCFImportError(["it has no body that moves; the add-on needs a creature"],
                                  self.report.source)
        moving.sort(key=self._subtree_mass, reverse=True)
        for body in moving[1:]:
            self.report.unsupported.append(
                f"body {self._name(mujoco.mjtObj.mjOBJ_BODY, body, f'#{body}')!r} and what"
                " hangs from it (a second creature: the add-on holds one)")
        return moving[0]

    def _moves(self, body: int) -> bool:
        """Whether anything in the subtree of `body` (a child of the world) moves."""
        m = self.model
        return m.body_mocapid[body] < 0 and any(
            m.body_dofnum[b] > 0 and self._in_subtree(b, body) for b in range(1, m.nbody))

    def _in_subtree(self, body: int, top: int) -> bool:
        while body != 0:
            if body == top:
                return True
            body = int(self.model.body_parentid[body])
        return False

    def _read_tree(self, root: int) -> None:
        m = self.model
        used_names = self.used_names
        root_joints = list(range(m.body_jntadr[root], m.body_jntadr[root] + m.body_jntnum[root]))
        if not (len(root_joints) == 1 and m.jnt_type[root_joints[0]] == mujoco.mjtJoint.mjJNT_FREE):
            what = listed(self._joint_label(j) for j in root_joints) or "none (fixed to the world)"
            self.report.changed.append(
                f"root body {self._name(mujoco.mjtObj.mjOBJ_BODY, root, '#')!r}: its joints"
                f" {what} became the add-on's free root joint (it moves in all 6 directions)")
        for body in range(root, m.nbody):
            if not self._in_subtree(body, root):
                continue
            name = self._name(mujoco.mjtObj.mjOBJ_BODY, body, f"body{body}")
            if body == root:
                self._keep(body, name, used_names)
                continue
            joints = list(range(m.body_jntadr[body], m.body_jntadr[body] + m.body_jntnum[body]))
            hinges = [j for j in joints if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE]
            for joint in joints:
                if hinges and joint == hinges[0]:
                    continue
                reason = ("a second joint on the body: the add-on has one hinge per body"
                          if m.jnt_type[joint] == mujoco.mjtJoint.mjJNT_HINGE
                          else "the add-on's joints below the root are hinges")
                self.report.unsupported.append(
                    f"joint {self._joint_label(joint)} on body {name!r}: {reason}")
            if not hinges and m.body_mass[body] < RANGES["mass_kg"][0]:
                parent = self.kept_body[int(m.body_parentid[body])]
                self.kept_body[body] = parent
                self.report.changed.append(
                    f"body {name!r} (massless, no hinge): merged into {self.body_name[parent]!r}")
                continue
            self._keep(body, name, used_names)
            if hinges:
                self.joint_of_body[body] = hinges[0]

    def _keep(self, body: int, name: str, used: set[str]) -> None:
        self.kept_body[body] = body
        self.body_name[body] = self._unique(name, "body", "body")

    def _bodies(self) -> list[Body]:
        return [self._body(b) for b in self.body_name]

    def _geoms_of(self, body: int) -> list[int]:
        m = self.model
        return [g for g in range(m.ngeom) if self.kept_body.get(int(m.geom_bodyid[g])) == body]

    def _body(self, body: int) -> Body:
        m, d = self.model, self.data
        name = self.body_name[body]
        parent = int(m.body_parentid[body])
        welded = None if body == self._root or body in self.joint_of_body \
            else self.body_name[self.kept_body[parent]]
        merged = [b for b, k in self.kept_body.items() if k == body and b != body]
        geoms = self._geoms_of(body)
        mass = float(m.body_mass[body]) + sum(float(m.body_mass[b]) for b in merged)
        ellipsoid = len(geoms) == 1 and m.geom_type[geoms[0]] == mujoco.mjtGeom.mjGEOM_ELLIPSOID
        if ellipsoid and not merged and self._ellipsoid_carries_body(geoms[0], body):
            geom = geoms[0]
            density, given_mass = self._geom_density(geom)
            return Body(
                name=name, semi_axes_m=vec(m.geom_size[geom]), position_m=vec(d.geom_xpos[geom]),
                quaternion=vec(self._geom_world_quat(geom, body)),
                mass_kg=given_mass, density_kg_m3=density, welded_to=welded,
            )
        semi_axes, centre, quat = self._equivalent_ellipsoid(body, merged, mass)
        shapes = [mujoco.mjtGeom(m.geom_type[g]).name[len("mjGEOM_"):].lower() for g in geoms]
        self.report.changed.append(
            f"body {name!r}: {listed(shapes) or 'no geom'} became its equivalent-inertia ellipsoid"
            " (same mass, centre of mass and inertia)")
        return Body(name=name, semi_axes_m=semi_axes, position_m=centre, quaternion=quat,
                    mass_kg=max(mass, RANGES["mass_kg"][0]), welded_to=welded)

    @property
    def _root(self) -> int:
        return next(iter(self.body_name))

    def _geom_world_quat(self, geom: int, body: int) -> np.ndarray:
        # the body's world frame times the geom's local one: the same sign as
        # the file's, so that a re-export writes the same quaternions
        return quat_multiply(self.data.xquat[body], self.model.geom_quat[geom])

    def _ellipsoid_carries_body(self, geom: int, body: int) -> bool:
        m, d = self.model, self.data
        a, b, c = m.geom_size[geom]
        mass = float(m.body_mass[body])
        expected = sorted(mass / 5.0 * np.array([b * b + c * c, a * a + c * c, a * a + b * b]))
        return all(same(x, y) for x, y in zip(expected, sorted(m.body_inertia[body]),
                                               strict=True)) and np.allclose(
            d.geom_xpos[geom], d.xipos[body], rtol=0, atol=1e-9)

    def _geom_density(self, geom: int) -> tuple[float, float | None]:
        """(density, mass or None) as the file gives them: the add-on writes
        one or the other."""
        name = mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_GEOM, geom)
        spec_geom = self.mj_spec.geom(name) if name else None
        mass = float(self.model.body_mass[self.model.geom_bodyid[geom]])
        if spec_geom is not None and math.isnan(spec_geom.mass):
            a, b, c = self.model.geom_size[geom]
            density = float(spec_geom.density)
            if same(density * 4.0 / 3.0 * math.pi * a * b * c, mass):
                return density, None
        return Body.density_kg_m3, mass  # (unused where the mass is given)

    def _equivalent_ellipsoid(self, body: int, merged: list[int], mass: float):
        """The uniform ellipsoid of the body's (and its merged bodies') mass,
        centre of mass and inertia."""
        m, d = self.model, self.data
        parts = [body, *merged]
        if mass <= 0:
            centre = d.xpos[body].copy()
            return (RANGES["semi_axis_m"][0],) * 3, vec(centre), vec(d.xquat[body])
        centre = sum(m.body_mass[p] * d.xipos[p] for p in parts) / mass
        inertia = np.zeros((3, 3))
        for p in parts:
            rotation = d.ximat[p].reshape(3, 3)
            offset = d.xipos[p] - centre
            inertia += rotation @ np.diag(m.body_inertia[p]) @ rotation.T
            inertia += m.body_mass[p] * (offset @ offset * np.eye(3) - np.outer(offset, offset))
        moments, axes = np.linalg.eigh(inertia)
        if np.linalg.det(axes) < 0:
            axes[:, 2] *= -1
        total = moments.sum()
        low = RANGES["semi_axis_m"][0]
        semi = tuple(
            max(low, math.sqrt(max(0.0, 5.0 / (2.0 * mass) * (total - 2.0 * i)))) for i in moments
        )
        return semi, vec(centre), vec(mat_to_quat(axes))
