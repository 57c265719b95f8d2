"""What a perception system reports about a scene, the input of symbol grounding: for every
entity its kind, its box (half extents), its pose and its attributes (an environment's extra
observations named ``<entity>_<attribute>``, e.g. the kitchen's ``stove_on``).

Kinds come from the scene's description, not from names: a box that moves freely is
``"movable"``, one fixed to the table ``"fixed"``, a push button ``"button"``; the table
itself is ``"fixed"``, a flat box at the table top. No environment has code of its own here.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from nsil.envs.base import HALF

if TYPE_CHECKING:
    from nsil.envs.base import Env

KINDS = ("movable", "fixed", "button")
"""Every kind an entity can have."""


@dataclass(frozen=True)
class Scene:
    """One observed scene: per entity (in ``names`` order) its kind, half extents (m),
    position (m, world frame), quaternion (x, y, z, w) and attribute values."""

    names: tuple[str, ...]
    kinds: tuple[str, ...]
    half: NDArray[Any]
    pos: NDArray[Any]
    quat: NDArray[Any]
    attr_names: tuple[str, ...]
    attrs: NDArray[Any]
    """Per entity, one value per attribute name (0 where it has none); ``has`` says which."""
    has: NDArray[Any]

    def index(self, name: str) -> int:
        return self.names.index(name)


@dataclass(frozen=True)
class Layout:
    """The static part of a scene, fixed per environment: names, kinds and boxes."""

    names: tuple[str, ...]
    kinds: tuple[str, ...]
    half: NDArray[Any]

    def scene(self, obs: Mapping[str, NDArray[Any]]) -> Scene:
        """The scene an observation (an environment's observation dict) shows."""
        pos = np.array([np.asarray(obs[f"{n}_pos"], dtype=float) for n in self.names])
        quat = np.array([np.asarray(obs[f"{n}_quat"], dtype=float) for n in self.names])
        pairs = attributes(obs, self.names)
        attr_names = tuple(sorted({a for _, a in pairs}))
        attrs = np.zeros((len(self.names), len(attr_names)))
        has = np.zeros_like(attrs)
        for (entity, attr), value in pairs.items():
            i, j = self.names.index(entity), attr_names.index(attr)
            attrs[i, j], has[i, j] = value, 1.0
        return Scene(
            self.names, self.kinds, self.half, pos, quat, attr_names, attrs, has
        )


def attributes(
    obs: Mapping[str, NDArray[Any]], names: Sequence[str]
) -> dict[tuple[str, str], float]:
    """Observations beyond the poses that belong to an entity by name
    (``<entity>_<attribute>``, one number), longest entity name first."""
    out: dict[tuple[str, str], float] = {}
    by_length = sorted(names, key=len, reverse=True)
    for key, value in obs.items():
        if key.endswith(("_pos", "_quat", HALF)) or key.startswith(("eef_", "gripper_")):
            continue
        v = np.asarray(value, dtype=float).reshape(-1)
        owner = next((n for n in by_length if key.startswith(n + "_")), None)
        if owner is not None and v.size == 1:
            out[(owner, key[len(owner) + 1 :])] = float(v[0])
    return out


def layout_of(env: Env) -> Layout:
    """The layout of an environment's scene: its entities' kinds
    (:meth:`~nsil.envs.base.Env.entity_kinds`, from the scene's description) and boxes."""
    half = env.half_extents()
    kinds = env.entity_kinds()
    return Layout(
        tuple(env.entities),
        tuple(kinds[n] for n in env.entities),
        np.array([half[n] for n in env.entities]),
    )
