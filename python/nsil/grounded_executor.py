"""Plan and act on tasks posed from scenes, with any number of objects.

:class:`~nsil.executor.Executor` knows states only as nodes of an explored graph. This one
knows them as atoms grounded from the scene (:mod:`nsil.grounding`): the start is the scene
as it is, the goal a grounded goal scene (or atoms given directly), the planner gets a
problem over every object the scene has, and after each operator the scene is grounded
again and compared with what the operator's effects predict. A miss replans from the state
the scene is really in, up to ``max_plans`` plans.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Collection, Sequence
from dataclasses import dataclass, field
from itertools import product
from typing import Any

from nsil.asp.model import LearnedDomain, Schema
from nsil.envs.base import Env
from nsil.errors import InputError, Unsolvable
from nsil.executor import OperatorRun, run_operator
from nsil.grounding import Grounding, Layout, layout_of
from nsil.grounding.grounder import atom
from nsil.planning import Plan, shortest_plan
from nsil.skills.library import SkillLibrary


def _bound(args: tuple[int | str, ...], binding: Sequence[str]) -> list[str]:
    return [a if isinstance(a, str) else binding[a - 1] for a in args]


def successor(schema: Schema, binding: Sequence[str], state: frozenset[str]) -> frozenset[str]:
    """The state ``schema`` bound to ``binding`` leads to from ``state`` (adds win)."""
    deleted = {atom(p, _bound(a, binding)) for p, a in schema.delete}
    added = {atom(p, _bound(a, binding)) for p, a in schema.add}
    return frozenset((state - deleted) | added)


@dataclass
class SceneEpisode:
    """One task posed from scenes: did the scene reach the goal, the operators run, the
    plans made and why it ended."""

    success: bool = False
    operators: list[OperatorRun] = field(default_factory=list)
    plans: int = 0
    searches: list[str] = field(default_factory=list)
    lengths: list[int] = field(default_factory=list)
    """Each plan's length."""
    seconds: float = 0.0
    reason: str = ""
    misses: list[str] = field(default_factory=list)
    """Per missed operator: which atoms differed from its predicted effects."""


class GroundedExecutor:
    """Acts tasks posed as grounded atoms with a learned domain, its skills and a
    grounding (all learned on smaller instances, if so)."""

    def __init__(
        self,
        env: Env,
        learned: LearnedDomain,
        library: SkillLibrary,
        grounding: Grounding,
        *,
        max_plans: int = 4,
        seed: int = 0,
        optimal_seconds: float = 5.0,
        probe: Callable[[], Any] | None = None,
        check_skills: bool = True,
    ) -> None:
        """``check_skills=False`` lets a subclass act operators its own way (tests)."""
        missing = sorted({a.label for a in learned.actions} - set(library.skills))
        if missing and check_skills:
            raise InputError(f"the skills have no {missing[0]!r}")
        if max_plans < 1:
            raise InputError(f"max_plans must be at least 1, not {max_plans}")
        if not optimal_seconds >= 0:
            raise InputError(f"optimal_seconds must be 0 or more, not {optimal_seconds}")
        self.env, self.learned, self.library, self.grounding = env, learned, library, grounding
        self.max_plans, self.seed, self.probe = max_plans, seed, probe
        self.optimal_seconds = optimal_seconds
        self.layout: Layout = layout_of(env)
        self.objects = list(env.entities)
        self.schemas = {a.name.lower(): a for a in learned.actions}

    def state(self) -> frozenset[str]:
        """The atoms the scene shows now."""
        return self.grounding.atoms(self.layout.scene(self.env.observation()), self.objects)

    def fluent(self, state: Collection[str]) -> frozenset[str]:
        """The atoms of ``state`` whose predicate is not static."""
        static = {p.name for p in self.learned.predicates if p.static}
        return frozenset(a for a in state if a[1:].split()[0] not in static)

    def plan(self, start: frozenset[str], goal: frozenset[str]) -> Plan:
        """A plan from ``start`` to exactly the fluent atoms of ``goal`` (every other fluent
        atom false), shortest if found within ``optimal_seconds``."""
        fluent_goal = self.fluent(goal)
        possible = {
            atom(p.name, t)
            for p in self.learned.predicates
            if not p.static
            for t in product(self.objects, repeat=p.arity)
        }
        problem = self.learned.problem_from_atoms(
            self.objects, sorted(start), sorted(fluent_goal),
            absent=sorted(possible - fluent_goal),
        )
        return shortest_plan(self.learned.domain_pddl, problem, self.optimal_seconds)

    def run_operator(self, name: str, args: tuple[str, ...]) -> OperatorRun:
        return run_operator(
            self.env, self.library, self.schemas[name.lower()], args, seed=self.seed,
            probe=self.probe,
        )

    def solve(
        self,
        goal: frozenset[str],
        on_operator: Callable[[OperatorRun], None] | None = None,
        on_miss: Callable[[str, tuple[str, ...], Any], bool] | None = None,
    ) -> SceneEpisode:
        """Acts until the scene grounds to ``goal``'s fluent atoms exactly, replanning from
        the grounded state after an operator whose effects did not show.
        ``on_miss(label, args, state)`` hears of such an operator with the simulator state
        from before it (where an expert can show it again); if it returns True the episode
        ends there."""
        t0 = time.monotonic()
        ep = SceneEpisode()
        target = self.fluent(goal)
        current = self.state()
        while ep.plans < self.max_plans:
            if self.fluent(current) == target:
                ep.success = True
                break
            ep.plans += 1
            try:
                steps = self.plan(current, goal)
            except Unsolvable:
                ep.reason = "no plan from the grounded state to the goal in the learned domain"
                break
            ep.searches.append(steps.search)
            ep.lengths.append(len(steps))
            for action in steps:
                schema = self.schemas[action.name.lower()]
                expected = successor(schema, action.args, current)
                before = self.env.state() if on_miss is not None else None
                op = self.run_operator(action.name, tuple(action.args))
                current = self.state()
                op.expected = " ".join(sorted(self.fluent(expected)))
                op.reached = " ".join(sorted(self.fluent(current)))
                ep.operators.append(op)
                if on_operator is not None:
                    on_operator(op)
                if not op.success:
                    wrong = sorted(self.fluent(expected) ^ self.fluent(current))
                    ep.misses.append(f"{action.name}({', '.join(action.args)}): {' '.join(wrong)}")
                    if on_miss is not None and on_miss(schema.label, tuple(action.args), before):
                        ep.reason = "ended where an operator missed (an expert showed it)"
                        ep.seconds = time.monotonic() - t0
                        return ep
                    break
            else:
                ep.success = self.fluent(current) == target
                if not ep.success:
                    ep.reason = "the plan ended elsewhere"
                break
        else:
            ep.reason = f"no success within {self.max_plans} plans"
        ep.seconds = time.monotonic() - t0
        return ep
