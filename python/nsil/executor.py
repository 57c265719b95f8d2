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
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from nsil.actions import ACTION_DIM, ROTATION
from nsil.asp.model import LearnedDomain, Schema
from nsil.envs.base import Config, Env
from nsil.errors import InputError, Unsolvable
from nsil.explore.matchers import DetectorMatcher, Matcher, Snapshot
from nsil.graph import Graph
from nsil.planning import Plan, shortest_plan
from nsil.skills.library import SkillLibrary, TrainedStep
from nsil.skills.oracle import View
from nsil.skills.steps import full_action


@dataclass
class OperatorRun:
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
    """The node the scene matched afterwards (None: no known state)."""

    @property
    def success(self) -> bool:
        return self.reached == self.expected


@dataclass
class Episode:
    goal: str
    success: bool = False
    operators: list[OperatorRun] = field(default_factory=list)
    plans: int = 0
    searches: list[str] = field(default_factory=list)
    """Which search found each plan: ``"astar"`` (shortest) or the FF search's stage."""
    seconds: float = 0.0
    reason: str = ""

    @property
    def failed_step(self) -> str | None:
        """The first operator that missed its effect, and where the scene ended up (which
        action step is to blame needs a look at the steps' lengths: ``op.steps``)."""
        for op in self.operators:
            if not op.success:
                return (
                    f"{op.label}({', '.join(op.args)}) reached "
                    f"{op.reached or 'no known state'}, not {op.expected}"
                )
        return None


def _parse_config(value: Any) -> Config | None:
    if isinstance(value, list):
        return Config.of(value)
    if isinstance(value, str) and value:
        return Config.of(tuple(m.split()) for m in re.findall(r"\(([^()]*)\)", value))
    return None


def run_step(
    env: Env, view: View, step: TrainedStep, *, seed: int = 0, action_dim: int = ACTION_DIM
) -> tuple[int, bool]:
    """Runs one learned action step from the scene as it is: the policy's action chunks
    (held dimensions at their values), observed through ``view``, until the step's
    termination fires or its step limit. Returns the control steps taken and whether the
    limit ended the step."""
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
            action = full_action(step.held, step.free, free, action_dim)
            if step.attitude is not None:  # hold the hand's orientation, not its command
                action[list(ROTATION)] = step.attitude.command(obs["eef_quat"])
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
        taken, limited = run_step(env, view, step, seed=seed, action_dim=library.action_dim)
        run.steps.append(taken)
        run.limited.append(limited)
        if probe is not None:
            run.probes.append(probe())
    return run


def _check_parts(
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
    labels = {a.label for a in learned.actions}
    unknown = sorted({e.label for e in graph.edges} - labels)
    if unknown:
        raise InputError(f"the graph's label {unknown[0]!r} has no action in the domain")
    missing = sorted(labels - set(library.skills))
    if missing:
        raise InputError(
            f"the skills have no {missing[0]!r} (they have {', '.join(library.skills) or 'none'})"
        )
    if max_plans < 1:
        raise InputError(f"max_plans must be at least 1, not {max_plans}")


class Executor:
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
        """``probe``: called after every action step, its answer kept in the operator's
        run (an evaluation hook, e.g. the environment's detector, to tell which step of a
        failed operator went wrong; the executor itself never reads it).

        ``optimal_seconds``: how long each plan may take to be a shortest one (A*), since
        every extra operator is another chance for a skill to miss; past it, or with 0, the
        FF search plans (fast, not always shortest)."""
        self.env, self.learned, self.library, self.graph = env, learned, library, graph
        self.matcher = matcher or DetectorMatcher()
        self.gi = graph_index
        self.max_plans = max_plans
        self.seed = seed
        self.probe = probe
        if not optimal_seconds >= 0:
            raise InputError(f"optimal_seconds must be 0 or more, not {optimal_seconds}")
        self.optimal_seconds = optimal_seconds
        _check_parts(learned, library, graph, graph_index, max_plans)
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
        by_name = {a.name.lower(): a for a in learned.actions}
        self.schemas = by_name
        self.next: dict[tuple[str, str, tuple[str, ...]], str] = {}
        for k, e in enumerate(graph.edges):
            name = next(a.name.lower() for a in learned.actions if a.label == e.label)
            self.next[(e.source, name, tuple(inst.groundings[k]))] = e.target

    def where(self) -> str | None:
        """The known state the scene shows now (matched against every node)."""
        snap = Snapshot(self.env.snapshot(), self.env.detect())
        i = self.matcher.find(snap, self.snapshots)
        return self.nodes[i] if i is not None else None

    def plan(self, start: str, goal: str) -> Plan:
        """A plan in the learned domain from node ``start`` to node ``goal``: a shortest one
        if A* finds it within ``optimal_seconds``, else the FF search's. Raises
        :class:`nsil.errors.Unsolvable` when the goal cannot be reached."""
        problem = self.learned.problem_pddl(self.gi, init_node=start, goal_node=goal)
        return shortest_plan(self.learned.domain_pddl, problem, self.optimal_seconds)

    def run_operator(self, name: str, args: tuple[str, ...]) -> OperatorRun:
        """Runs one grounded operator's action steps in the environment."""
        return run_operator(
            self.env, self.library, self.schemas[name.lower()], args, seed=self.seed,
            probe=self.probe,
        )

    def solve(
        self,
        goal: str,
        start: str | None = None,
        on_operator: Callable[[OperatorRun], None] | None = None,
    ) -> Episode:
        """Plans from the state the scene is in (or ``start``) to node ``goal`` and acts,
        replanning after an operator that missed its effect, up to ``max_plans`` plans.
        ``on_operator`` hears of every operator run as it ends (for progress)."""
        for what, node in (("goal", goal), ("start", start)):
            if node is not None and node not in self.graph:
                raise InputError(f"the {what} {node!r} is not a node of the graph")
        t0 = time.monotonic()
        ep = Episode(goal)
        current = start or self.where()
        while ep.plans < self.max_plans:
            if current is None:
                ep.reason = "the scene matches no known state"
                break
            if current == goal:
                ep.success = True
                break
            ep.plans += 1
            try:
                steps = self.plan(current, goal)
            except Unsolvable:
                # A missed operator can leave the scene in a known state the goal cannot be
                # reached from (in the explored graph, so in the learned domain).
                ep.reason = f"no plan from {current} to {goal} in the learned domain"
                break
            ep.searches.append(steps.search)
            for action in steps:
                assert current is not None  # a miss ends the plan below
                expected = self.next.get((current, action.name.lower(), tuple(action.args)))
                op = self.run_operator(action.name, tuple(action.args))
                op.expected = expected or ""
                op.reached = self.where()
                ep.operators.append(op)
                if on_operator is not None:
                    on_operator(op)
                current = op.reached
                if not op.success:
                    break
            else:
                ep.success = current == goal
                if not ep.success:
                    ep.reason = "the plan ended elsewhere"
                break
        else:
            ep.reason = f"no success within {self.max_plans} plans"
        ep.seconds = time.monotonic() - t0
        return ep
