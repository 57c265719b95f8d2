"""The environment interface every nsil domain implements on top of robosuite.

An :class:`Env` owns one robosuite scene and adds what the pipeline needs: named entities,
an observation layout that never changes (:attr:`Env.obs_keys`), a detector of the
discrete configuration (the stand-in for the person who tells states apart), resets into
any legal configuration, the skills a demonstrator can run from a configuration, and
snapshot images.
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from nsil.actions import ActionLayout
from nsil.envs.arms import ARMS, hand
from nsil.envs.arms import DEFAULT as DEFAULT_ARM

HALF = "_half"
"""Key suffix of an entity's box half extents (m) in an observation (``disk1_half``): what a
perception system reports of each object's size. Constant over an episode; a carried
box's view measures heights between faces with them (:class:`nsil.skills.oracle.View`)."""

FRAMES = ("table",)
"""Fixed frames of the workspace every observation has a pose of besides the entities (an
entity of the same name, Stack's table, is observed once): the table top's centre. They are
no objects of the symbolic state, but an action step may observe one: every move carries at
one height above the table (:meth:`nsil.envs.blocks.BlocksEnv.carry_height`), so a lift
ends at one offset from it whatever it lifts from (:mod:`nsil.skills.focus`)."""

Atom = tuple[str, ...]
"""A ground fact of the detector, e.g. ``("on", "cube1", "peg2")``."""


@dataclass(frozen=True)
class Config:
    """A discrete configuration: the set of detected atoms. Hashable and ordered, so two
    detections of the same high-level state compare equal."""

    atoms: frozenset[Atom]

    @staticmethod
    def of(atoms: Iterable[Sequence[str]]) -> Config:
        return Config(frozenset(tuple(a) for a in atoms))

    def sorted(self) -> list[Atom]:
        return sorted(self.atoms)

    def holds(self, *atom: str) -> bool:
        return tuple(atom) in self.atoms

    def __str__(self) -> str:
        return " ".join("(" + " ".join(a) + ")" for a in self.sorted())


@dataclass(frozen=True)
class Skill:
    """A skill application: its label and the entities it manipulates, in role order
    (MOVE: the object, then where it goes)."""

    label: str
    entities: tuple[str, ...]

    def __str__(self) -> str:
        return f"{self.label}({', '.join(self.entities)})"


