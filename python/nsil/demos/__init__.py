"""Scripted demonstrators: hand-coded skills with the paper's action noise, the stand-in for
the person who demonstrates. :func:`demonstrate` runs one skill and records everything a
dataset keeps."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from nsil.demos.noise import NO_NOISE, Noise
from nsil.envs.base import Config, Env, Skill

__all__ = ["MAX_STEPS", "NO_NOISE", "Demo", "Noise", "demonstrate", "least_shown", "next_task"]

MAX_STEPS = 300
"""The paper's longest demonstration."""


@dataclass
class Demo:
    """One demonstration: observations before each action and after the last one
    (``T + 1`` rows per key), the ``T`` actions, and the scripted phase of each action
    (evaluation only)."""

    env: str
    skill: Skill
    obs: dict[str, NDArray[Any]]
    actions: NDArray[Any]
    phases: list[str]
    start: Config
    end: Config
    expected: Config
    seed: int
    noise: Noise
    start_png: bytes = b""
    end_png: bytes = b""
    start_state: NDArray[Any] = field(default_factory=lambda: np.zeros(0))
    end_state: NDArray[Any] = field(default_factory=lambda: np.zeros(0))
    operations: list[tuple[Skill, int, int]] = field(default_factory=list)
    """A full-task demonstration's operations (:mod:`nsil.baselines.full_task`): each skill
    and the range of actions ``[start, end)`` it took; empty for one skill's."""

    @property
    def success(self) -> bool:
        """Whether the skill reached the configuration it was meant to reach."""
        return self.end == self.expected

    @property
    def steps(self) -> int:
        return len(self.actions)


def controller(env: Env, skill: Skill, noise: Noise = NO_NOISE) -> Any:
    """The scripted controller for ``skill`` in ``env`` (``noise``: its lining-up error)."""
    from nsil.envs.forklift import PalletStorageEnv

    if isinstance(env, PalletStorageEnv):
        from nsil.demos.drive import scripted

        return scripted(env, skill)
    if skill.label == "MOVE":
        from nsil.demos.pick_place import PickPlace

        obj, target = env.pick_place_targets(skill)  # type: ignore[attr-defined]
        return PickPlace(env, obj, target, miss=noise.miss)
    if skill.label in ("TURNON", "TURNOFF") and hasattr(env, "button_top"):
        from nsil.demos.press import PressButton

        return PressButton(env, "button")
    if skill.label == "WAIT" and hasattr(env, "awaited"):
        from nsil.demos.wait import Wait

        return Wait(env, env.awaited(skill))
    raise ValueError(f"{env.name} has no scripted skill {skill.label!r}")


def least_shown(options: list[Skill], shown: Counter[str], rng: np.random.Generator) -> Skill:
    """Of ``options``, a skill whose manipulated object (its first entity) has been
    demonstrated least so far (``shown``: demonstrations per object), ties at random."""
    if not options:
        raise ValueError("no skill to choose from")
    fewest = min(shown[o.entities[0]] for o in options)
    ties = [o for o in options if shown[o.entities[0]] == fewest]
    return ties[int(rng.integers(len(ties)))]


def next_task(
    env: Env, label: str, shown: Counter[str], rng: np.random.Generator, tries: int = 500
) -> tuple[Config, Skill]:
    """A configuration and a skill of ``label`` in it for the next demonstration, spread
    over the objects: the skill moves an object demonstrated least so far (``shown``) when
    some random configuration offers one. Drawn uniformly from the legal moves, a few
    demonstrations would mostly show the object with the most legal moves (Hanoi's
    smallest disk can always move, and to more places), and the policies would never see
    the others grasped. Raises ``ValueError`` when no configuration offers the skill."""
    best: tuple[int, Config, Skill] | None = None
    for _ in range(tries):
        config = env.random_config()
        options = [s for s in env.skills(config) if s.label == label]
        if not options:
            continue
        skill = least_shown(options, shown, rng)
        count = shown[skill.entities[0]]
        if best is None or count < best[0]:
            best = (count, config, skill)
        if count == 0:
            break
    if best is None:
        raise ValueError(f"{env.name}: no configuration in {tries} offers a {label} skill")
    return best[1], best[2]


def demonstrate(
    env: Env,
    skill: Skill,
    *,
    seed: int = 0,
    noise: Noise | None = None,
    start: Config | None = None,
    state: NDArray[Any] | None = None,
    snapshots: bool = True,
    max_steps: int = MAX_STEPS,
) -> Demo:
    """Runs ``skill`` once: from ``state`` (a saved simulator state), else after a reset
    into ``start`` (default: the current configuration is kept as it is)."""
    noise = noise if noise is not None else Noise()
    rng = np.random.default_rng(seed)
    env.rng = np.random.default_rng(seed + 1_000_003)
    if state is not None:
        obs = env.restore(state)
    elif start is not None:
        obs = env.reset(start)
    else:
        obs = env.observation()
    config = env.detect()
    expected = env.expected(config, skill)
    start_png = env.snapshot() if snapshots else b""
    start_state = env.state()
    rows: dict[str, list[NDArray[Any]]] = {k: [v] for k, v in obs.items()}
    actions: list[NDArray[Any]] = []
    phases: list[str] = []
    for command, phase in controller(env, skill, noise).run(obs):
        if len(actions) >= max_steps:
            break
        action = noise.apply(command, rng)
        obs = env.step(action)
        actions.append(action)
        phases.append(phase)
        for k, v in obs.items():
            rows[k].append(v)
    return Demo(
        env=env.name,
        skill=skill,
        obs={k: np.stack(v) for k, v in rows.items()},
        actions=np.array(actions, dtype=np.float32).reshape(-1, env.actions.dim),
        phases=phases,
        start=config,
        end=env.detect(),
        expected=expected,
        seed=seed,
        noise=noise,
        start_png=start_png,
        end_png=env.snapshot() if snapshots else b"",
        start_state=start_state,
        end_state=env.state(),
    )
