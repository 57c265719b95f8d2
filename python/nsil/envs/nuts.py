"""Nut assembly: square nuts with a handle, dropped over tall pegs.

Nuts on one peg stack, so only the top nut of a peg can be taken off (what the physics
allows; the paper's learned domain has no such condition, see docs/architecture.md). The
state is each nut's support (the peg or the nut below it), as in Towers of Hanoi without
the size rule; a move is MOVE(nut, its support, the top of another peg's stack).
"""

from __future__ import annotations

from itertools import product
from typing import Any

import numpy as np
from numpy.typing import NDArray

from nsil.envs.base import Atom, Config, Skill
from nsil.envs.blocks import TABLE, BlocksEnv, tilted
from nsil.envs.options import check
from nsil.envs.scene import TABLE_OFFSET, Box, Part, SceneSpec

INNER = 0.026
"""Half the width of a nut's hole (m)."""
WALL = 0.008
HEIGHT = 0.016
"""Half a nut's height."""
HANDLE = (0.03, 0.007, 0.004)
"""Half extents of the handle, which sticks out along the nut's x axis, flush with the
ring's top: the handles of stacked nuts are then 24 mm apart, and the fingers holding the
top one do not pinch the one below."""
PEG_HALF = (0.012, 0.012, 0.06)


def nut_parts() -> tuple[Part, ...]:
    o = INNER + WALL / 2
    ring = (
        Part((o, 0.0, 0.0), (WALL / 2, INNER + WALL, HEIGHT)),
        Part((-o, 0.0, 0.0), (WALL / 2, INNER + WALL, HEIGHT)),
        Part((0.0, o, 0.0), (INNER, WALL / 2, HEIGHT)),
        Part((0.0, -o, 0.0), (INNER, WALL / 2, HEIGHT)),
    )
    handle = Part((INNER + WALL + HANDLE[0], 0.0, HEIGHT - HANDLE[2]), HANDLE)
    return (*ring, handle)


