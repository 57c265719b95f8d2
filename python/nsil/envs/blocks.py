"""Environments of boxes standing on places or on each other (stacking, Towers of Hanoi).

The detector reads the on-relation from the simulator's poses: a box is on the box or
place whose top face touches its bottom face and whose extent covers its centre; a box
standing on nothing is ``lifted``, a box tipped by more than 20 degrees ``tilted``. A reset
builds the stacks of a configuration bottom-up on their supports.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from nsil.envs.base import Atom, Config, Env, Skill
from nsil.envs.scene import TABLE_OFFSET, Box
from nsil.rotations import tilt

TABLE = "table"
TOUCH = 0.012
"""How far (m) a bottom face may be from a top face and still stand on it."""
TILT = np.deg2rad(20.0)
COLOURS = [
    (0.9, 0.2, 0.2),
    (0.2, 0.7, 0.2),
    (0.2, 0.3, 0.9),
    (0.9, 0.8, 0.1),
    (0.8, 0.3, 0.8),
    (0.1, 0.8, 0.8),
    (0.9, 0.5, 0.1),
]
"""Distinct colours for numbered boxes (a person tells them apart in the snapshots)."""


def tilted(quat: NDArray[Any]) -> bool:
    """Whether a body's z axis leans more than :data:`TILT` from the world's (quaternion
    x, y, z, w): a box or a nut that fell over."""
    return bool(tilt(quat) > TILT)


class BlocksEnv(Env):
    """Movable boxes (:attr:`movable`) on fixed places or the table. Subclasses define the
    boxes, where a box may go (:meth:`skills`) and the random configurations."""

    movable: tuple[str, ...] = ()
    places: tuple[str, ...] = ()
    """Fixed boxes things stand on (pegs); the table is the place ``"table"`` if listed."""
    labels: tuple[str, ...] = ("MOVE",)

    def __init__(self, seed: int | None = None, **kw: Any) -> None:
        self.boxes: dict[str, Box] = {}
        self._drop_spot: NDArray[Any] | None = None
        super().__init__(seed, **kw)

    # --- geometry -----------------------------------------------------------------------
    def half(self, name: str) -> NDArray[Any]:
        return np.array(self.boxes[name].half)

    def top(self, name: str) -> NDArray[Any]:
        """The centre of the top face of a box or place (the table: the free spot chosen
        for the move under way, else its centre)."""
        if name == TABLE:
            if self._drop_spot is None:
                return TABLE_OFFSET.copy()
            return np.array([*self._drop_spot, TABLE_OFFSET[2]])
        pos, _ = self.scene.pose(name)
        top: NDArray[Any] = pos + np.array([0.0, 0.0, self.half(name)[2]])
        return top

    def highest(self, carried: str) -> float:
        """The top of the highest thing a carried box must pass over."""
        tops = [self.top(b)[2] for b in self.movable if b != carried]
        return float(max(tops + [self.top(p)[2] for p in self.places]))

    def pile_heights(self) -> list[float]:
        """The heights of the boxes of the largest scene this environment's options allow
        (here: this scene's movable boxes; an environment with a count option, e.g.
        Hanoi's ``disks``, gives those of its largest count)."""
        return [2 * float(self.half(b)[2]) for b in self.movable]

    def carry_height(self) -> float:
        """The height the hand carries at in every move of every scene of this environment,
        and starts every episode at: over the tallest pile the other boxes of the largest
        scene (:meth:`pile_heights`) could make on the highest place, with the margin of
        :meth:`highest`'s users (a hand at the carried box's height plus 6 cm). One height
        above the table, so a learned lift and the rise after a put-down end at one offset
        from it (:data:`nsil.envs.base.FRAMES`) whatever they start from; and one for every
        scene size, so skills learned on three Hanoi disks carry high enough on seven.
        A rise by a fixed distance from where the box stood (the design before this one)
        also ends alike, but from the top of a 5-disk tower it carried at 1.5 m, where the
        arm cannot follow its commands over the far pegs (the scripted demonstrator ran out
        of steps there, and learned carries dropped disks beside their pegs)."""
        heights = sorted(self.pile_heights()) or [0.0]
        return max(self._place_tops()) + sum(heights[1:]) + heights[-1] / 2 + 0.06

    def _place_tops(self) -> list[float]:
        """The heights of the places' tops (the table's when there are none)."""
        return [float(self.top(p)[2]) for p in self.places] or [float(TABLE_OFFSET[2])]

    def _settle(self, steps: int = 10) -> None:
        """Lets the placed objects come to rest, then raises the open hand straight up to
        :meth:`carry_height` (at most 60 steps) if it is below it, where every move ends
        (the arm's reset pose, 1.01 m, is below a 4-disk tower's top)."""
        super()._settle(steps)
        home = self.carry_height()
        z = float(self._observe(self.scene._get_observations(force_update=True))["eef_pos"][2])
        for _ in range(60):
            if z >= home - 0.01:
                break
            up = self.actions.still(grip=-1.0)
            up[self.actions.translation[2]] = min(1.0, 10.0 * (home - z))
            z = float(self._observe(self.scene.step(up)[0])["eef_pos"][2])

    def grasp_offset(self, name: str) -> NDArray[Any]:
        """Where the gripper holds a box, relative to its centre (a cube: the centre)."""
        return np.zeros(3)

    def release_height(self, name: str, target: str) -> float:
        """The height of ``name``'s centre when the gripper lets go over ``target`` (the
        arm's :attr:`~nsil.envs.arms.Arm.release_gap` above it)."""
        return float(self.top(target)[2] + self.half(name)[2] + self.arm.release_gap)

    def _support(self, name: str, pos: NDArray[Any]) -> str | None:
        bottom = pos[2] - self.half(name)[2]
        best, gap = None, TOUCH
        for other in self.movable + tuple(p for p in self.places if p != TABLE):
            if other == name:
                continue
            opos, _ = self.scene.pose(other)
            oh = self.half(other)
            d = abs(bottom - (opos[2] + oh[2]))
            if d < gap and np.all(np.abs(pos[:2] - opos[:2]) < oh[:2] + 0.005):
                best, gap = other, d
        if best is None and TABLE in self.places and abs(bottom - TABLE_OFFSET[2]) < TOUCH:
            best = TABLE
        return best

    def detect(self) -> Config:
        atoms: list[Atom] = []
        for name in self.movable:
            pos, quat = self.scene.pose(name)
            if tilted(quat):
                atoms.append(("tilted", name))
                continue
            support = self._support(name, pos)
            atoms.append(("on", name, support) if support else ("lifted", name))
        return Config.of(atoms)

    # --- resets ---------------------------------------------------------------------------
    def place_xy(self, place: str) -> NDArray[Any]:
        """Where a box placed directly on ``place`` stands (the table: a free spot)."""
        pos, _ = self.scene.pose(place)
        xy: NDArray[Any] = pos[:2].copy()
        return xy

    def arrange(self, config: Config) -> None:
        below = {a[1]: a[2] for a in config.atoms if a[0] == "on"}
        missing = [m for m in self.movable if m not in below]
        if missing:
            raise ValueError(f"configuration puts {missing[0]!r} nowhere: {config}")
        self._table_spots: list[NDArray[Any]] = []
        placed: dict[str, NDArray[Any]] = {}

        def put(name: str) -> NDArray[Any]:
            if name in placed:
                return placed[name]
            support = below[name]
            h = self.half(name)
            if support in below:  # on another box
                spos = put(support)
                xy = spos[:2] + self.rng.uniform(-0.002, 0.002, 2)
                z = spos[2] + self.half(support)[2] + h[2] + 0.001
            elif support == TABLE:
                xy = self.table_spot(h)
                z = TABLE_OFFSET[2] + h[2] + 0.001
            else:
                xy = self.place_xy(support) + self.rng.uniform(-0.002, 0.002, 2)
                z = self.top(support)[2] + h[2] + 0.001
            placed[name] = np.array([xy[0], xy[1], z])
            self.scene.place(name, placed[name])
            return placed[name]

        for name in self.movable:
            put(name)

    def table_spot(self, half: NDArray[Any]) -> NDArray[Any]:
        """A free spot on the table, away from the other spots and places."""
        for _ in range(1000):
            xy = np.array([self.rng.uniform(-0.12, 0.12), self.rng.uniform(-0.2, 0.2)])
            taken = self._table_spots + [self.place_xy(p) for p in self.places if p != TABLE]
            if all(np.linalg.norm(xy - t) > 0.1 for t in taken):
                self._table_spots.append(xy)
                return xy
        raise RuntimeError("no free spot on the table")

    def expected(self, config: Config, skill: Skill) -> Config:
        obj, _, to = skill.entities
        atoms = {a for a in config.atoms if not (a[0] == "on" and a[1] == obj)}
        return Config(frozenset(atoms | {("on", obj, to)}))

    @staticmethod
    def clear(config: Config, name: str) -> bool:
        return not any(a[0] == "on" and a[2] == name for a in config.atoms)

    @staticmethod
    def below(config: Config, name: str) -> str:
        for a in config.atoms:
            if a[0] == "on" and a[1] == name:
                return a[2]
        raise ValueError(f"{name!r} stands on nothing in {config}")

    def pick_place_targets(self, skill: Skill) -> tuple[str, str]:
        """The box a MOVE picks and what it goes onto; a move onto the table first picks
        a free spot there (:meth:`drop_spot`), which :meth:`top` then reports."""
        obj, _, to = skill.entities
        self._drop_spot = self.drop_spot(obj) if to == TABLE else None
        return obj, to

    def drop_spot(self, obj: str) -> NDArray[Any]:
        """Where on the table ``obj`` goes: a spot clear of the boxes already there."""
        on = {a[1]: a[2] for a in self.detect().atoms if a[0] == "on"}
        self._table_spots = [
            self.scene.pose(b)[0][:2] for b in self.movable if b != obj and on.get(b) == TABLE
        ]
        return self.table_spot(self.half(obj))
