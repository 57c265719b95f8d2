"""Towers of Hanoi: numbered cubes of distinct sizes (``disk1`` the smallest) on platform
pegs. Only legal moves are demonstrated: a top disk onto an empty peg or a larger disk."""

from __future__ import annotations

from itertools import product
from typing import Any

import numpy as np

from nsil.envs.base import Config, Skill
from nsil.envs.blocks import COLOURS, BlocksEnv
from nsil.envs.options import OPTIONS, check
from nsil.envs.scene import TABLE_OFFSET, Box, SceneSpec

PEG_HALF = (0.045, 0.045, 0.005)


def disk_halves(disks: int) -> list[float]:
    """The half sizes of ``disks`` disks, smallest first: cubes from 3.6 to 6.8 cm wide
    whatever their number (one 5 cm disk alone)."""
    if disks == 1:
        return [0.025]
    return [float(h) for h in np.linspace(0.018, 0.034, disks)]


class HanoiEnv(BlocksEnv):
    """``disks`` cubes on ``pegs`` platforms. ``peg_jitter`` (m) displaces each peg from its
    nominal place at every reset. Ranges: :data:`nsil.envs.options.OPTIONS`."""

    name = "hanoi"

    def __init__(
        self,
        disks: int = 3,
        pegs: int = 3,
        peg_jitter: float = 0.05,
        seed: int | None = None,
        **kw: Any,
    ) -> None:
        given = {"disks": disks, "pegs": pegs, "peg_jitter": peg_jitter, "seed": seed, **kw}
        v = check(self.name, given)
        disks, pegs, peg_jitter = v["disks"], v["pegs"], v["peg_jitter"]
        self.disks, self.pegs, self.peg_jitter = disks, pegs, peg_jitter
        self.movable = tuple(f"disk{i}" for i in range(1, disks + 1))
        self.places = tuple(f"peg{i}" for i in range(1, pegs + 1))
        self.entities = self.movable + self.places
        spacing = 0.6 / (pegs - 1) if pegs > 1 else 0.0
        self.nominal = {
            p: np.array([0.0, -0.3 + i * spacing, TABLE_OFFSET[2] + PEG_HALF[2]])
            for i, p in enumerate(self.places)
        }
        super().__init__(seed, **kw)

    def scene_spec(self) -> SceneSpec:
        boxes = []
        for name, h, c in zip(self.movable, disk_halves(self.disks), COLOURS, strict=False):
            boxes.append(Box(name, (h, h, h), (*c, 1.0)))
        for p in self.places:
            boxes.append(
                Box(p, PEG_HALF, (0.35, 0.3, 0.25, 1.0), fixed=True, pos=tuple(self.nominal[p]))
            )
        for b in boxes:
            self.boxes[b.name] = b
        return SceneSpec(boxes)

    def pile_heights(self) -> list[float]:
        """The disks of the most disks the options allow: a demonstration on 3 disks lifts
        as high as one on 7 must."""
        most = OPTIONS[self.name]["disks"].high
        assert most is not None
        return [2 * h for h in disk_halves(int(most))]

    def _jitter_pegs(self) -> None:
        for _ in range(1000):
            pos = {}
            for p in self.places:
                r = self.peg_jitter * np.sqrt(self.rng.uniform())
                a = self.rng.uniform(0, 2 * np.pi)
                pos[p] = self.nominal[p] + np.array([r * np.cos(a), r * np.sin(a), 0.0])
            centres = [v[:2] for v in pos.values()]
            if all(
                np.linalg.norm(a - b) > 0.14
                for i, a in enumerate(centres)
                for b in centres[i + 1 :]
            ):
                break
        for p, v in pos.items():
            self.scene.place(p, v)

    def arrange(self, config: Config) -> None:
        self._jitter_pegs()
        self.scene.sim.forward()
        super().arrange(config)

    def initial_config(self) -> Config:
        below = [*self.movable[1:], self.places[0]]
        return Config.of(("on", d, b) for d, b in zip(self.movable, below, strict=True))

    def random_config(self) -> Config:
        """Each disk on a random peg, larger ones lower."""
        towers: dict[str, list[str]] = {p: [] for p in self.places}
        for d in reversed(self.movable):
            towers[self.places[int(self.rng.integers(len(self.places)))]].append(d)
        atoms = []
        for p, stack in towers.items():
            for below, d in zip([p, *stack], stack, strict=False):
                atoms.append(("on", d, below))
        return Config.of(atoms)

    def size(self, name: str) -> int:
        """Disks by number; pegs are larger than every disk."""
        return int(name[4:]) if name.startswith("disk") else 100

    def skills(self, config: Config) -> list[Skill]:
        out = []
        for d, to in product(self.movable, self.movable + self.places):
            if d == to or not self.clear(config, d) or not self.clear(config, to):
                continue
            if self.size(to) > self.size(d):
                out.append(Skill("MOVE", (d, self.below(config, d), to)))
        return out
