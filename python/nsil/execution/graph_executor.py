"""Plan and act (the paper's step 9): plan with the learned domain, run each grounded
operator's action steps with their learned policies until their termination fires, check
the operator's effect with the matcher, and replan from wherever the scene really is.

The executor works on the explored graph the domain was learned from: its nodes are the
known high-level states (with the pictures, or the detector's readings, a matcher compares
against), the learned instance gives each node's symbolic state, and each edge's grounding
says which node an operator should lead to.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

from nsil.asp.model import LearnedDomain, Schema
from nsil.envs.base import Config, Env
from nsil.errors import InputError
from nsil.execution.operators import OperatorRun
from nsil.execution.replanning import (
    Episode,
    OnMiss,
    Replanner,
    check_settings,
    check_skills,
)
from nsil.explore.matchers import DetectorMatcher, Matcher, Snapshot
from nsil.graph import Graph
from nsil.planning import Plan, shortest_plan
from nsil.skills.library import SkillLibrary

__all__ = ["Executor", "check_parts"]


def _parse_config(value: Any) -> Config | None:
    if isinstance(value, list):
        return Config.of(value)
    if isinstance(value, str) and value:
        return Config.of(tuple(m.split()) for m in re.findall(r"\(([^()]*)\)", value))
    return None


def check_parts(
    learned: LearnedDomain, library: SkillLibrary, graph: Graph, graph_index: int, max_plans: int
) -> None:
    """Raises :class:`nsil.errors.InputError` unless the domain, the skills and the graph
    belong together: the graph is the one instance ``graph_index`` was learned from, and
    every operator has its skill."""
    if not 0 <= graph_index < len(learned.instances):
        raise InputError(
            f"graph_index {graph_index}: the domain has {len(learned.instances)} instance(s)"
        )
    inst = learned.instances[graph_index]
    if len(inst.groundings) != graph.num_edges or set(inst.valuations) != set(graph.nodes):
        raise InputError(
            f"the graph ({graph.num_nodes} nodes, {graph.num_edges} edges) is not the one the "
            f"domain's instance {graph_index} was learned from ({len(inst.valuations)} states, "
            f"{len(inst.groundings)} transitions)"
        )
    unknown = sorted({e.label for e in graph.edges} - {a.label for a in learned.actions})
    if unknown:
        raise InputError(f"the graph's label {unknown[0]!r} has no action in the domain")
    check_skills(learned, library)
    check_settings(max_plans)


class Executor(Replanner[str, str]):
    """Acts tasks between nodes of the explored graph the domain was learned from."""

    def __init__(
        self,
        env: Env,
        learned: LearnedDomain,
        library: SkillLibrary,
        graph: Graph,
        *,
        matcher: Matcher | None = None,
        graph_index: int = 0,
        pictures: str | Path | None = None,
        max_plans: int = 4,
        seed: int = 0,
        probe: Callable[[], Any] | None = None,
        optimal_seconds: float = 5.0,
    ) -> None:
        """``matcher`` tells which node the scene shows (the detector's readings by
        default; pictures under ``pictures`` for a picture matcher). The other options are
        :class:`~nsil.execution.replanning.Replanner`'s."""
        check_parts(learned, library, graph, graph_index, max_plans)
        super().__init__(env, learned, library, max_plans=max_plans, seed=seed, probe=probe,
                         optimal_seconds=optimal_seconds)  # fmt: skip
        self.graph = graph
        self.matcher = matcher or DetectorMatcher()
        self.gi = graph_index
        base = Path(pictures) if pictures is not None else None
        self.nodes = list(graph.nodes)
        self.snapshots = []
        for n in self.nodes:
            attrs = graph.node_attrs(n)
            png = b""
            if base is not None and attrs.get("snapshot"):
                picture = base / str(attrs["snapshot"])
                try:
                    png = picture.read_bytes()
                except OSError as err:
                    raise InputError(
                        f"node {n}'s snapshot cannot be read: {err.strerror}", path=str(picture)
                    ) from None
            self.snapshots.append(Snapshot(png, _parse_config(attrs.get("detected"))))
        inst = learned.instances[graph_index]
        self.next: dict[tuple[str, str, tuple[str, ...]], str] = {}
        for k, e in enumerate(graph.edges):
            name = next(a.name.lower() for a in learned.actions if a.label == e.label)
            self.next[(e.source, name, tuple(inst.groundings[k]))] = e.target

    def where(self) -> str | None:
        """The known state the scene shows now (matched against every node)."""
        snap = Snapshot(self.env.snapshot(), self.env.detect())
        i = self.matcher.find(snap, self.snapshots)
        return self.nodes[i] if i is not None else None

    def observe(self) -> str | None:
        return self.where()

    def at_goal(self, state: str, goal: str) -> bool:
        return state == goal

    def plan(self, start: str, goal: str) -> Plan:
        """A plan in the learned domain from node ``start`` to node ``goal``: a shortest one
        if A* finds it within ``optimal_seconds``, else the FF search's. Raises
        :class:`nsil.errors.Unsolvable` when the goal cannot be reached."""
        problem = self.learned.problem_pddl(self.gi, init_node=start, goal_node=goal)
        return shortest_plan(self.learned.domain_pddl, problem, self.optimal_seconds)

    def predict(self, state: str, schema: Schema, args: tuple[str, ...]) -> str | None:
        return self.next.get((state, schema.name.lower(), args))

    def show(self, state: str | None) -> str | None:
        return state

    def no_plan(self, state: str, goal: str) -> str:
        # The scene is in a known state (so one of the learned domain's) without a path on.
        return f"no plan from {state} to {goal} in the learned domain"

    def solve(
        self,
        goal: str,
        start: str | None = None,
        on_operator: Callable[[OperatorRun], None] | None = None,
        on_miss: OnMiss | None = None,
    ) -> Episode:
        """Plans from the state the scene is in (or node ``start``) to node ``goal`` and
        acts, replanning after an operator that missed its effect, up to ``max_plans`` plans.
        ``on_operator`` hears of every operator run as it ends (for progress)."""
        for what, node in (("goal", goal), ("start", start)):
            if node is not None and node not in self.graph:
                raise InputError(f"the {what} {node!r} is not a node of the graph")
        return self.act(Episode(goal), goal, start, on_operator, on_miss)
