"""Acting one grounded operator: its learned action steps in turn, each policy run through
its view of the operator's objects until the step's termination fires or its step limit."""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from nsil.actions import PANDA, ActionLayout
from nsil.asp.model import Schema
from nsil.envs.base import Env
from nsil.skills.library import SkillLibrary, TrainedStep
from nsil.skills.oracle import View
from nsil.skills.steps import full_action

__all__ = ["OperatorRun", "run_operator", "run_step"]


@dataclass
class OperatorRun:
    """One operator as it was acted: the control steps of each action step and the state
    the scene was in afterwards, beside the state the operator should have led to."""

    label: str
    args: tuple[str, ...]
    steps: list[int] = field(default_factory=list)
    """Control steps spent in each action step."""
    limited: list[bool] = field(default_factory=list)
    """Per action step: it ran to its step limit (its termination never fired)."""
    probes: list[Any] = field(default_factory=list)
    """Per action step: what the executor's ``probe`` read when it ended (evaluation)."""
    expected: str = ""
    reached: str | None = None
    """The state the scene showed afterwards (None: no known state)."""
    pictures: tuple[bytes, bytes] | None = None
    """PNG snapshots of the scene before and after, where the executor was asked for them
    (``pictures``): what a person looks at to see how an operator missed."""

    @property
    def success(self) -> bool:
        return self.reached == self.expected


def run_step(
    env: Env,
    view: View,
    step: TrainedStep,
    *,
    seed: int = 0,
    layout: ActionLayout = PANDA,
) -> tuple[int, bool]:
    """Runs one learned action step from the scene as it is: the policy's action chunks
    (held dimensions at their values, laid out as ``layout``, the skills' own, says),
    observed through ``view``, until the step's termination fires or its step limit.
    Returns the control steps taken and whether the limit ended the step."""
    from nsil.policy import Stopper

    stop = Stopper(step.stop)
    n_obs = step.policy.cfg.n_obs if step.policy is not None else 1
    history: deque[Any] = deque(maxlen=n_obs)
    obs = env.observation()
    x = view(obs)
    history.append(x)
    taken, done = 0, stop(x)
    while not done:
        if step.policy is not None:
            chunk = step.policy.act(np.stack(history), seed=seed + taken)
        else:
            chunk = np.zeros((1, 0))
        for free in chunk:
            action = full_action(step.held, step.free, free, layout.dim)
            if step.attitude is not None:  # hold the hand's orientation, not its command
                action[list(layout.rotation)] = step.attitude.command(obs["eef_quat"])
            env.step(action)
            taken += 1
            obs = env.observation()
            x = view(obs)
            history.append(x)
            done = stop(x)
            if done:
                break
    return taken, stop.limited


def run_operator(
    env: Env,
    library: SkillLibrary,
    schema: Schema,
    args: tuple[str, ...],
    *,
    seed: int = 0,
    probe: Callable[[], Any] | None = None,
) -> OperatorRun:
    """Runs the learned skill of ``schema`` bound to ``args``: each action step in turn, seen
    through its view of those objects, until its termination or its step limit."""
    skill = library.skills[schema.label]
    run = OperatorRun(schema.label, args)
    for step in skill.steps:
        view = step.view(schema, args, env.obs_keys)
        taken, limited = run_step(env, view, step, seed=seed, layout=library.actions)
        run.steps.append(taken)
        run.limited.append(limited)
        if probe is not None:
            run.probes.append(probe())
    return run
