"""A robosuite table-top scene built from a list of boxes, some movable, some fixed.

robosuite's own tasks each hard-code their objects; nsil's environments (stacking, Towers
of Hanoi, the kitchen's pot and bread) differ only in which boxes stand where, so one
``ManipulationEnv`` subclass builds any of them from :class:`Box` specs. Fixed boxes (pegs,
the stove, the serving area) are bodies without joints; their places can still change per
episode by writing ``model.body_pos``, which is how Hanoi's pegs are displaced without
rebuilding the simulation.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from nsil.envs.arms import DEFAULT as DEFAULT_ARM
from nsil.envs.robosuite_setup import prepare
from nsil.rotations import UPRIGHT, about_z, from_matrix, from_mujoco, to_mujoco

prepare()  # before robosuite and mujoco are imported: the rendering backend is chosen then

from robosuite.environments.manipulation.manipulation_env import ManipulationEnv  # noqa: E402
from robosuite.models.arenas import TableArena  # noqa: E402
from robosuite.models.objects import BoxObject  # noqa: E402
from robosuite.models.tasks import ManipulationTask  # noqa: E402
from robosuite.utils.mjcf_utils import array_to_string  # noqa: E402

TABLE_OFFSET = np.array([0.0, 0.0, 0.8])
"""The table top's centre in the world frame (robosuite's default table)."""
TABLE_SIZE = (0.8, 1.0, 0.05)


SNAPSHOT_CAMERA = "nsil_front"
"""A camera in front of the table, closer than robosuite's ``frontview``, that sees every
place and the stacks on them from the side."""
_CAMERA_POS = np.array([1.0, 0.0, 1.3])
_CAMERA_TARGET = np.array([0.0, 0.0, 0.84])


def _camera_quat() -> NDArray[Any]:
    """MuJoCo cameras look along their -z axis with y up: the (w, x, y, z) quaternion of
    the camera at ``_CAMERA_POS`` looking at ``_CAMERA_TARGET``."""
    z = _CAMERA_POS - _CAMERA_TARGET
    z /= np.linalg.norm(z)
    x = np.cross([0.0, 0.0, 1.0], z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    m = np.stack([x, y, z], axis=1)
    return to_mujoco(from_matrix(m))


@dataclass(frozen=True)
class Box:
    """One box of the scene: ``half`` are its half extents (m), ``fixed`` boxes have no
    joint, ``pos`` is a fixed box's nominal centre (world frame)."""

    name: str
    half: tuple[float, float, float]
    rgba: tuple[float, float, float, float]
    fixed: bool = False
    pos: tuple[float, float, float] = (0.0, 0.0, 0.0)
    density: float = 300.0
    friction: tuple[float, float, float] = (1.5, 0.01, 0.001)
    button: bool = False
    """A fixed box on a vertical spring-loaded slide (a push button)."""
    parts: tuple[Part, ...] = ()
    """For a composite body (a nut, a pot): its boxes, relative to the body's origin;
    ``half`` is then the extent that matters for standing on things (the ring without the
    handle)."""

    @property
    def free(self) -> bool:
        """Moves freely (a free joint): neither fixed nor a button."""
        return not (self.fixed or self.button)

    def joints(self) -> Any:
        """The body's joints in robosuite's terms."""
        if self.button:
            return [BUTTON_JOINT]
        return "default" if self.free else None


@dataclass(frozen=True)
class Part:
    """One box of a composite body: centre offset and half extents (m)."""

    offset: tuple[float, float, float]
    half: tuple[float, float, float]
    rgba: tuple[float, float, float, float] | None = None


@dataclass
class SceneSpec:
    """What a scene holds: its boxes (the robot and the table are always there)."""

    boxes: list[Box]


BUTTON_JOINT = {
    "name": "press",
    "type": "slide",
    "axis": "0 0 1",
    "limited": "true",
    "range": "-0.012 0.0",
    "stiffness": "80",
    "springref": "0",
    "damping": "3",
}
"""A push button travels 12 mm down against a spring."""


def _composite(box: Box) -> Any:
    from robosuite.models.objects import CompositeObject

    extent = np.max([np.abs(p.offset) + np.array(p.half) for p in box.parts], axis=0)
    return CompositeObject(
        name=box.name,
        total_size=list(extent),
        geom_types=["box"] * len(box.parts),
        geom_sizes=[list(p.half) for p in box.parts],
        geom_locations=[list(p.offset) for p in box.parts],
        geom_names=[f"part{i}" for i in range(len(box.parts))],
        geom_rgbas=[list(p.rgba or box.rgba) for p in box.parts],
        geom_frictions=[list(box.friction)] * len(box.parts),
        density=box.density,
        locations_relative_to_center=True,
        joints=box.joints(),
    )


