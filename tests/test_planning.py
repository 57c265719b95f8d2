"""nsil.plan and nsil.validate through the Python API: plans are always validated."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

import nsil
from nsil import _core
from nsil.errors import (
    InputError,
    InvalidPlan,
    PddlError,
    PlanningTimeout,
    SearchFailed,
    Unsolvable,
)

KITCHEN = """
(define (domain kitchen)
  (:requirements :strips :typing :negative-preconditions :equality)
  (:types place item - object food vessel - item)
  (:constants pot - vessel stove - place)
  (:predicates (on ?x - item ?y - object) (stove-on) (cooked ?x - food))
  (:action move :parameters (?x - item ?from - object ?to - object)
    :precondition (and (on ?x ?from) (not (= ?from ?to)) (not (= ?x ?to)))
    :effect (and (not (on ?x ?from)) (on ?x ?to)))
  (:action turn-on :parameters () :precondition (not (stove-on)) :effect (stove-on))
  (:action turn-off :parameters () :precondition (stove-on) :effect (not (stove-on)))
  (:action wait :parameters (?f - food)
    :precondition (and (stove-on) (on pot stove) (on ?f pot) (not (cooked ?f)))
    :effect (cooked ?f)))
"""

KITCHEN_PROBLEM = """
(define (problem serve) (:domain kitchen)
  (:objects bread - food table serving - place)
  (:init (on bread table) (on pot table))
  (:goal (and (cooked bread) (on bread serving) (not (stove-on)))))
