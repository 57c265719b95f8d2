"""The scripted forklift skills: MOVE between zones, LOAD a pallet, UNLOAD it.

Each follows a path of the front axle (the point that never slips sideways) with pure
pursuit: the steering that puts that point on an arc through a point of the path one
look-ahead ahead, forwards or backwards. Because the arc's curvature is what the steering
sets, whichever way the forklift goes, the same law tracks a path driven in reverse.
Phases (recorded, never given to the learner): ``drive``, ``insert``, ``lift``,
``lower``, ``back``.

- MOVE(to, from): back out of the parking place in a quarter turn into the aisle, along
  it, and a quarter turn in before ``to``.
- LOAD(pallet, here): a smooth curve onto the pallet's pocket line, slowly in until the
  heel meets it, forks up, and back out to the parking pose before ``here``.
- UNLOAD(pallet, here): the same into the zone's next free bay, forks down, back out.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np
from numpy.typing import NDArray

from nsil.envs.warehouse import HEEL, LIFT_RANGE, MAX_STEER, PALLET_HALF, WHEELBASE
from nsil.rotations import frame_columns

Steps = Iterator[tuple[NDArray[Any], str]]
LOOKAHEAD = 0.8
CRUISE = 0.4
"""Drive command on the way (a fraction of the top speed; the aisle's straight: full)."""
CREEP = 0.1
"""Drive command for the last metre of an insertion or a put-down."""
INSERT = 2.0
"""The straight run (m of front-axle travel) onto a pallet's pocket line."""
GAP = 0.03
"""Between the heel and the pallet's front face when the forks are all the way in."""
TURN = 1.3
"""Radius (m) of the quarter turns into and out of the aisle."""


def hermite(p0: NDArray[Any], d0: NDArray[Any], p1: NDArray[Any], d1: NDArray[Any],
            n: int = 60) -> NDArray[Any]:
    """Points of the cubic from ``p0`` (heading ``d0``) to ``p1`` (heading ``d1``), the
    tangents scaled to the distance between the ends."""
    scale = float(np.linalg.norm(p1 - p0))
    t = np.linspace(0.0, 1.0, n)[:, None]
    h00, h10 = 2 * t**3 - 3 * t**2 + 1, t**3 - 2 * t**2 + t
    h01, h11 = -2 * t**3 + 3 * t**2, t**3 - t**2
    out: NDArray[Any] = h00 * p0 + h10 * scale * d0 + h01 * p1 + h11 * scale * d1
    return out


def line(p0: NDArray[Any], p1: NDArray[Any], step: float = 0.05) -> NDArray[Any]:
    n = max(2, int(np.ceil(np.linalg.norm(p1 - p0) / step)) + 1)
    out: NDArray[Any] = np.linspace(p0, p1, n)
    return out


def arc(centre: NDArray[Any], radius: float, a0: float, a1: float) -> NDArray[Any]:
    a = np.linspace(a0, a1, max(8, int(abs(a1 - a0) * radius / 0.05)))
    out: NDArray[Any] = centre + radius * np.stack([np.cos(a), np.sin(a)], axis=1)
    return out


def heading(th: float) -> NDArray[Any]:
    return np.array([np.cos(th), np.sin(th)])


class Follow:
    """Pure pursuit of the front axle along ``path`` (points, in driving order), forwards
    or in ``reverse``, until the axle passes the path's end; ``slow``: the last metres at
    :data:`CREEP`."""

    def __init__(self, env: Any, path: NDArray[Any], reverse: bool, phase: str,
                 slow: float = 0.0, lift: float = 0.0, fast: float = 0.0) -> None:
        self.env, self.reverse, self.phase, self.slow, self.lift = env, reverse, phase, slow, lift
        self.fast = fast
        """Full speed while more than this (m) of straight path is left before a turn."""
        keep = np.r_[True, np.linalg.norm(np.diff(path, axis=0), axis=1) > 1e-6]
        self.path = path[keep]
        seg = np.linalg.norm(np.diff(self.path, axis=0), axis=1)
        self.s = np.r_[0.0, np.cumsum(seg)]
        end_dir = self.path[-1] - self.path[-2]
        self.end_dir = end_dir / np.linalg.norm(end_dir)

    def run(self, limit: int = 300) -> Steps:
        i = 0
        for _ in range(limit):
            x, y, th = self.env.vehicle()
            p = np.array([x, y])
            # Progress: the nearest path point from here on (never back).
            window = slice(i, min(len(self.path), i + 40))
            i = window.start + int(np.argmin(np.linalg.norm(self.path[window] - p, axis=1)))
            left = float(np.dot(self.path[-1] - p, self.end_dir))
            if left <= 0.0:
                return
            ahead = self.s[i] + LOOKAHEAD
            if ahead >= self.s[-1]:
                goal = self.path[-1] + self.end_dir * (ahead - self.s[-1])
            else:
                goal = self.path[int(np.searchsorted(self.s, ahead))]
            sign = -1.0 if self.reverse else 1.0
            move = sign * heading(th)
            to = goal - p
            dist = float(np.linalg.norm(to))
            alpha = np.arctan2(move[0] * to[1] - move[1] * to[0], float(np.dot(move, to)))
            curvature = 2.0 * np.sin(alpha) / max(dist, 1e-6)
            steer = np.arctan(-sign * curvature * WHEELBASE)
            speed = CREEP if left < self.slow else min(CRUISE, max(CREEP, 0.3 * left))
            if self.s[-1] - self.s[i] > self.fast + 2.5 and self.fast > 0:
                speed = 1.0
            a = np.zeros(3)
            a[0] = sign * speed
            a[1] = float(np.clip(steer / MAX_STEER, -1.0, 1.0))
            a[2] = self.lift
            yield a, self.phase


def stop(env: Any, phase: str, steps: int = 8) -> Steps:
    """Brakes to a standstill (a zero drive command) with the wheels straight."""
    for _ in range(steps):
        yield np.zeros(3), phase


def forks_to(env: Any, height: float, phase: str, limit: int = 60) -> Steps:
    """Raises or lowers the forks to ``height`` above their lowest, standing still."""
    for _ in range(limit):
        h = float(env.observation()["gripper_qpos"][0])
        if abs(h - height) < 0.005:
            return
        a = np.zeros(3)
        a[2] = float(np.clip(8.0 * (height - h), -1.0, 1.0))
        yield a, phase
    return


class Drive:
    """MOVE(to, from): out of the parking place backwards in a quarter turn toward
    ``to``, along the aisle, and a quarter turn in before ``to``."""

    def __init__(self, env: Any, to: str) -> None:
        self.env, self.to = env, to

    def run(self, obs: dict[str, Any]) -> Steps:
        env = self.env
        x, y, _ = env.vehicle()
        gx, gy, _ = env.park(self.to)
        side = 1.0 if gx > x else -1.0
        aisle = gy - TURN
        # Backwards: the heading turns from the zone toward the side of the goal.
        c0 = np.array([x - side * TURN, y])
        a0 = 0.0 if side > 0 else np.pi
        back = arc(c0, TURN, a0, a0 - side * np.pi / 2)
        back[:, 1] += np.linspace(0.0, aisle - back[-1, 1], len(back))
        yield from Follow(env, back, True, "back").run()
        yield from stop(env, "back", 4)
        x, y, _ = env.vehicle()
        c1 = np.array([gx - side * TURN, gy])
        start = np.array([x, aisle])
        along = line(start, np.array([gx - side * TURN, aisle]))
        turn_in = arc(c1, TURN, -np.pi / 2 if side > 0 else 3 * np.pi / 2,
                      0.0 if side > 0 else np.pi)
        turn = float(np.sum(np.linalg.norm(np.diff(turn_in, axis=0), axis=1)))
        path = np.vstack([along, turn_in])
        yield from Follow(env, path, False, "drive", slow=0.3, fast=turn).run()
        yield from stop(env, "drive")


class Fetch:
    """LOAD (``put=False``: the forks go in under ``pallet`` and lift it) or UNLOAD
    (``put=True``: the carried pallet goes into the zone's next free bay, the forks come
    down), then back out to where it started."""

    def __init__(self, env: Any, pallet: str, here: str, put: bool) -> None:
        self.env, self.pallet, self.here, self.put = env, pallet, here, put

    def run(self, obs: dict[str, Any]) -> Steps:
        env = self.env
        x, y, th = env.vehicle()
        start = np.array([x, y])
        if self.put:
            bay = env.free_bay(self.here)
            centre, axis = bay[:2], np.pi / 2
            ahead = env.carried_offset(self.pallet)
        else:
            pos, quat = env.pallet_pose(self.pallet)
            centre = pos[:2]
            # The pockets open along the pallet's own y axis (the way it faces the aisle).
            y_axis = frame_columns(quat)[3:5]
            axis = float(np.arctan2(y_axis[1], y_axis[0]))
            ahead = HEEL + GAP + PALLET_HALF[1]
        d = heading(axis)
        end = centre - ahead * d
        pre = end - INSERT * d
        path = np.vstack([hermite(start, heading(th), pre, d), line(pre, end)[1:]])
        if not self.put:
            yield from forks_to(env, LIFT_RANGE[0], "lower")
        yield from Follow(env, path, False, "insert", slow=1.0).run()
        yield from stop(env, "insert")
        if self.put:
            yield from forks_to(env, LIFT_RANGE[0], "lower")
        else:
            from nsil.envs.forklift import CARRY

            yield from forks_to(env, CARRY, "lift")
        # Back out to the parking pose itself (not to where the skill started): every
        # LOAD and UNLOAD then ends at one pose before the zone.
        px, py, pth = env.park(self.here)
        home = np.array([px, py])
        back = np.vstack([hermite(home, heading(pth), pre, d), line(pre, end)[1:]])
        yield from Follow(env, back[::-1], True, "back", slow=0.5).run()
        yield from stop(env, "back")


def scripted(env: Any, skill: Any) -> Drive | Fetch:
    """The scripted controller of a forklift ``skill`` (MOVE, LOAD, UNLOAD)."""
    if skill.label == "MOVE":
        return Drive(env, skill.entities[0])
    if skill.label in ("LOAD", "UNLOAD"):
        return Fetch(env, skill.entities[0], skill.entities[1], put=skill.label == "UNLOAD")
    raise ValueError(f"{env.name} has no scripted skill {skill.label!r}")
