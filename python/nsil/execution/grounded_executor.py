"""Plan and act on tasks posed from scenes, with any number of objects.

:class:`~nsil.execution.Executor` knows states only as nodes of an explored graph. This one
knows them as atoms grounded from the scene (:mod:`nsil.grounding`): the start is the scene
as it is, the goal a grounded goal scene (or atoms given directly), the planner gets a
problem over every object the scene has, and after each operator the scene is grounded
again and compared with what the operator's effects predict. A miss replans from the state
the scene is really in, up to ``max_plans`` plans.
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Sequence
from itertools import product
from typing import Any

from nsil.asp.model import LearnedDomain, Schema
from nsil.envs.base import Env
from nsil.execution.operators import OperatorRun
from nsil.execution.replanning import Episode, OnMiss, Replanner
from nsil.execution.replanning import check_skills as check_all_skills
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


State = frozenset[str]
"""A state as grounded atoms, e.g. ``(p1 disk1 disk2)``."""


class GroundedExecutor(Replanner[State, State]):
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
        """``check_skills=False`` lets a subclass act operators its own way (tests). The
        other options are :class:`~nsil.execution.replanning.Replanner`'s."""
        if check_skills:
            check_all_skills(learned, library)
        super().__init__(env, learned, library, max_plans=max_plans, seed=seed, probe=probe,
                         optimal_seconds=optimal_seconds)  # fmt: skip
        self.grounding = grounding
        self.layout: Layout = layout_of(env)
        self.objects = list(env.entities)

    def state(self) -> State:
        """The atoms the scene shows now."""
        return self.grounding.atoms(self.layout.scene(self.env.observation()), self.objects)

    def fluent(self, state: Collection[str]) -> State:
        """The atoms of ``state`` whose predicate is not static."""
        static = {p.name for p in self.learned.predicates if p.static}
        return frozenset(a for a in state if a[1:].split()[0] not in static)

    def observe(self) -> State:
        return self.state()

    def at_goal(self, state: State, goal: State) -> bool:
        return self.fluent(state) == self.fluent(goal)

    def plan(self, start: State, goal: State) -> Plan:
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
            self.objects,
            sorted(start),
            sorted(fluent_goal),
            absent=sorted(possible - fluent_goal),
        )
        return shortest_plan(self.learned.domain_pddl, problem, self.optimal_seconds)

    def predict(self, state: State, schema: Schema, args: tuple[str, ...]) -> State:
        return successor(schema, args, state)

    def show(self, state: State | None) -> str | None:
        return None if state is None else " ".join(sorted(self.fluent(state)))

    def no_plan(self, state: State, goal: State) -> str:
        return "no plan from the grounded state to the goal in the learned domain"

    def miss(self, op: OperatorRun, expected: State | None, reached: State | None) -> str:
        wrong = sorted(self.fluent(expected or frozenset()) ^ self.fluent(reached or frozenset()))
        return f"{op.label}({', '.join(op.args)}): {' '.join(wrong)}"

    def solve(
        self,
        goal: State,
        on_operator: Callable[[OperatorRun], None] | None = None,
        on_miss: OnMiss | None = None,
    ) -> Episode:
        """Acts until the scene grounds to ``goal``'s fluent atoms exactly, replanning from
        the grounded state after an operator whose effects did not show (``on_miss``:
        :data:`~nsil.execution.replanning.OnMiss`)."""
        return self.act(Episode(self.show(goal) or ""), goal, None, on_operator, on_miss)