class NutAssemblyEnv(BlocksEnv):
    name = "nut-assembly"

    def __init__(self, nuts: int = 2, pegs: int = 2, seed: int | None = None, **kw: Any) -> None:
        v = check(self.name, {"nuts": nuts, "pegs": pegs, "seed": seed, **kw})
        nuts, pegs = v["nuts"], v["pegs"]
        self.movable = tuple(f"nut{i}" for i in range(1, nuts + 1))
        self.places = tuple(f"peg{i}" for i in range(1, pegs + 1))
        self.entities = self.movable + self.places
        ys = np.linspace(-0.15, 0.15, pegs) if pegs > 2 else np.array([-0.15, 0.15])
        self.peg_pos = {
            p: np.array([0.02, y, TABLE_OFFSET[2] + PEG_HALF[2]])
            for p, y in zip(self.places, ys, strict=True)
        }
        super().__init__(seed, **kw)

    def scene_spec(self) -> SceneSpec:
        colours = [(0.85, 0.65, 0.15), (0.55, 0.55, 0.6), (0.7, 0.3, 0.2)]
        boxes = [
            Box(
                n, (INNER + WALL, INNER + WALL, HEIGHT), (*c, 1.0), parts=nut_parts(), density=250.0
            )
            for n, c in zip(self.movable, colours, strict=False)
        ]
        boxes += [
            Box(p, PEG_HALF, (0.4, 0.3, 0.2, 1.0), fixed=True, pos=tuple(self.peg_pos[p]))
            for p in self.places
        ]
        for b in boxes:
            self.boxes[b.name] = b
        return SceneSpec(boxes)

    # --- geometry -------------------------------------------------------------------------
    def _yaw(self, name: str) -> float:
        x, y, z, w = self.scene.pose(name)[1]
        return float(np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))

    def grasp_offset(self, name: str) -> NDArray[Any]:
        """The handle's centre, turned with the nut."""
        if name not in self.movable:
            return np.zeros(3)
        r, a = INNER + WALL + 0.014, self._yaw(name)  # near the ring: less torque
        return np.array([r * np.cos(a), r * np.sin(a), HEIGHT - HANDLE[2] + 0.002])

    def _peg_of(self, name: str) -> str:
        if name in self.places:
            return name
        pos, _ = self.scene.pose(name)
        return min(self.places, key=lambda p: float(np.linalg.norm(pos[:2] - self.peg_pos[p][:2])))

    def detect(self) -> Config:
        atoms: list[Atom] = []
        for n in self.movable:
            pos, quat = self.scene.pose(n)
            if tilted(quat):
                atoms.append(("tilted", n))
                continue
            peg = self._peg_of(n)
            if np.linalg.norm(pos[:2] - self.peg_pos[peg][:2]) > INNER - PEG_HALF[0] + 0.004:
                atoms.append(("on", n, TABLE) if pos[2] < TABLE_OFFSET[2] + 0.03 else ("lifted", n))
                continue
            bottom = pos[2] - HEIGHT
            below = [
                m
                for m in self.movable
                if m != n
                and self._peg_of(m) == peg
                and abs(self.scene.pose(m)[0][2] + HEIGHT - bottom) < 0.006
            ]
            if below:
                atoms.append(("on", n, below[0]))
            elif bottom < TABLE_OFFSET[2] + 0.006:
                atoms.append(("on", n, peg))
            else:
                atoms.append(("lifted", n))
        return Config.of(atoms)

    def place_xy(self, place: str) -> NDArray[Any]:
        xy: NDArray[Any] = self.peg_pos[place][:2].copy()
        return xy

    def top(self, name: str) -> NDArray[Any]:
        """A peg's top is where a nut lands on it: the table around it."""
        if name in self.places:
            return np.array([*self.peg_pos[name][:2], TABLE_OFFSET[2]])
        # A nut's top, centred on its peg: the next nut must go over the peg.
        top = super().top(name)
        return np.array([*self.peg_pos[self._peg_of(name)][:2], top[2]])

    def highest(self, carried: str) -> float:
        return max(super().highest(carried), float(TABLE_OFFSET[2] + 2 * PEG_HALF[2]))

    def arrange(self, config: Config) -> None:
        below = {a[1]: a[2] for a in config.atoms if a[0] == "on"}
        placed: dict[str, NDArray[Any]] = {}

        def put(n: str) -> NDArray[Any]:
            if n not in placed:
                s = below[n]
                if s in self.places:
                    pos = np.array([*self.peg_pos[s][:2], TABLE_OFFSET[2] + HEIGHT + 0.001])
                else:
                    pos = put(s) + np.array([0.0, 0.0, 2 * HEIGHT + 0.001])
                placed[n] = pos
                self.scene.place(n, pos)
            return placed[n]

        for n in self.movable:
            put(n)

    def initial_config(self) -> Config:
        below = [*self.movable[1:], self.places[0]]
        return Config.of(("on", n, b) for n, b in zip(self.movable, below, strict=True))

    def random_config(self) -> Config:
        towers: dict[str, list[str]] = {p: [] for p in self.places}
        for n in self.rng.permutation(self.movable):
            towers[self.places[int(self.rng.integers(len(self.places)))]].append(str(n))
        atoms = []
        for p, stack in towers.items():
            for b, n in zip([p, *stack], stack, strict=False):
                atoms.append(("on", n, b))
        return Config.of(atoms)

    def skills(self, config: Config) -> list[Skill]:
        out = []
        for n, to in product(self.movable, self.movable + self.places):
            if n == to or not self.clear(config, n) or not self.clear(config, to):
                continue
            if self._peg_in(config, to) != self._peg_in(config, n):
                out.append(Skill("MOVE", (n, self.below(config, n), to)))
        return out

    def _peg_in(self, config: Config, name: str) -> str:
        while name not in self.places:
            name = self.below(config, name)
        return name
