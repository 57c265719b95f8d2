"""The scripted MOVE: pick a box up and put it on another box or place.

A closed-loop waypoint controller on the Panda's OSC_POSE delta actions. Its phases are the
paper's action steps (reach-pick, pick, reach-drop, drop); they are recorded with each step
for evaluation, never given to the learner, which must find the steps from the actions.
The waypoint helpers :func:`reach` and :func:`hold` serve the other scripted skills too.
"""

from __future__ import annotations

from collections.abc import Callable, Generator, Iterator
from typing import Any

import numpy as np
from numpy.typing import NDArray

from nsil.actions import PANDA
from nsil.rotations import rotation_to

GAIN = 10.0
"""Command per metre of position error (1.0 = robosuite's 5 cm per step)."""
ROT_GAIN = 2.0
OPEN, CLOSE = -1.0, 1.0
SETTLE = 0.005
"""How close (m) a rise (the lift, the retreat) comes to its end: the hand then moves about
2 mm per control step. A rise that ends while still moving fast teaches a learned rise to
pass its demonstrated end, and the termination (which waits until the step stops closing
in inside its ball) then lets it run to its step limit."""
DOWN = np.array([1.0, 0.0, 0.0, 0.0])
"""The gripper pointing down (quaternion x, y, z, w)."""
Steps = Iterator[tuple[NDArray[Any], str]]
"""(command, phase) pairs."""
Goal = Callable[[], NDArray[Any]]


def command(
    obs: dict[str, NDArray[Any]], goal: NDArray[Any], grip: float, speed: float = 1.0
) -> NDArray[Any]:
    """The action moving the hand toward ``goal``, pointing down, with ``grip``; position
    commands are capped at ``speed`` (1.0: robosuite's full 5 cm per step)."""
    a = PANDA.still(grip)
    a[list(PANDA.translation)] = np.clip(GAIN * (goal - obs["eef_pos"]), -speed, speed)
    a[list(PANDA.rotation)] = np.clip(ROT_GAIN * rotation_to(DOWN, obs["eef_quat"]), -1.0, 1.0)
    return a


def reach(
    env: Any, goal: Goal, grip: float, tol: float, limit: int, phase: str, speed: float = 1.0
) -> Steps:
    """Moves until the hand is within ``tol`` of ``goal()`` (at most ``limit`` steps)."""
    for _ in range(limit):
        o = env.observation()
        g = goal()
        if np.linalg.norm(g - o["eef_pos"]) < tol:
            return
        yield command(o, g, grip, speed), phase


def over(
    env: Any, xy: Goal, safe: float, grip: float, tol: float, phase: str, limit: int = 80
) -> Steps:
    """Up to the safe height where the hand is, then across at that height until it is
    over ``xy()``: transit only high up, so neither the hand nor what it carries sweeps
    through a stack (a diagonal approach knocked Hanoi stacks over)."""
    start = env.observation()["eef_pos"].copy()
    yield from reach(env, lambda: np.array([start[0], start[1], safe]), grip, 0.02, 40, phase)
    yield from reach(env, lambda: np.array([*xy()[:2], safe]), grip, tol, limit, phase)


def descend(env: Any, goal: Goal, grip: float, tol: float, phase: str) -> Steps:
    """Down onto ``goal()``: fast to 3 cm above it, then slowly (a fast arrival overshoots
    sideways by a centimetre or two, enough to drop a cube beside its target)."""
    above = lambda: goal() + np.array([0.0, 0.0, 0.03])  # noqa: E731
    yield from reach(env, above, grip, 0.01, 60, phase)
    yield from reach(env, goal, grip, tol, 40, phase, speed=0.3)


def hold(env: Any, goal: Goal, grip: float, steps: int, phase: str) -> Steps:
    """Keeps moving toward ``goal()`` for ``steps`` steps (to grasp, release, wait)."""
    for _ in range(steps):
        yield command(env.observation(), goal(), grip), phase


