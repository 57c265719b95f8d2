"""IL, the paper's first baseline: one diffusion policy over whole tasks. It sees absolute
observations (every object's pose and size, the hand, the gripper: no oracle, no symbols)
and outputs the robot's actions from a task's start to its end, trained on full-task
demonstrations (:mod:`nsil.baselines.full_task`) with the same policy code and settings as
N-S's step policies.

Acting, the policy runs until the scene's configuration is the goal or a step limit is
spent. Its *advancement* (the paper's metric, for a policy without operators) is the share
of the shortest plan's operations the scene came closer to the goal, at best, on the way.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from nsil.baselines.full_task import TASK, shortest_skills
from nsil.envs.base import Config, Env
from nsil.errors import DatasetError, InputError

__all__ = ["Advancement", "ILPolicy", "TaskRun", "absolute", "run_task", "train_il"]

FORMAT = "nsil-il"
VERSION = 1


def absolute(obs: Mapping[str, NDArray[Any]], keys: Sequence[str]) -> NDArray[Any]:
    """The observation's ``keys`` side by side (rows of time when the values are)."""
    return np.concatenate([np.asarray(obs[k], dtype=np.float32) for k in keys], axis=-1)


@dataclass
class ILPolicy:
    """The trained IL policy and the observation keys it reads, in order."""

    keys: list[str]
    policy: Any  # DiffusionPolicy
    env: str
    demos: int = 0
    seeds: list[int] = field(default_factory=list)
    """The recorded seeds of the demonstrations it was trained on."""

    @property
    def training_seeds(self) -> dict[str, list[int]]:
        """What no evaluation may draw from (:func:`nsil.evaluate.evaluate_baseline`)."""
        return {"policy": [int(self.policy.cfg.seed)], "demonstrations": sorted(self.seeds)}

    def save(self, folder: str | os.PathLike[str]) -> None:
        """``policy.pt`` and ``il.json`` into ``folder``, each written atomically."""
        from nsil._atomic import write_text

        out = Path(folder)
        self.policy.save(out)
        meta = {"format": FORMAT, "version": VERSION, "env": self.env, "keys": self.keys,
                "demos": self.demos, "seeds": self.seeds}
        write_text(out / "il.json", json.dumps(meta, indent=1) + "\n")

    @staticmethod
    def load(folder: str | os.PathLike[str], device: str = "auto") -> ILPolicy:
        from nsil import _json_shape as shape
        from nsil.errors import CheckpointError
        from nsil.policy import DiffusionPolicy

        where = Path(folder) / "il.json"
        try:
            meta = json.loads(where.read_text())
            if shape.field(meta, "format", "the file") != FORMAT:
                raise shape.Shape(f"not an IL policy (format {meta.get('format')!r})")
            keys = shape.texts(shape.field(meta, "keys", "the file"), "keys")
            env = shape.text(shape.field(meta, "env", "the file"), "env", empty=False)
            demos = shape.integer(meta.get("demos", 0), "demos", 0)
            seeds = shape.integers(meta.get("seeds", []), "seeds")
        except (OSError, ValueError, shape.Shape) as e:
            raise CheckpointError(f"not a readable IL policy: {e}", path=str(where)) from None
        return ILPolicy(keys, DiffusionPolicy.load(folder, device=device), env, demos, seeds)


