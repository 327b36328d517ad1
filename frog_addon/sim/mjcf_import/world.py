"""What lies outside the creature: the floor, gravity and the physics step
(as the add-on's `Environment`), the scene's lights and cameras, what the
add-on's world cannot hold (equality constraints, flexes, geoms fixed to the
world) and the head, eyes and light the controller reads (an add-on file's,
or made for a foreign model).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from ...model import mjcf_names as names
from ...model.geometry import quat_from_axis_angle, quat_multiply
from ...model.messages import listed
from ...model.spec import Body, Environment, Eye, LightSource, side_of_name
from .. import mjcf, physics_options
from .report import SceneCamera, SceneLight
from .state import ReaderState, mat_to_quat, same, vec

# The add-on's default control step (Environment): a foreign model's physics
# step is kept exactly, the control step made the whole number of them
# nearest to this.
CONTROL_STEP_S = Environment().control_step_s
# A foreign model's eyes look this far outwards (as the paper frog's).
EYE_OUTWARD_RAD = math.radians(30.0)


class World(ReaderState):
    def _world_extras(self) -> None:
        m, d = self.model, self.data
        for kind, count in (("equality constraint", m.neq), ("flex", m.nflex)):
            objtype = mujoco.mjtObj.mjOBJ_EQUALITY if kind.startswith("eq") \
                else mujoco.mjtObj.mjOBJ_FLEX
            for i in range(count):
                label = self._name(objtype, i, f"#{i}")
                if kind.startswith("eq"):
                    label += f" ({mujoco.mjtEq(m.eq_type[i]).name[len('mjEQ_'):].lower()})"
                self.report.unsupported.append(f"{kind} {label}: the add-on has none")
        self._floor = -1
        for geom in range(m.ngeom):
            if m.geom_bodyid[geom] != 0:
                continue
            name = self._name(mujoco.mjtObj.mjOBJ_GEOM, geom, f"#{geom}")
            if m.geom_type[geom] == mujoco.mjtGeom.mjGEOM_PLANE and self._floor < 0:
                self._floor = geom
                z = d.geom_xmat[geom].reshape(3, 3)[:, 2]
                if abs(d.geom_xpos[geom][2]) > 1e-9 or z[2] < 1 - 1e-9:
                    self.report.changed.append(
                        f"floor {name!r}: not level at z = 0; the add-on's floor is")
                continue
            self.report.unsupported.append(
                f"geom {name!r} fixed to the world: the add-on's world is its floor")
        if self._floor < 0:
            self.report.changed.append("no floor plane in the file: the add-on adds one at z = 0")
        light_names = set()
        for light in range(m.nlight):
            name = self._name(mujoco.mjtObj.mjOBJ_LIGHT, light, f"light{light}")
            light_names.add(name)
            self.report.lights.append(SceneLight(
                name, vec(d.light_xpos[light]), vec(d.light_xdir[light]),
                bool(m.light_type[light] == mujoco.mjtLightType.mjLIGHT_DIRECTIONAL)))
        for camera in range(m.ncam):
            self.report.cameras.append(SceneCamera(
                self._name(mujoco.mjtObj.mjOBJ_CAMERA, camera, f"camera{camera}"),
                vec(d.cam_xpos[camera]), vec(mat_to_quat(d.cam_xmat[camera])),
                float(m.cam_fovy[camera])))
        scene = [f"light {light.name!r}" for light in self.report.lights] + [
            f"camera {camera.name!r}" for camera in self.report.cameras]
        if scene and not self.addon:
            self.report.changed.append(
                f"{listed(scene)}: the scene's, not the model's (Blender's import adds them;"
                " a model JSON holds none)")
        if not self.addon:
            extras = [("sensor", m.nsensor), ("contact pair", m.npair),
                      ("contact exclusion", m.nexclude), ("keyframe", m.nkey)]
            for kind, count in extras:
                if count:
                    self.report.changed.append(
                        f"{count} {kind}(s) not kept: the add-on makes its own")
            self.report.changed.append(
                "contacts: each body touches the floor only (the add-on's rule)")
            used = {int(m.wrap_objid[i]) for i in range(m.nwrap)
                    if m.wrap_type[i] == mujoco.mjtWrap.mjWRAP_SITE}
            used |= {int(m.wrap_prm[i]) for i in range(m.nwrap)
                     if m.wrap_type[i] not in (mujoco.mjtWrap.mjWRAP_SITE,
                                               mujoco.mjtWrap.mjWRAP_JOINT)}
            free = [self._name(mujoco.mjtObj.mjOBJ_SITE, s, f"#{s}") for s in range(m.nsite)
                    if s not in used]
            if free:
                self.report.changed.append(
                    f"sites on no tendon not kept ({listed(free)}): the add-on's sites are"
                    " muscle points")

    def _environment(self) -> Environment:
        m = self.model
        gravity = np.asarray(m.opt.gravity, float)
        if abs(gravity[0]) > 1e-12 or abs(gravity[1]) > 1e-12 or gravity[2] > 0:
            self.report.changed.append(
                f"gravity {listed(vec(gravity))} m/s^2: the add-on's points down (-z)")
        timestep = float(m.opt.timestep)
        count = max(1, round(CONTROL_STEP_S / timestep))
        if same(count * timestep, CONTROL_STEP_S):
            control = CONTROL_STEP_S
        else:
            control = count * timestep
        mode = "muscle" if self._muscle_actuators else "skeleton"
        substeps = None if (count == physics_options.DEFAULT_SUBSTEPS[mode]
                            and control == CONTROL_STEP_S) else count
        physics = physics_options.PHYSICS[mode]
        integrator = mujoco.mjtIntegrator(m.opt.integrator).name[len("mjINT_"):]
        wanted = {"EULER": "Euler", "IMPLICITFAST": "implicitfast", "RK4": "RK4",
                  "IMPLICIT": "implicit"}.get(integrator, integrator)
        if wanted != physics.integrator:
            self.report.changed.append(
                f"integrator {wanted}: the add-on's {mode} mode integrates with"
                f" {physics.integrator}")
        friction = float(m.geom_friction[self._floor][0]) if self._floor >= 0 \
            else Environment().friction
        key = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "initial")
        place = True
        if self.addon and key >= 0:
            adr = m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, names.ROOT_JOINT)]
            place = not same(float(m.key_qpos[key][adr + 2]), float(m.qpos0[adr + 2]))
            if not place:
                # an unmoved key: placing was off, or the frog stood on the
                # floor already (then either gives the same file; on is the default)
                data = mujoco.MjData(m)
                data.qpos[:] = m.key_qpos[key]
                mujoco.mj_forward(m, data)
                place = abs(mjcf.lowest_point_z(m, data)) < 1e-12
        return Environment(
            gravity_m_s2=float(max(0.0, -gravity[2])), friction=friction, control_step_s=control,
            substeps=substeps, place_on_ground=place,
        )

    def _head_eyes_light(self, bodies: list[Body], root: int):
        m, d = self.model, self.data
        by_name = {b.name: b for b in bodies}
        if self.addon:
            head = self.body_name[self.kept_body[int(m.site_bodyid[self._site(names.HEAD_SITE)])]]
            light = LightSource(vec(d.site_xpos[self._site(names.LIGHT_SITE)]))
            eyes = []
            for eye in self._eye_names():
                site = self._site(names.eye_site(eye))
                body = int(m.site_bodyid[site])
                side = side_of_name(eye)
                if side == "centre":
                    side = "left" if d.site_xpos[site][1] > d.xpos[body][1] else "right"
                eyes.append(Eye(eye, side, self.body_name[self.kept_body[body]],
                                vec(d.site_xpos[site]),
                                vec(quat_multiply(d.xquat[body], m.site_quat[site]))))
            return head, eyes, light
        head = next((n for n in by_name if n.lower() == "head"), self.body_name[root])
        body = by_name[head]
        centre = np.asarray(body.position_m)
        reach = max(body.semi_axes_m)
        eyes = []
        for name, side, sign in (("eye.L", "left", 1.0), ("eye.R", "right", -1.0)):
            quat = quat_from_axis_angle((0.0, 0.0, 1.0), sign * EYE_OUTWARD_RAD)
            eyes.append(Eye(name, side, head, vec(centre + np.array([0, sign * 0.25 * reach, 0])),
                            vec(quat)))
        distance = Environment().light_distance_m
        light = LightSource(vec(centre + np.array([distance, 0.0, 0.0])))
        self.report.changed.append(
            f"eyes eye.L and eye.R added on body {head!r} and the light {distance:g} m ahead"
            " of it (the file has none; the controller reads them)")
        return head, eyes, light