class PickPlace:
    """Moves ``obj`` onto ``target`` in ``env`` (a :class:`~nsil.envs.blocks.BlocksEnv`).

    ``miss``: each move across (to the object, and with it to the target) lines up over a
    random point up to this far (metres) from where it should, and the descent that
    follows corrects the rest, as a person lines up roughly and corrects on the way down;
    the corrections teach a learned descent to close the gap a learned move across leaves
    (without them it drifts sideways instead)."""

    def __init__(self, env: Any, obj: str, target: str, miss: float = 0.0) -> None:
        self.env, self.obj, self.target, self.miss = env, obj, target, miss

    def _aim(self) -> NDArray[Any]:
        """A random horizontal offset within ``miss`` (none when ``miss`` is 0)."""
        if self.miss <= 0:
            return np.zeros(3)
        rng = self.env.rng  # seeded per demonstration, so a demonstration repeats exactly
        r = self.miss * np.sqrt(rng.uniform())
        a = rng.uniform(0.0, 2 * np.pi)
        return np.array([r * np.cos(a), r * np.sin(a), 0.0])

    def _safe_height(self) -> float:
        """High enough above every other box's top to carry ``obj`` over it."""
        return float(self.env.highest(self.obj) + 2 * self.env.half(self.obj)[2] + 0.06)

    def _obj_pos(self) -> NDArray[Any]:
        pos: NDArray[Any] = self.env.scene.pose(self.obj)[0]
        return pos

    def pick(
        self, obs: dict[str, NDArray[Any]]
    ) -> Generator[tuple[NDArray[Any], str], None, tuple[float, float]]:
        """The first half of :meth:`run`: across at a safe height, straight down onto the
        object, grasp, and up to the scene's
        :meth:`~nsil.envs.blocks.BlocksEnv.carry_height` (at least to the safe height,
        which it clears in every scene the options allow). Returns the height the hand
        carries the object at and the hand's height above the object's centre in the
        grasp."""
        env = self.env
        safe = max(self._safe_height(), obs["eef_pos"][2])
        grip_at = env.grasp_offset(self.obj)
        aim = self._aim()
        yield from over(
            env, lambda: self._obj_pos() + grip_at + aim, safe, OPEN, 0.012, "reach-pick"
        )
        grasp = self._obj_pos() + grip_at + np.array([0.0, 0.0, 0.004])
        yield from descend(env, lambda: grasp, OPEN, 0.006, "reach-pick")
        yield from hold(env, lambda: grasp, CLOSE, 12, "pick")
        offset = float(env.observation()["eef_pos"][2] - self._obj_pos()[2])
        # One height above the table in every move (not back to the height the hand came
        # at, which depends on where it started: the learned lift cannot see that).
        carry = max(env.carry_height(), self._safe_height())
        lift = np.array([*grasp[:2], carry])
        yield from reach(env, lambda: lift, CLOSE, SETTLE, 60, "reach-drop")
        return float(carry), offset

    def run(self, obs: dict[str, NDArray[Any]]) -> Steps:
        """Yields (command, phase) until done; each command is sent before the next is
        computed from ``env.observation()``."""
        env = self.env
        obj_pos = self._obj_pos
        carry, offset = yield from self.pick(obs)

        def carried_to(z: float) -> NDArray[Any]:
            # Aim the carried box, not the hand: correct for how it sits in the grasp now.
            held = env.observation()["eef_pos"] - obj_pos()
            return np.array([*(env.top(self.target)[:2] + held[:2]), z])

        aim = self._aim()
        yield from reach(env, lambda: carried_to(carry) + aim, CLOSE, 0.007, 90, "reach-drop")
        release = env.release_height(self.obj, self.target) + offset
        yield from descend(env, lambda: carried_to(release), CLOSE, 0.005, "reach-drop")
        drop = carried_to(release)
        yield from hold(env, lambda: drop, OPEN, 10, "drop")
        # Up to the height the lift rose to: the next move across then starts above every
        # pile and crosses at the height it starts at. After a lower retreat it would have
        # to rise first, to a height set by piles its learned policy cannot see.
        up = np.array([*drop[:2], carry])
        yield from reach(env, lambda: up, OPEN, SETTLE, 60, "drop")
