"""Full-task demonstrations for the end-to-end baselines (issue 20, the paper's IL and H-IL):
the scripted demonstrators chained along a shortest sequence of skills from a start to a
goal configuration, recorded as one continuous trajectory with where each operation starts
and ends. N-S keeps learning from skill demonstrations; these are what the baselines get.

The shortest sequence comes from the environment's own transition model (``Env.skills`` and
``Env.expected``, the model the reference domains' state graphs are built from) by
breadth-first search, so it is optimal in operations, as the paper's demonstrations were.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterator, Mapping
from typing import Any

import numpy as np

from nsil.demos import MAX_STEPS, Demo, Noise, demonstrate
from nsil.envs.base import Config, Env, Skill

__all__ = ["TASK", "demonstrate_task", "reachable", "shortest_skills", "task_configs", "tasks"]

TASK = "TASK"
"""The label of a full-task demonstration (no skill is called that)."""


def shortest_skills(env: Env, start: Config, goal: Config, limit: int = 200_000) -> list[Skill]:
    """A shortest sequence of ``env``'s skills from ``start`` to ``goal``; ``ValueError``
    when none is found among ``limit`` configurations."""
    if start == goal:
        return []
    back: dict[Config, tuple[Config, Skill] | None] = {start: None}
    todo = deque([start])
    while todo:
        here = todo.popleft()
        for skill in env.skills(here):
            there = env.expected(here, skill)
            if there in back:
                continue
            back[there] = (here, skill)
            if there == goal:
                path: list[Skill] = []
                at: Config = there
                while (step := back[at]) is not None:
                    at, done = step
                    path.append(done)
                return path[::-1]
            if len(back) >= limit:
                raise ValueError(f"no plan within {limit} configurations")
            todo.append(there)
    raise ValueError(f"{goal} cannot be reached from {start}")


def reachable(env: Env, start: Config, limit: int = 200_000) -> list[Config]:
    """Every configuration ``env``'s skills reach from ``start`` (``start`` first, then in
    breadth-first order); ``ValueError`` past ``limit``."""
    seen = {start: None}
    todo = deque([start])
    while todo:
        here = todo.popleft()
        for skill in env.skills(here):
            there = env.expected(here, skill)
            if there not in seen:
                if len(seen) >= limit:
                    raise ValueError(f"more than {limit} reachable configurations")
                seen[there] = None
                todo.append(there)
    return list(seen)


def task_configs(
    env: Env,
    kind: str,
    rng: np.random.Generator,
    options: Mapping[str, Any] | None = None,
) -> tuple[Config, Config]:
    """A task's start and goal: the environment's tower task (``"tower"``; ``options``:
    the scene's, e.g. its disks and pegs) or, as the evaluation draws its tasks
    (``"random"``), a start among the configurations reachable from the initial one that
    lead somewhere else, and a goal among those it leads to (stack's moves cannot be undone:
    not every configuration reaches every other)."""
    if kind == "tower":
        from nsil.envs.goals import tower_task

        return tower_task(env.name, options)
    if kind != "random":
        raise ValueError(f"kind must be tower or random, not {kind!r}")
    onward = {c: reachable(env, c)[1:] for c in reachable(env, env.initial_config())}
    starts = [c for c, there in onward.items() if there]
    if not starts:
        raise ValueError(f"{env.name}: no configuration leads to another, no random task")
    start = starts[int(rng.integers(len(starts)))]
    return start, onward[start][int(rng.integers(len(onward[start])))]


def demonstrate_task(
    env: Env,
    start: Config,
    goal: Config,
    *,
    seed: int = 0,
    noise: Noise | None = None,
    snapshots: bool = False,
) -> Demo:
    """The scene reset into ``start``, then each skill of a shortest sequence to ``goal``
    shown by the scripted demonstrator from where the one before left it (no reset between
    them). The result is one :class:`~nsil.demos.Demo` labelled :data:`TASK` whose
    ``operations`` say which actions each skill took; it stops at the first skill that
    misses its configuration (then ``success`` is false: the end is not the goal)."""
    skills = shortest_skills(env, start, goal)
    seeds = np.random.SeedSequence(seed).generate_state(max(1, len(skills)), np.uint32)
    env.reset(start)
    start_png = env.snapshot() if snapshots else b""
    parts: list[Demo] = []
    for skill, s in zip(skills, seeds, strict=False):
        part = demonstrate(env, skill, seed=int(s), noise=noise, snapshots=False,
                           max_steps=MAX_STEPS)
        parts.append(part)
        if not part.success:
            break
    end_png = env.snapshot() if snapshots else b""
    return _joined(env, start, goal, seed, noise or Noise(), parts, (start_png, end_png))


def _joined(
    env: Env, start: Config, goal: Config, seed: int, noise: Noise, parts: list[Demo],
    pictures: tuple[bytes, bytes],
) -> Demo:
    obs = env.observation() if not parts else None
    rows: dict[str, list[Any]] = {}
    operations: list[tuple[Skill, int, int]] = []
    actions: list[Any] = []
    phases: list[str] = []
    for k, part in enumerate(parts):
        for key, v in part.obs.items():  # a part's first row is the one before's last
            rows.setdefault(key, []).append(v if k == 0 else v[1:])
        t = sum(len(a) for a in actions)
        operations.append((part.skill, t, t + part.steps))
        actions.append(part.actions)
        phases += part.phases
    if obs is not None:
        rows = {key: [np.asarray(v)[None]] for key, v in obs.items()}
    return Demo(
        env=env.name,
        skill=Skill(TASK, ()),
        obs={key: np.concatenate(v) for key, v in rows.items()},
        actions=(np.concatenate(actions) if actions
                 else np.zeros((0, env.actions.dim), np.float32)),
        phases=phases,
        start=start,
        end=env.detect(),
        expected=goal,
        seed=seed,
        noise=noise,
        start_png=pictures[0],
        end_png=pictures[1],
        start_state=parts[0].start_state if parts else env.state(),
        end_state=env.state(),
        operations=operations,
    )


def tasks(
    env: Env,
    count: int,
    seed: int,
    kinds: tuple[str, ...] = ("tower", "random"),
    options: Mapping[str, Any] | None = None,
) -> Iterator[tuple[str, Config, Config, int]]:
    """``count`` tasks (kind, start, goal, demonstration seed), the kinds in turn, each
    drawn from ``seed`` and its index alone."""
    for i, child in enumerate(np.random.SeedSequence(seed).spawn(count)):
        layout, task, demo = (int(x) for x in child.generate_state(3, np.uint32))
        kind = kinds[i % len(kinds)]
        start, goal = task_configs(env, kind, np.random.default_rng(task), options)
        env.rng = np.random.default_rng(layout)
        yield kind, start, goal, demo
