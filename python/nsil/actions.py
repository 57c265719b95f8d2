"""Action layouts: what each number of an environment's action does.

Every environment names its layout (:attr:`nsil.envs.base.Env.actions`); the skills code
(segmentation, the views' axes, the orientation hold, the executor) and the skills'
``skills.json`` read the dimensions from it, never from numbers of their own, so an
environment with another action space (a forklift's drive, steer and fork) needs no change
there. Segmentation reads only the actions' values; the layout tells the views which
dimensions move the tool along the world's axes and which turn it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["FORKLIFT", "PANDA", "ActionLayout"]


@dataclass(frozen=True)
class ActionLayout:
    """The dimensions of one action. ``translation``: those that move the tool along the
    world's x, y and z axes (in that order; fewer, or none, if the tool moves otherwise);
    ``rotation``: those that turn it (an axis-angle delta); ``gripper``: the one that opens
    (-1) and closes (1) a gripper, if there is one. Other dimensions are named only."""

    names: tuple[str, ...]
    translation: tuple[int, ...] = ()
    rotation: tuple[int, ...] = ()
    gripper: int | None = None

    def __post_init__(self) -> None:
        used = [*self.translation, *self.rotation]
        if self.gripper is not None:
            used.append(self.gripper)
        if len(set(used)) != len(used) or any(not 0 <= d < self.dim for d in used):
            raise ValueError(f"an action layout names each of its {self.dim} dimensions once")
        if len(self.translation) > 3:
            raise ValueError("at most three dimensions move the tool along the world's axes")

    @property
    def dim(self) -> int:
        """Numbers per action."""
        return len(self.names)

    def still(self, grip: float | None = None) -> NDArray[Any]:
        """An action that moves nothing, the gripper (if any) at ``grip`` (-1 open, 1 closed;
        None: 0)."""
        a = np.zeros(self.dim)
        if grip is not None and self.gripper is not None:
            a[self.gripper] = grip
        return a

    def axis(self, d: int) -> int | None:
        """The world axis (0: x, 1: y, 2: z) dimension ``d`` moves the tool along, if any."""
        return self.translation.index(d) if d in self.translation else None

    def to_json(self) -> dict[str, Any]:
        return {
            "names": list(self.names),
            "translation": list(self.translation),
            "rotation": list(self.rotation),
            "gripper": self.gripper,
        }

    @staticmethod
    def from_json(value: Any) -> ActionLayout:
        """The layout :meth:`to_json` wrote; ``ValueError`` saying what is wrong otherwise."""
        if not isinstance(value, dict) or not isinstance(value.get("names"), list):
            raise ValueError("an action layout is an object with a list of names")
        names = value["names"]
        if not names or not all(isinstance(n, str) for n in names):
            raise ValueError("an action layout's names are strings, at least one")

        def dims(key: str) -> tuple[int, ...]:
            v = value.get(key, [])
            if not isinstance(v, list) or not all(type(d) is int for d in v):
                raise ValueError(f"an action layout's {key} is a list of dimensions")
            return tuple(v)

        gripper = value.get("gripper")
        if gripper is not None and type(gripper) is not int:
            raise ValueError("an action layout's gripper is a dimension or null")
        return ActionLayout(tuple(names), dims("translation"), dims("rotation"), gripper)


PANDA = ActionLayout(
    names=("dx", "dy", "dz", "droll", "dpitch", "dyaw", "gripper"),
    translation=(0, 1, 2),
    rotation=(3, 4, 5),
    gripper=6,
)
"""The Panda's BASIC controller, seven numbers per control step: OSC_POSE deltas of the
hand's position (x, y, z) and orientation (axis-angle), then the gripper. The layout of
every robosuite environment here and of the scripted arm demonstrators."""


FORKLIFT = ActionLayout(names=("drive", "steer", "lift"))
"""The forklift's three numbers per control step (:mod:`nsil.envs.forklift`): the drive's
speed (forwards, forks first, positive), the rear wheels' steering angle and the forks'
lift speed, each a fraction of its maximum. None moves the tool along a world axis: the
forks go where the heading takes them."""
