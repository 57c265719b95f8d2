"""Plan, act, check, replan: the loop both executors share (the paper's step 9).

An executor plans from the state the scene is in to the goal with the learned domain, acts
each operator of the plan with its learned skill, and compares the state the scene shows
afterwards with the one the operator should have led to. A miss ends that plan; the next one
starts from wherever the scene really is, up to ``max_plans`` plans. What a *state* is, how
the scene is read and what an operator predicts differ between the two executors
(:class:`~nsil.execution.Executor`: nodes of an explored graph;
:class:`~nsil.execution.GroundedExecutor`: atoms grounded from the scene), so those are the
hooks a subclass fills in.
"""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Generic, TypeVar

from nsil.asp.model import LearnedDomain, Schema
from nsil.envs.base import Env
from nsil.errors import InputError, Unsolvable
from nsil.execution.operators import OperatorRun, run_operator
from nsil.planning import Plan
from nsil.skills.library import SkillLibrary

__all__ = ["Episode", "OnMiss", "Replanner", "check_settings", "check_skills"]

S = TypeVar("S")
"""How an executor knows a state (a graph node's name, a set of grounded atoms)."""
G = TypeVar("G")
"""How it is given a goal."""

OnMiss = Callable[[str, tuple[str, ...], Any], "str | None"]
"""``on_miss(label, args, before)``: hears of an operator that missed its effect, with the
simulator state from before it (where an expert can show it again). A reason ends the
episode there; None replans."""


@dataclass
class Episode:
    """One task acted: did the scene reach the goal, the operators run, the plans made and
    why it ended."""

    goal: str
    success: bool = False
    operators: list[OperatorRun] = field(default_factory=list)
    plans: int = 0
    searches: list[str] = field(default_factory=list)
    """Which search found each plan: ``"astar"`` (shortest) or the FF search's stage."""
    lengths: list[int] = field(default_factory=list)
    """Each plan's length."""
    seconds: float = 0.0
    reason: str = ""
    misses: list[str] = field(default_factory=list)
    """Per missed operator: what the scene showed instead of its predicted effects."""

    @property
    def failed_step(self) -> str | None:
        """The first operator that missed its effect, and where the scene ended up (which
        action step is to blame needs a look at the steps' lengths: ``op.steps``)."""
        return next((_missed(op) for op in self.operators if not op.success), None)


def _missed(op: OperatorRun) -> str:
    return (
        f"{op.label}({', '.join(op.args)}) reached "
        f"{op.reached or 'no known state'}, not {op.expected}"
    )


def check_settings(max_plans: int, optimal_seconds: float = 0.0) -> None:
    """Raises :class:`~nsil.errors.InputError` for a plan budget or an optimal-search time
    an executor cannot use (the default time, 0, is always valid)."""
    if max_plans < 1:
        raise InputError(f"max_plans must be at least 1, not {max_plans}")
    if not optimal_seconds >= 0:
        raise InputError(f"optimal_seconds must be 0 or more, not {optimal_seconds}")


def check_skills(learned: LearnedDomain, library: SkillLibrary) -> None:
    """Raises :class:`~nsil.errors.InputError` unless every operator has its skill."""
    missing = sorted({a.label for a in learned.actions} - set(library.skills))
    if missing:
        raise InputError(
            f"the skills have no {missing[0]!r} (they have {', '.join(library.skills) or 'none'})"
        )