"""


@pytest.mark.parametrize("n", [1, 3, 6])
def test_hanoi_plans_are_optimal_and_valid(n: int) -> None:
    domain, problem = _core.benchmark_task("hanoi", n)
    t0 = time.perf_counter()
    p = nsil.plan(domain, problem, search="ff")
    wall = time.perf_counter() - t0
    assert p.length == len(p) == 2**n - 1
    # The default races it against breadth-first search once it has had a head start, in
    # which FF's search finishes tasks this small: the same plan.
    assert nsil.plan(domain, problem).actions == p.actions
    # Added-goal deletion gets stuck on Hanoi from 3 discs on; plain hill-climbing solves it.
    assert p.search == ("ehc" if n >= 3 else "ehc+agd")
    assert nsil.validate(domain, problem, p) == 2**n - 1
    assert nsil.validate(domain, problem, p.to_ipc()) == 2**n - 1
    # Ground facts: (on d x) for each disc d and each peg or larger disc x, and (clear x)
    # for each of the n + 3 objects. Operators: (move d from to) for every pair of places
    # of d (relaxed reachability keeps from = to), (3 + n - i)^2 for the i-th smallest disc.
    assert p.facts == 3 * n + n * (n - 1) // 2 + n + 3
    assert p.operators == sum(k * k for k in range(3, n + 3))
    # Every step of the plan was expanded from and generated; a state is evaluated when
    # generated (the first time) or as a search's start (one search per stage run).
    stages = 2 if p.search == "ehc" else 1
    assert p.length <= p.expanded <= p.evaluated <= p.generated + stages
    # Both stages were timed, in seconds, within the call that ran them.
    assert p.ground_seconds > 0 and p.search_seconds > 0 and p.seconds <= wall
    assert f"{p.expanded} expanded, {p.evaluated} evaluated" in p.summary()


def test_the_default_search_takes_breadth_first_searchs_shortest_plan_on_hanoi_11() -> None:
    domain, problem = _core.benchmark_task("hanoi", 11)
    raced = nsil.plan(domain, problem)
    assert raced.search == "bfs" and raced.length == 2**11 - 1
    assert nsil.validate(domain, problem, raced) == raced.length
    assert nsil.plan(domain, problem, search="bfs").actions == raced.actions


@pytest.mark.parametrize(("family", "size"), [("blocksworld", 8), ("gripper", 6)])
@pytest.mark.parametrize("search", ["ff", "gbfs"])
@pytest.mark.parametrize("heuristic", ["ff", "add"])
def test_other_domains_all_searches(family: str, size: int, search: str, heuristic: str) -> None:
    domain, problem = _core.benchmark_task(family, size, seed=3)
    p = nsil.plan(domain, problem, search=search, heuristic=heuristic)  # type: ignore[arg-type]
    assert nsil.validate(domain, problem, p) == p.length > 0


def test_optimal_search_finds_shortest_plans_and_takes_only_admissible_heuristics() -> None:
    # Blocksworld 6, seeds 0-7: hill-climbing's plans are longer than optimal on some.
    longer = 0
    for seed in range(8):
        domain, problem = _core.benchmark_task("blocksworld", 6, seed=seed)
        ff = nsil.plan(domain, problem, search="ff")
        best = nsil.plan(domain, problem, search="optimal")
        hmax = nsil.plan(domain, problem, search="optimal", heuristic="max")
        assert best.search == hmax.search == "astar"
        assert best.length == hmax.length <= ff.length
        assert nsil.validate(domain, problem, best) == best.length
        longer += best.length < ff.length
    assert longer > 0
    with pytest.raises(InputError, match="admissible"):
        nsil.plan(domain, problem, search="optimal", heuristic="ff")
    with pytest.raises(InputError, match="heuristic must be"):
        nsil.plan(domain, problem, heuristic="lm-cut")  # type: ignore[arg-type]
    assert len(nsil.plan(KITCHEN, KITCHEN_PROBLEM, search="optimal")) == 6


def test_negative_preconditions_equality_constants_nullary(tmp_path: Path) -> None:
    d, pr = tmp_path / "domain.pddl", tmp_path / "problem.pddl"
    d.write_text(KITCHEN)
    pr.write_text(KITCHEN_PROBLEM)
    p = nsil.plan(d, pr)
    # The shortest plan: move the pot, move the bread, turn on, wait, serve, turn off.
    assert len(p) == 6
    assert nsil.validate(d, pr, p) == len(p)
    out = tmp_path / "plan.txt"
    p.save(out)
    assert nsil.validate(d, pr, out) == len(p)
    assert out.read_text().splitlines()[-1] == f"; cost = {len(p)} (unit cost)"


def test_pddl_errors_name_file_line_and_column(tmp_path: Path) -> None:
    d = tmp_path / "domain.pddl"
    d.write_text(KITCHEN.replace("(cooked ?f)))", "(baked ?f)))"))
    with pytest.raises(PddlError) as info:
        nsil.plan(d, KITCHEN_PROBLEM)
    e = info.value
    assert e.path == str(d)
    assert e.reason == 'unknown predicate "baked"'
    assert (e.line, e.column) == (13, 68)  # inside (not (baked ?f)) of action wait
    with pytest.raises(PddlError, match="<problem>:2:34") as info:
        nsil.plan(KITCHEN, KITCHEN_PROBLEM.replace("(:domain kitchen)", "(:domain cuisine)"))
    assert "cuisine" in info.value.reason


def test_unsolvable_and_timeout_and_incomplete() -> None:
    domain, problem = _core.benchmark_task("hanoi", 3)
    with pytest.raises(Unsolvable, match=r"goal \(on d3 d1\) is unreachable"):
        nsil.plan(domain, problem.replace("(:goal (and", "(:goal (and (on d3 d1)"))
    big_domain, big_problem = _core.benchmark_task("hanoi", 14)
    with pytest.raises(PlanningTimeout) as info:
        nsil.plan(big_domain, big_problem, timeout=0.1)
    assert info.value.stage in ("grounding", "search")  # depends on the machine
    assert info.value.stage == "grounding" or info.value.evaluated > 0
    # Hill-climbing alone is stuck where the only way on passes through a worse state.
    trap = """(define (domain trap) (:predicates (a) (b) (c) (g))
      (:action to-b :parameters () :precondition (a) :effect (and (b) (not (a))))
      (:action to-c :parameters () :precondition (b) :effect (and (c) (not (b))))
      (:action finish :parameters () :precondition (and (a) (c)) :effect (g))
      (:action back :parameters () :precondition (c) :effect (and (a) (not (c)))))"""
    trap_problem = "(define (problem t) (:domain trap) (:init (a)) (:goal (g)))"
    with pytest.raises(Unsolvable):
        nsil.plan(trap, trap_problem)
    with pytest.raises((SearchFailed, Unsolvable)):
        nsil.plan(trap, trap_problem, search="ehc")
    with pytest.raises(ValueError, match="search must be"):
        nsil.plan(domain, problem, search="a-star")  # type: ignore[arg-type]


def test_validate_reports_the_failing_step() -> None:
    domain, problem = _core.benchmark_task("hanoi", 2)
    with pytest.raises(InvalidPlan) as info:
        nsil.validate(domain, problem, ["(move d1 d2 peg2)", "(move d2 peg1 peg2)"])
    assert info.value.step == 1
    assert "precondition (clear peg2) does not hold" in info.value.reason
    with pytest.raises(InvalidPlan) as info:
        nsil.validate(domain, problem, [nsil.Action("move", ("d1", "d2", "peg2"))])
    assert info.value.step is None and "goal" in info.value.reason
