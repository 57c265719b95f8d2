"""The executor's replanning in robosuite (Hanoi, 2 disks): an operator made to miss is
recorded as missed and the task is planned again from wherever the scene really is.

The domain is learned from the scene's symbolic state graph (the environment's own model of
its moves, no exploration in the simulator). Operators are acted by the environment's
scripted demonstrator, which reaches its configuration without noise, except those a test
makes miss: a learned-library step that holds still with the gripper open (run through the
executor's own step loop), or a scripted move of the disk to a place it was not meant to go.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest
import torch

import nsil
from nsil.asp.model import LearnedDomain
from nsil.demos import NO_NOISE, demonstrate
from nsil.envs import make
from nsil.envs.base import Config, Env, Skill
from nsil.errors import InputError
from nsil.execution import Executor, OperatorRun
from nsil.explore.symbolic import model_graph
from nsil.graph import Graph
from nsil.policy import Termination, TerminationConfig
from nsil.skills.library import SkillLibrary, TrainedSkill, TrainedStep
from nsil.skills.oracle import View

HOLD = 12
"""Control steps of the step that holds still."""


def still_library(learned: LearnedDomain, env: Env) -> SkillLibrary:
    """A MOVE of one step that moves nothing: every dimension held (the gripper open) for
    ``HOLD`` control steps, ended by a timed termination."""
    schema = learned.actions[0]
    binding = tuple(env.entities[: schema.arity])
    width = View.of(schema, binding, env.obs_keys, focus=[0], turns=False).width
    stop = Termination(width, TerminationConfig(iterations=5)).fit(
        [np.zeros((HOLD, width))] * 2, still=True
    )
    held = {d: 0.0 for d in range(6)} | {6: -1.0}
    step = TrainedStep(0, [], held, [0], None, stop, turns=False)
    return SkillLibrary({schema.label: TrainedSkill(schema.label, [step])})


class Scripted(Executor):
    """Acts operators with the scripted demonstrator, except the first ones, run as
    ``misses`` says: ``"still"`` (the library's step) or ``"astray"`` (the moved disk goes
    to another place than the operator's)."""

    def __init__(self, *args: Any, misses: list[str], **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.misses = list(misses)
        self.astray: Skill | None = None
        """The move an ``"astray"`` operator made instead."""

    def run_operator(self, name: str, args: tuple[str, ...]) -> OperatorRun:
        how = self.misses.pop(0) if self.misses else "scripted"
        if how == "still":
            return super().run_operator(name, args)
        skill = Skill(self.schemas[name.lower()].label, args)
        if how == "astray":
            skill = self.astray = next(
                s
                for s in self.env.skills(self.env.detect())
                if s.entities[:2] == args[:2] and s.entities[2] != args[2]
            )
        demo = demonstrate(self.env, skill, noise=NO_NOISE, snapshots=False)
        assert demo.success, skill  # the scripted move itself reached its configuration
        return OperatorRun(skill.label, args, steps=[demo.steps], limited=[False])


Scene = tuple[Env, Graph, dict[Config, str], LearnedDomain, SkillLibrary]
"""The environment, its state graph, each configuration's node, the domain learned from
the graph and the library whose MOVE holds still."""


@pytest.fixture(scope="module")
def hanoi2() -> Iterator[Scene]:
    torch.set_num_threads(1)
    env = make("hanoi", disks=2, pegs=3, seed=0)
    try:
        graph, names = model_graph(env)
        learned = nsil.learn_domain(graph, timeout=120)
        yield env, graph, names, learned, still_library(learned, env)
    finally:
        env.close()


def goal_of(names: dict[Config, str]) -> str:
    """The node with the tower on the last peg."""
    tower = Config.of([("on", "disk1", "disk2"), ("on", "disk2", "peg3")])
    return names[tower]


def first_move(learned: LearnedDomain, start: str, goal: str) -> nsil.Action:
    problem = learned.problem_pddl(0, init_node=start, goal_node=goal)
    return nsil.plan(learned.domain_pddl, problem)[0]


@pytest.mark.slow
def test_an_operator_that_moved_nothing_is_replanned(hanoi2: Scene) -> None:
    env, graph, names, learned, still = hanoi2
    env.reset(env.initial_config())
    goal = goal_of(names)
    runner = Scripted(env, learned, still, graph, misses=["still"])
    heard: list[OperatorRun] = []
    episode = runner.solve(goal, on_operator=heard.append)
    missed, *rest = episode.operators
    # The first operator ran the library's step through the executor's own loop: stopped
    # by its timed termination, the scene unchanged, so it missed its effect.
    plan = first_move(learned, "s0", goal)
    assert (missed.label, missed.args) == ("MOVE", plan.args)
    assert (missed.steps, missed.limited) == ([HOLD], [False])
    assert missed.reached == "s0" and not missed.success
    assert missed.expected == names[env.expected(env.initial_config(), Skill("MOVE", plan.args))]
    assert episode.failed_step == f"MOVE({', '.join(plan.args)}) reached s0, not {missed.expected}"
    # Planned again from the same state: the same first move, then the tower built.
    assert episode.plans == 2 and episode.success and episode.reason == ""
    assert episode.searches == ["astar", "astar"]
    assert [op.success for op in rest] == [True, True, True]
    assert (rest[0].label, rest[0].args) == (missed.label, missed.args)
    assert rest[-1].reached == goal and names[env.detect()] == goal
    assert heard == episode.operators


@pytest.mark.slow
def test_the_replan_starts_from_the_state_the_scene_reached(hanoi2: Scene) -> None:
    env, graph, names, learned, still = hanoi2
    env.reset(env.initial_config())
    goal = goal_of(names)
    runner = Scripted(env, learned, still, graph, misses=["astray"])
    episode = runner.solve(goal)
    astray, *rest = episode.operators
    # The disk went to the other peg: a known state, not the expected one.
    assert runner.astray is not None and runner.astray.entities != astray.args
    elsewhere = names[env.expected(env.initial_config(), runner.astray)]
    assert astray.reached == elsewhere != astray.expected and not astray.success
    # The second plan starts there: its first move is the planner's from that state.
    plan = first_move(learned, elsewhere, goal)
    assert (rest[0].args, rest[0].expected) == (
        plan.args,
        runner.next[(elsewhere, plan.name.lower(), plan.args)],
    )
    assert episode.plans == 2 and episode.success
    assert [op.success for op in rest] == [True] * len(rest) and len(rest) == 3
    assert names[env.detect()] == goal


def test_an_operator_that_always_misses_ends_after_max_plans(hanoi2: Scene) -> None:
    env, graph, names, learned, still = hanoi2
    env.reset(env.initial_config())
    goal = goal_of(names)
    runner = Executor(env, learned, still, graph, max_plans=2)
    episode = runner.solve(goal)
    assert episode.plans == 2 and not episode.success
    assert episode.reason == "no success within 2 plans"
    assert [(op.reached, op.success, op.steps) for op in episode.operators] == [
        ("s0", False, [HOLD]),
        ("s0", False, [HOLD]),
    ]
    assert names[env.detect()] == "s0"
    # Already there: nothing is planned or run.
    there = runner.solve("s0")
    assert (there.plans, there.success, there.operators) == (0, True, [])


def test_plans_are_shortest_within_the_optimal_budget_and_ff_past_it(hanoi2: Scene) -> None:
    env, graph, names, learned, still = hanoi2
    goal = goal_of(names)
    shortest = Executor(env, learned, still, graph).plan("s0", goal)
    assert (shortest.search, len(shortest)) == ("astar", 3)
    # Every start: A*'s plan is exactly as long as the shortest path in the graph.
    for start in graph.nodes:
        assert len(Executor(env, learned, still, graph).plan(start, goal)) == hops(
            graph, start, goal
        )
    ff = Executor(env, learned, still, graph, optimal_seconds=0).plan("s0", goal)
    assert ff.search != "astar" and len(ff) >= 3
    with pytest.raises(InputError, match="optimal_seconds"):
        Executor(env, learned, still, graph, optimal_seconds=-1)


def hops(graph: Graph, start: str, goal: str) -> int:
    """Breadth-first distance from ``start`` to ``goal`` over the graph's edges."""
    seen, frontier, d = {start}, [start], 0
    while goal not in seen:
        frontier = list({e.target for e in graph.edges if e.source in frontier} - seen)
        assert frontier, f"{goal} is unreachable from {start}"
        seen.update(frontier)
        d += 1
    return d


def test_a_goal_the_learned_domain_cannot_reach_ends_the_episode(hanoi2: Scene) -> None:
    """After a miss the scene may be in a known state the goal cannot be reached from (an
    explored graph need not be strongly connected): the episode fails, saying so, instead
    of the planner's error ending the run (seen in a stack evaluation)."""
    env, _, _, _, _ = hanoi2
    first = env.initial_config()
    skill = env.skills(first)[0]
    g = Graph(attrs={"env": env.name})
    g.add_node("a", init=True, detected=[list(x) for x in first.sorted()])
    after = env.expected(first, skill)
    g.add_node("b", init=False, detected=[list(x) for x in after.sorted()])
    g.add_edge("a", "b", skill.label, entities=list(skill.entities))  # one way only
    learned = nsil.learn_domain(g, timeout=120)
    env.reset(after)
    runner = Executor(env, learned, still_library(learned, env), g)
    episode = runner.solve("a", start="b")
    assert not episode.success and episode.operators == []
    assert episode.reason == "no plan from b to a in the learned domain"
