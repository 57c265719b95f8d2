"""nsil.asp.sample: the parts of a graph on which the learner refutes signatures first.

A part's program must be a relaxation of the whole's: a signature refuted on a part is
refuted on the whole, and one the whole admits every part admits."""

from __future__ import annotations

import itertools

import pytest

from nsil import reference
from nsil.asp import learn_domain, learner
from nsil.asp.instance import Problem
from nsil.asp.sample import Sample, ladder
from nsil.asp.signature import Signature, enumerate_signatures


def _problem(task: tuple[str, str]) -> Problem:
    g = reference.anonymous_graph(task, hints=True)
    data = learner._graph_data([g], None, "entities")
    return Problem(data, sorted({e.label for e in g.edges}))


def _closed(problem: Problem, part: Sample) -> None:
    assert part.core <= part.nodes
    for e, (a, b) in problem.edge_ends.items():
        if a in part.core:
            assert e in part.edges, "a core node keeps every edge leaving it"
        if e in part.edges:
            assert a in part.nodes and b in part.nodes
        elif a in part.nodes and b in part.nodes:
            pytest.fail("an edge between kept nodes was left out")


def test_parts_grow_nested_and_keep_every_edge_of_their_core() -> None:
    problem = _problem(reference.kitchen(1, 2))
    parts = ladder(problem)
    assert len(parts) >= 2
    for small, big in itertools.pairwise(parts):
        assert small.core < big.core
    for part in parts:
        _closed(problem, part)
        assert len(part.nodes) < len(problem.node_of)
    # Every label acts inside the smallest core (the kitchen's WAIT is far from the root).
    core = parts[0].core
    labels = {problem.edge_label[e][1] for e in parts[0].edges if problem.edge_ends[e][0] in core}
    assert labels == set(range(len(problem.labels)))


def test_small_graphs_have_no_parts() -> None:
    assert ladder(_problem(reference.hanoi(2, 3))) == []


def test_a_part_refutes_only_what_the_whole_refutes() -> None:
    problem = _problem(reference.blocksworld(3))
    parts = ladder(problem)
    assert parts
    cheapest = enumerate_signatures(
        [1, 1, 2, 2],
        max_action_arity=2,
        max_predicates=3,
        max_predicate_arity=2,
        min_ground_atoms=5,
        objects=3,
    )
    simplest = learn_domain(reference.anonymous_graph(reference.blocksworld(3)), timeout=120)
    learned = Signature(
        tuple(a.arity for a in sorted(simplest.actions, key=lambda a: a.label)),
        tuple(sorted(p.arity for p in simplest.predicates)),
    )
    encoding = learner._encoding() + "\n"
    outcomes = []
    for sig in [*itertools.islice(cheapest, 6), learned]:
        whole = learner._solve(encoding + problem.facts(sig), 1, 60, None, first=True).status
        part = learner._solve(encoding + problem.facts(sig, parts[0]), 1, 60, None, first=True)
        assert whole in ("sat", "unsat") and part.status in ("sat", "unsat")
        if part.status == "unsat":
            assert whole == "unsat", sig
        outcomes.append((part.status, whole))
    assert ("unsat", "unsat") in outcomes and ("sat", "sat") in outcomes


def test_learning_with_parts_finds_the_simplest_domain_as_without() -> None:
    g = reference.anonymous_graph(reference.blocksworld(3), hints=True)
    with_parts = learn_domain(g, timeout=120)
    without = learn_domain(g, timeout=120, sample=False)
    assert with_parts.stats.proven_optimal and without.stats.proven_optimal
    assert any(r.get("part") for r in with_parts.stats.log)
    assert not any(r.get("part") for r in without.stats.log)
    assert [r["signature"] for r in with_parts.stats.log] == [
        r["signature"] for r in without.stats.log
    ]
    assert with_parts.domain_pddl == without.domain_pddl