def train_il(
    episodes: Sequence[Mapping[str, Any]],
    *,
    config: Any = None,
    folder: str | os.PathLike[str] | None = None,
    progress: Any = None,
) -> ILPolicy:
    """An IL policy trained on the successful full-task demonstrations among ``episodes``
    (dataset episodes labelled :data:`~nsil.baselines.full_task.TASK`); ``config``: a
    :class:`~nsil.policy.PolicyConfig` (default: N-S's step policies' settings). With
    ``folder`` it checkpoints there (and resumes), and is saved there when done."""
    from nsil.policy import DiffusionPolicy, PolicyConfig

    good = [ep for ep in episodes if ep.get("label") == TASK and ep.get("success", True)]
    if not good:
        raise DatasetError("no successful full-task demonstrations (label TASK) to train on")
    keys = sorted(good[0]["obs"])
    if any(sorted(ep["obs"]) != keys for ep in good):
        raise DatasetError("the full-task demonstrations observe different keys: one scene only")
    env = str(good[0].get("env", ""))
    data = [(absolute(ep["obs"], keys)[:-1], np.asarray(ep["actions"], np.float32))
            for ep in good]
    cfg = config if config is not None else PolicyConfig()
    policy = DiffusionPolicy(data[0][0].shape[1], data[0][1].shape[1], cfg)
    policy.fit(data, folder=folder, progress=progress)
    seeds = sorted({int(ep["seed"]) for ep in good if isinstance(ep.get("seed"), int)})
    out = ILPolicy(keys, policy, env, len(good), seeds)
    if folder is not None:
        out.save(folder)
    return out


@dataclass
class TaskRun:
    """One task acted by a baseline: solved or not, how far it came, what it took."""

    start: str
    goal: str
    success: bool
    plan_length: int
    """Operations in a shortest plan from the start."""
    advancement: float
    """Share of those operations the scene came closer to the goal, at best."""
    steps: int
    seconds: float

    def to_json(self) -> dict[str, Any]:
        return {"start": self.start, "goal": self.goal, "success": self.success,
                "plan_length": self.plan_length, "advancement": round(self.advancement, 4),
                "steps": self.steps, "seconds": round(self.seconds, 3)}


class Advancement:
    """How far a baseline's scene has come towards ``goal``: the most operations of a
    shortest plan from ``start`` it has saved, over the configurations seen so far."""

    def __init__(self, env: Env, start: Config, goal: Config) -> None:
        self.env, self.goal = env, goal
        self.plan = len(shortest_skills(env, start, goal))
        self._dist: dict[Config, int] = {goal: 0, start: self.plan}
        self._best = 0

    def see(self, config: Config) -> None:
        if config not in self._dist:
            try:
                self._dist[config] = len(shortest_skills(self.env, config, self.goal))
            except ValueError:  # a scene no skill sequence leads on from
                self._dist[config] = self.plan
        self._best = max(self._best, self.plan - self._dist[config])

    def share(self, solved: bool) -> float:
        return 1.0 if solved else (self._best / self.plan if self.plan else 0.0)


def run_task(
    env: Env,
    il: ILPolicy,
    start: Config,
    goal: Config,
    *,
    max_steps: int | None = None,
    per_operation: int = 300,
    seed: int = 0,
    reset: bool = True,
) -> TaskRun:
    """Resets ``env`` into ``start`` (unless ``reset`` is false: the caller did) and acts
    ``il`` until the scene is in ``goal`` (read after every action chunk) or ``max_steps``
    (default: ``per_operation`` control steps for each operation of a shortest plan, as
    many as a demonstration may take) are spent."""
    if env.name != il.env:
        raise InputError(f"the IL policy was trained on {il.env}, not {env.name}")
    t0 = time.monotonic()
    advance = Advancement(env, start, goal)
    plan = advance.plan
    limit = max_steps if max_steps is not None else max(1, plan) * per_operation
    obs = env.reset(start) if reset else env.observation()
    n_obs = il.policy.cfg.n_obs
    history = [absolute(obs, il.keys)] * n_obs
    steps, taken = 0, 0
    config = env.detect()
    while steps < limit and config != goal:
        chunk = il.policy.act(np.stack(history[-n_obs:]), seed=seed + taken)
        taken += 1
        for action in chunk[: limit - steps]:
            obs = env.step(np.asarray(action, dtype=float))
            history.append(absolute(obs, il.keys))
            steps += 1
        history = history[-n_obs:]
        config = env.detect()
        advance.see(config)
    solved = config == goal
    return TaskRun(str(start), str(goal), solved, plan, advance.share(solved), steps,
                   time.monotonic() - t0)