class BoxScene(ManipulationEnv):  # type: ignore[misc]
    """An arm (the Panda unless ``robot`` says another of :data:`nsil.envs.arms.ARMS`) at a
    table with the given boxes. Object placement is left to the caller (:meth:`place`), so
    a reset can put the scene into any configuration."""

    def __init__(self, spec: SceneSpec, robot: str = DEFAULT_ARM, **kwargs: Any) -> None:
        self.spec = spec
        self.objects: dict[str, BoxObject] = {}
        self.box = {b.name: b for b in spec.boxes}
        self._pads: tuple[list[int], list[int]] | None = None
        super().__init__(robots=robot, **kwargs)

    def _load_model(self) -> None:
        super()._load_model()
        robot = self.robots[0].robot_model
        robot.set_base_xpos(robot.base_xpos_offset["table"](TABLE_SIZE[0]))
        arena = TableArena(table_full_size=TABLE_SIZE, table_offset=TABLE_OFFSET)
        arena.set_origin([0, 0, 0])
        arena.set_camera(SNAPSHOT_CAMERA, pos=list(_CAMERA_POS), quat=list(_camera_quat()))
        self.objects = {}
        for box in self.spec.boxes:
            obj = (
                _composite(box)
                if box.parts
                else BoxObject(
                    name=box.name,
                    size=list(box.half),
                    rgba=list(box.rgba),
                    density=box.density,
                    friction=list(box.friction),
                    joints=box.joints(),
                )
            )
            if not box.free:
                obj.get_obj().set("pos", array_to_string(np.array(box.pos)))
            self.objects[box.name] = obj
        self.model = ManipulationTask(
            mujoco_arena=arena,
            mujoco_robots=[robot],
            mujoco_objects=list(self.objects.values()),
        )

    def _setup_references(self) -> None:
        super()._setup_references()
        self.body_ids = {
            name: self.sim.model.body_name2id(obj.root_body) for name, obj in self.objects.items()
        }

    def _reset_internal(self) -> None:
        super()._reset_internal()
        self._pads = None

    def finger_pads(self) -> tuple[NDArray[Any], NDArray[Any]]:
        """The world positions of the centres of the gripper's two finger pads (the mean
        of a side's pads on a hand with several)."""
        if self._pads is None:
            pads = self.robots[0].gripper["right"].important_geoms
            ids = self.sim.model.geom_name2id
            self._pads = (
                [ids(n) for n in pads["left_fingerpad"]],
                [ids(n) for n in pads["right_fingerpad"]],
            )
        xpos = self.sim.data.geom_xpos
        left, right = (np.mean([xpos[i] for i in side], axis=0) for side in self._pads)
        return left, right

    def reward(self, action: Any = None) -> float:
        return 0.0

    def _check_success(self) -> bool:
        return False

    # --- placing objects -------------------------------------------------------------------
    def place(self, name: str, pos: NDArray[Any], yaw: float = 0.0) -> None:
        """Moves a box: a movable one through its free joint, a fixed one through the model."""
        obj = self.objects[name]
        if self.box[name].free:
            quat = to_mujoco(about_z(yaw))
            self.sim.data.set_joint_qpos(obj.joints[0], np.concatenate([pos, quat]))
            self.sim.data.set_joint_qvel(obj.joints[0], np.zeros(6))
        else:
            self.sim.model.body_pos[self.body_ids[name]] = pos

    def joint_position(self, name: str) -> float:
        """The position of a box's own joint (a button: how far it is pressed, <= 0)."""
        return float(self.sim.data.get_joint_qpos(self.objects[name].joints[0]))

    def set_rgba(self, name: str, rgba: tuple[float, float, float, float]) -> None:
        """Recolours a box's visible geoms (a burner that is lit, cooked bread)."""
        model = self.sim.model
        prefix = self.objects[name].naming_prefix
        for i in range(model.ngeom):
            g = model.geom_id2name(i) or ""
            if g.startswith(prefix) and g.endswith("_vis"):
                model.geom_rgba[i] = rgba

    def pose(self, name: str) -> tuple[NDArray[Any], NDArray[Any]]:
        """World position and quaternion (x, y, z, w) of a box (``"table"``: the centre of
        the table top)."""
        if name == "table":
            return TABLE_OFFSET.copy(), UPRIGHT.copy()
        bid = self.body_ids[name]
        return np.array(self.sim.data.body_xpos[bid]), from_mujoco(self.sim.data.body_xquat[bid])