class Env:
    """Base class of nsil's environments. Subclasses set :attr:`name`, :attr:`entities`
    and implement the configuration methods."""

    name: str = ""
    entities: tuple[str, ...] = ()
    """The objects a skill can manipulate or refer to (graph entities)."""
    labels: tuple[str, ...] = ()
    """The skill labels this environment's demonstrator knows."""
    frames: tuple[str, ...] = FRAMES
    """The fixed frames its observations have a pose of (:data:`FRAMES`; none in a scene
    without a table)."""

    def __init__(
        self, seed: int | None = None, control_freq: int = 20, robot: str = DEFAULT_ARM
    ) -> None:
        from nsil.envs.robosuite_setup import make_scene

        self.rng = np.random.default_rng(seed)
        self.arm = ARMS[robot]
        self.scene = make_scene(self.scene_spec(), control_freq=control_freq, robot=robot)
        self.scene.reset()
        self.steps = 0
        self.step_seconds = 0.0
        self._last: dict[str, NDArray[Any]] = {}
        self._renderer: Any = None
        self._halves: dict[str, NDArray[Any]] | None = None

    # --- to implement -------------------------------------------------------------------
    def scene_spec(self) -> Any:
        raise NotImplementedError

    def detect(self) -> Config:
        """The configuration the simulator is in now."""
        raise NotImplementedError

    def arrange(self, config: Config) -> None:
        """Puts the objects into ``config`` (called by :meth:`reset`)."""
        raise NotImplementedError

    def random_config(self) -> Config:
        raise NotImplementedError

    def initial_config(self) -> Config:
        """Where exploration starts."""
        raise NotImplementedError

    def skills(self, config: Config) -> list[Skill]:
        """Every skill application the demonstrator may perform from ``config`` (the legal
        moves; the learner never sees this)."""
        raise NotImplementedError

    def expected(self, config: Config, skill: Skill) -> Config:
        """The configuration ``skill`` should reach from ``config`` (scores demonstrations)."""
        raise NotImplementedError

    def after_step(self) -> None:
        """Environment logic the physics does not do (a button's switch, a cook timer)."""

    def extra_obs(self) -> dict[str, NDArray[Any]]:
        """Observations besides the poses (the kitchen: stove lit, how done the bread is)."""
        return {}

    def extra_state(self) -> NDArray[Any]:
        """State besides the simulator's (saved and restored with it)."""
        return np.zeros(0)

    def set_extra_state(self, values: NDArray[Any]) -> None:
        """Restores what :meth:`extra_state` saved."""

    # --- shared ---------------------------------------------------------------------------
    @property
    def posed(self) -> tuple[str, ...]:
        """What the observation has a pose of: the entities, then the frames (:data:`FRAMES`)
        that are none of them."""
        return (*self.entities, *(f for f in self.frames if f not in self.entities))

    @property
    def obs_keys(self) -> list[tuple[str, int]]:
        """The observation layout: (key, width) in a fixed order. Per entity, then per frame
        (:data:`FRAMES`), its 6-D pose as position (3) and quaternion x, y, z, w (4) and its
        box's half extents (3, :data:`HALF`); then the end effector's position (3),
        quaternion (4) and the gripper's two finger joints (2)."""
        keys = []
        for e in self.posed:
            keys += [(f"{e}_pos", 3), (f"{e}_quat", 4), (f"{e}{HALF}", 3)]
        keys += [(k, len(v)) for k, v in self.extra_obs().items()]
        return [*keys, ("eef_pos", 3), ("eef_quat", 4), ("gripper_qpos", 2)]

    def reset(self, config: Config | None = None) -> dict[str, NDArray[Any]]:
        """Resets the robot to its home pose and the objects into ``config`` (default: a
        random legal configuration), and returns the first observation."""
        raw = self.scene.reset()
        self.arrange(config if config is not None else self.random_config())
        self.scene.sim.forward()
        self._settle()
        raw = self.scene._get_observations(force_update=True)
        return self._observe(raw)

    def _settle(self, steps: int = 10) -> None:
        """Lets the placed objects come to rest, the arm holding still with an open hand."""
        hold = self.actions.still(grip=-1.0)
        for _ in range(steps):
            self.scene.step(hold)

    @property
    def actions(self) -> ActionLayout:
        """What each number of an action does (:func:`nsil.envs.action_layout`)."""
        from nsil.envs import action_layout

        return action_layout(self.name)

    def step(self, action: NDArray[Any]) -> dict[str, NDArray[Any]]:
        """One control step with an action laid out as :attr:`actions` says."""
        t0 = time.perf_counter()
        raw, _, _, _ = self.scene.step(np.asarray(action, dtype=float))
        self.after_step()
        self.step_seconds += time.perf_counter() - t0
        self.steps += 1
        return self._observe(raw)

    def observation(self) -> dict[str, NDArray[Any]]:
        return dict(self._last)

    def half_extents(self) -> dict[str, NDArray[Any]]:
        """Each entity's and frame's box half extents (m), fixed for the scene (the table:
        its top, no height, as :meth:`~nsil.envs.scene.BoxScene.pose` gives the top's
        centre)."""
        if self._halves is None:
            from nsil.envs.scene import TABLE_SIZE

            boxes = {b.name: b for b in self.scene.spec.boxes}
            table = np.array([TABLE_SIZE[0] / 2, TABLE_SIZE[1] / 2, 0.0])
            self._halves = {
                e: np.array(boxes[e].half, dtype=float) if e in boxes else table.copy()
                for e in self.posed
            }
        return {e: h.copy() for e, h in self._halves.items()}

    def _observe(self, raw: Mapping[str, Any]) -> dict[str, NDArray[Any]]:
        obs: dict[str, NDArray[Any]] = {}
        halves = self.half_extents()
        for e in self.posed:
            pos, quat = self.scene.pose(e)
            obs[f"{e}_pos"], obs[f"{e}_quat"], obs[f"{e}{HALF}"] = pos, quat, halves[e]
        obs.update(self.extra_obs())
        pads = None if self.arm.as_recorded else self.scene.finger_pads()
        obs["eef_pos"], obs["eef_quat"], obs["gripper_qpos"] = hand(
            self.arm,
            raw["robot0_eef_pos"],
            raw["robot0_eef_quat"],
            raw["robot0_gripper_qpos"],
            pads,
        )
        self._last = obs
        return obs

    def flat(self, obs: Mapping[str, NDArray[Any]]) -> NDArray[Any]:
        """The observation as one vector in :attr:`obs_keys` order."""
        return np.concatenate([np.asarray(obs[k], dtype=np.float32) for k, _ in self.obs_keys])

    def steps_per_second(self) -> float:
        return self.steps / self.step_seconds if self.step_seconds else 0.0

    def state(self) -> NDArray[Any]:
        """The full simulator state (to come back to a reached state exactly)."""
        fixed = [self.scene.sim.model.body_pos[i].copy() for i in self._fixed_ids()]
        parts = [np.array(self.scene.sim.get_state().flatten()), *fixed, self.extra_state()]
        return np.concatenate([*parts, [len(fixed), len(self.extra_state())]])

    def _fixed_ids(self) -> list[int]:
        return [self.scene.body_ids[b.name] for b in self.scene.spec.boxes if b.fixed]

    def restore(self, state: NDArray[Any]) -> dict[str, NDArray[Any]]:
        """Back to a state saved by :meth:`state`, fixed boxes' places included."""
        n_fixed, n_extra = int(state[-2]), int(state[-1])
        body = state[:-2]
        extra = body[len(body) - n_extra :]
        body = body[: len(body) - n_extra]
        sim = body[: len(body) - 3 * n_fixed]
        for k, i in enumerate(self._fixed_ids()):
            off = len(sim) + 3 * k
            self.scene.sim.model.body_pos[i] = body[off : off + 3]
        self.set_extra_state(extra)
        self.scene.sim.set_state_from_flattened(sim)
        self.scene.sim.forward()
        return self._observe(self.scene._get_observations(force_update=True))

    def entity_kinds(self) -> dict[str, str]:
        """Each entity's kind as perception reports it, from the scene's box specifications,
        never from names (:data:`nsil.grounding.scene.KINDS`): a box that moves freely is
        ``"movable"``, a push button ``"button"``, anything else (a fixed box, the table)
        ``"fixed"``."""
        boxes = {b.name: b for b in self.scene.spec.boxes}
        out = {}
        for n in self.entities:
            b = boxes.get(n)
            out[n] = "fixed" if b is None else "button" if b.button else (
                "movable" if b.free else "fixed")
        return out

    def mujoco(self) -> tuple[Any, Any]:
        """The MuJoCo model and data the scene simulates (for the offscreen renderer)."""
        return self.scene.sim.model._model, self.scene.sim.data._data

    def hidden_geoms(self) -> NDArray[Any]:
        """The geoms a snapshot leaves out: the arm and its gripper."""
        from nsil.envs.render import robot_geoms

        return robot_geoms(self.scene.sim.model)

    def snapshot(self, size: int = 128, camera: str | None = None) -> bytes:
        """A PNG image of the objects (offscreen rendering, only when asked: the camera is
        off while acting; the arm is left out)."""
        from nsil.envs.render import render_png
        from nsil.envs.scene import SNAPSHOT_CAMERA

        return render_png(self, size, camera or SNAPSHOT_CAMERA)

    def close_renderer(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def close(self) -> None:
        self.close_renderer()
        self.scene.close()
