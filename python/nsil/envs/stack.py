"""Stacking: three cubes on the table in random places; a skill stacks a clear cube on
another clear cube (the paper's one-skill Stacking task)."""

from __future__ import annotations

from itertools import permutations
from typing import Any

from nsil.envs.base import Config, Skill
from nsil.envs.blocks import COLOURS, TABLE, BlocksEnv
from nsil.envs.options import OPTIONS, check
from nsil.envs.scene import Box, SceneSpec

CUBE_HALF = 0.02


class StackEnv(BlocksEnv):
    name = "stack"

    def __init__(self, cubes: int = 3, seed: int | None = None, **kw: Any) -> None:
        cubes = check(self.name, {"cubes": cubes, "seed": seed, **kw})["cubes"]
        self.movable = tuple(f"cube{i}" for i in range(1, cubes + 1))
        self.places = (TABLE,)
        self.entities = (*self.movable, TABLE)
        super().__init__(seed, **kw)

    def scene_spec(self) -> SceneSpec:
        boxes = [
            Box(n, (CUBE_HALF,) * 3, (*c, 1.0)) for n, c in zip(self.movable, COLOURS, strict=False)
        ]
        for b in boxes:
            self.boxes[b.name] = b
        return SceneSpec(boxes)

    def pile_heights(self) -> list[float]:
        """The cubes of the most cubes the options allow (see :meth:`BlocksEnv.carry_height`)."""
        most = OPTIONS[self.name]["cubes"].high
        assert most is not None
        return [2 * CUBE_HALF] * int(most)

    def initial_config(self) -> Config:
        return Config.of(("on", c, TABLE) for c in self.movable)

    def random_config(self) -> Config:
        """All cubes on the table (random places); the task is a random stacking."""
        return self.initial_config()

    def skills(self, config: Config) -> list[Skill]:
        return [
            Skill("MOVE", (a, self.below(config, a), b))
            for a, b in permutations(self.movable, 2)
            if self.clear(config, a) and self.clear(config, b)
        ]