class Replanner(ABC, Generic[S, G]):
    """The shared half of an executor: the parts, the operators' runs and the loop."""

    def __init__(
        self,
        env: Env,
        learned: LearnedDomain,
        library: SkillLibrary,
        *,
        max_plans: int,
        seed: int,
        probe: Callable[[], Any] | None,
        optimal_seconds: float,
    ) -> None:
        """``probe``: called after every action step, its answer kept in the operator's
        run (an evaluation hook, e.g. the environment's detector, to tell which step of a
        failed operator went wrong; the executor itself never reads it).

        ``optimal_seconds``: how long each plan may take to be a shortest one (A*), since
        every extra operator is another chance for a skill to miss; past it, or with 0, the
        FF search plans (fast, not always shortest)."""
        check_settings(max_plans, optimal_seconds)
        self.env, self.learned, self.library = env, learned, library
        self.max_plans, self.seed, self.probe = max_plans, seed, probe
        self.optimal_seconds = optimal_seconds
        self.schemas = {a.name.lower(): a for a in learned.actions}
        self.pictures = False
        """Keep a snapshot of the scene before and after every operator (its run's
        ``pictures``)."""

    def run_operator(self, name: str, args: tuple[str, ...]) -> OperatorRun:
        """Runs one grounded operator's action steps in the environment."""
        return run_operator(
            self.env,
            self.library,
            self.schemas[name.lower()],
            args,
            seed=self.seed,
            probe=self.probe,
        )

    @abstractmethod
    def observe(self) -> S | None:
        """The state the scene shows now (None: no state the executor knows)."""

    @abstractmethod
    def at_goal(self, state: S, goal: G) -> bool:
        """Whether ``state`` is the goal."""

    @abstractmethod
    def plan(self, start: S, goal: G) -> Plan:
        """A plan from ``start`` to ``goal``; :class:`~nsil.errors.Unsolvable` if none."""

    @abstractmethod
    def predict(self, state: S, schema: Schema, args: tuple[str, ...]) -> S | None:
        """The state ``schema`` bound to ``args`` should lead to from ``state``."""

    @abstractmethod
    def show(self, state: S | None) -> str | None:
        """``state`` as an operator's run records it."""

    @abstractmethod
    def no_plan(self, state: S, goal: G) -> str:
        """Why an episode ended where the learned domain has no plan."""

    def miss(self, op: OperatorRun, expected: S | None, reached: S | None) -> str:
        """What a missed operator left different from its prediction."""
        return _missed(op)

    def act(
        self,
        episode: Episode,
        goal: G,
        start: S | None = None,
        on_operator: Callable[[OperatorRun], None] | None = None,
        on_miss: OnMiss | None = None,
    ) -> Episode:
        """Plans from ``start`` (else the state the scene shows) to ``goal`` and acts,
        replanning after an operator that missed its effect, up to ``max_plans`` plans.
        ``on_operator`` hears of every operator run as it ends (for progress)."""
        t0 = time.monotonic()
        ep = episode
        current = start if start is not None else self.observe()
        while ep.plans < self.max_plans:
            if current is None:
                ep.reason = "the scene matches no known state"
                break
            if self.at_goal(current, goal):
                ep.success = True
                break
            ep.plans += 1
            try:
                steps = self.plan(current, goal)
            except Unsolvable:
                # A missed operator can leave the scene in a state the goal cannot be
                # reached from in the learned domain.
                ep.reason = self.no_plan(current, goal)
                break
            ep.searches.append(steps.search)
            ep.lengths.append(len(steps))
            for action in steps:
                assert current is not None  # a miss ends the plan below
                schema = self.schemas[action.name.lower()]
                args = tuple(action.args)
                expected = self.predict(current, schema, args)
                before = self.env.state() if on_miss is not None else None
                first = self.env.snapshot() if self.pictures else None
                op = self.run_operator(action.name, args)
                if first is not None:
                    op.pictures = (first, self.env.snapshot())
                current = self.observe()
                op.expected = self.show(expected) or ""
                op.reached = self.show(current)
                ep.operators.append(op)
                if on_operator is not None:
                    on_operator(op)
                if not op.success:
                    ep.misses.append(self.miss(op, expected, current))
                    if on_miss is not None:
                        reason = on_miss(schema.label, args, before)
                        if reason is not None:
                            ep.reason = reason
                            ep.seconds = time.monotonic() - t0
                            return ep
                    break
            else:
                ep.success = current is not None and self.at_goal(current, goal)
                if not ep.success:
                    ep.reason = "the plan ended elsewhere"
                break
        else:
            ep.reason = f"no success within {self.max_plans} plans"
        ep.seconds = time.monotonic() - t0
        return ep
