"""The whole of an MJCF import's reading: a compiled MuJoCo model into a
`FrogSpec`, each job done by its mixin in order (the body tree, joints,
muscles, actuators, the world, a skeleton-mode file's muscle strengths), the
report filled in on the way.
"""

from __future__ import annotations

from ...model.spec import FrogSpec, mirror_name, side_of_name
from .actuators import Actuators
from .bodies import BodyTree
from .joints import Joints
from .muscles import Muscles
from .servos import ServoStrengths
from .world import World


class Reader(BodyTree, Joints, Muscles, Actuators, World, ServoStrengths):
    """Reads the model given to `ReaderState` once: `read()`."""

    def read(self) -> FrogSpec:
        root = self._root_body()
        self._read_tree(root)
        bodies = self._bodies()
        self._initial_pose = self._initial_qpos()
        joints = self._joints()
        muscles = self._muscles(bodies, joints)
        self._actuators(joints, muscles)
        self._world_extras()
        head, eyes, light = self._head_eyes_light(bodies, root)
        environment = self._environment()
        mode = "muscle" if self._muscle_actuators else "skeleton"
        spec = FrogSpec(
            name=self.model.names[: self.model.names.index(b"\0")].decode() or self.stem,
            bodies=bodies, joints=joints, muscles=muscles, light=light, eyes=eyes,
            head_body=head, control_mode=mode, environment=environment,
            servo_limit="muscle-envelope" if self._limiters else "constant",
        )
        sided = [item.name for item in joints + muscles if side_of_name(item.name) != "centre"]
        names_all = {item.name for item in joints + muscles}
        spec.symmetric = bool(sided) and all(mirror_name(n) in names_all for n in sided)
        if self.addon and mode == "muscle":
            self.report.changed.append(
                "the file is a muscle-mode export: it holds no servos; skeleton mode's are"
                " the default ones (servo limit 'constant', caps from the muscles)")
            return spec
        if self._servo_joints and self.addon:
            spec = self._with_servo_strengths(spec)
        return spec
