"""nsil.asp: domains learned with clingo from state graphs of the reference domains, verified
on the training graph (by the learner itself) and on larger held-out instances."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

import nsil
from nsil import reference
from nsil.asp import LearnedDomain, fit_instance, induced_graph, induces, learn_domain
from nsil.errors import DomainNotFound, GraphError


def anonymous(task: tuple[str, str], *, hints: bool = True) -> nsil.Graph:
    return reference.anonymous_graph(task, hints=hints)


@pytest.mark.parametrize(
    "task",
    [
        reference.nut_assembly(2, 2),
        reference.forklift(2, 2),
        reference.gripper(1),
        reference.blocksworld(3),
    ],
    ids=["nut-assembly", "forklift", "gripper", "blocksworld"],
)
def test_learns_an_isomorphic_domain(task: tuple[str, str]) -> None:
    g = anonymous(task)
    learned = learn_domain(g, timeout=120)
    assert learned.stats.proven_optimal
    assert induces(learned, 0, g)  # checked by learn_domain too; asserted here as well
    assert {a.label for a in learned.actions} == set(g.labels)
    # Each edge's grounding names the hinted entities.
    for k, grounding in enumerate(learned.instances[0].groundings):
        hinted = g.edge_attrs(k)["entities"]
        assert list(grounding[: len(hinted)]) == hinted


@pytest.mark.slow
def test_hanoi_3x3_generalises_to_4x3_and_3x4() -> None:
    learned = learn_domain(anonymous(reference.hanoi(3, 3)), timeout=300)
    assert [a.arity for a in learned.actions] == [3]
    for disks, pegs in [(4, 3), (3, 4)]:
        big = anonymous(reference.hanoi(disks, pegs))
        fitted = fit_instance(learned, big, timeout=300)
        assert induces(fitted, 0, big)
        assert fitted.domain_pddl == learned.domain_pddl


ROBOT_GRAPH = Path(nsil.__file__).parent / "data" / "hanoi-3x3-robot" / "graph.json"
ARBITRARY = Path(__file__).parent / "data" / "hanoi-3x3-arbitrary-learned.json"
"""A domain learned from ``ROBOT_GRAPH`` before valuations were made canonical (by a
multi-threaded clingo, whose first model varies from run to run)."""


def ambiguous(learned: LearnedDomain, graph: nsil.Graph) -> list[tuple[object, ...]]:
    """Descriptions of a pair of objects that the true state (the detector's ``on`` atoms,
    which objects are clear, which is smaller, the kinds) gives to pairs whose learned atom
    differs: what no classifier of the scene could tell apart."""
    inst = learned.instances[0]
    seen: dict[tuple[object, ...], set[bool]] = {}
    for node, atoms in inst.valuations.items():
        on = {(a, b) for _, a, b in graph.node_attrs(node)["detected"]}
        size = {o: int(o[4:]) if o.startswith("disk") else 99 for o in inst.objects}
        facts = [("on", a, b) for a, b in on]
        facts += [("clear", o) for o in inst.objects if all(b != o for _, b in on)]
        facts += [("smaller", a, b) for a in size for b in size if size[a] < size[b]]
        true = {tuple(a.strip("()").split()[1:]) for a in atoms}
        for x in inst.objects:
            for y in inst.objects:
                roles = {x: "x", y: "y"}
                described = frozenset(
                    (f[0], *(roles[o] for o in f[1:])) for f in facts if set(f[1:]) <= {x, y}
                )
                key = (x == y, x.rstrip("0123456789"), y.rstrip("0123456789"), described)
                seen.setdefault(key, set()).add((x, y) in true)
    return [k for k, v in seen.items() if len(v) > 1]


def test_valuations_follow_from_the_state_not_from_object_identity() -> None:
    """Pairs of objects the true state describes alike get the same learned value, so a
    classifier of the scene can learn them. The first model the solver finds need not have
    this: atoms no transition touches come out at random (the saved domain has p1(peg2,
    peg3) true and p1(peg1, peg2) false in every state)."""
    graph = nsil.Graph.load(ROBOT_GRAPH)
    arbitrary = LearnedDomain.from_json(json.loads(ARBITRARY.read_text()))
    assert ambiguous(arbitrary, graph)
    fitted = fit_instance(arbitrary, graph, timeout=300)
    assert fitted.stats.fewest_atoms and not ambiguous(fitted, graph)
    learned = learn_domain(graph, timeout=300)
    assert learned.stats.fewest_atoms and not ambiguous(learned, graph)


def test_without_hints_objects_are_found_by_symmetry_broken_search() -> None:
    task = reference.nut_assembly(2, 2)
    g = anonymous(task, hints=False)
    learned = learn_domain(g, ["nut1", "nut2", "peg1", "peg2"], timeout=120)
    assert induces(learned, 0, g)


def test_learned_pddl_plans_and_round_trips(tmp_path: Path) -> None:
    g = anonymous(reference.forklift(2, 2))
    learned = learn_domain(g, timeout=120)
    paths = learned.save(tmp_path)
    assert [p.name for p in paths] == ["domain.pddl", "problem-0.pddl", "learned.json"]
    side = json.loads((tmp_path / "learned.json").read_text())
    assert side["stats"]["proven_optimal"] is True
    # A task from the initial node to the farthest node: the planner's plan is valid and as
    # long as the shortest path in the input graph.
    far, dist = _farthest(g, learned.instances[0].root)
    problem = learned.problem_pddl(0, goal_node=far)
    plan = nsil.plan(learned.domain_pddl, problem)
    assert nsil.validate(learned.domain_pddl, problem, plan) == len(plan) == dist
    assert nsil.isomorphic(induced_graph(learned), _plain(g))


def test_no_domain_within_tight_bounds() -> None:
    g = anonymous(reference.hanoi(2, 3))
    with pytest.raises(DomainNotFound) as info:
        learn_domain(g, max_predicates=1, max_predicate_arity=1, timeout=120)
    assert info.value.proven
    assert info.value.bounds["max_predicates"] == 1
    assert "max_merged=1" in str(info.value) and "max_missing=1" in str(info.value)


def test_bad_graphs_are_rejected_with_a_reason() -> None:
    island = anonymous(reference.nut_assembly(2, 2))
    island.add_node("lonely")
    with pytest.raises(GraphError, match="cannot be reached"):
        learn_domain(island)
    with pytest.raises(GraphError, match="not an object"):
        learn_domain(anonymous(reference.nut_assembly(2, 2)), ["nut1", "peg1"])
    single = nsil.Graph()
    single.add_node("only")
    with pytest.raises(GraphError, match="no edges"):
        learn_domain(single, ["a"])


def test_without_entities_the_object_count_is_searched() -> None:
    # Labels only, no entities: counts are tried upward from the graph's lower bound. The
    # 4-state nut graph (two independent toggles) needs only 2 objects.
    g = anonymous(reference.nut_assembly(2, 2), hints=False)
    events: list[dict[str, object]] = []
    learned = learn_domain(g, timeout=120, progress=events.append)
    assert learned.instances[0].objects == ["o1", "o2"]
    assert {"event": "objects", "objects": 2} in events
    assert induces(learned, 0, g)


def _plain(g: nsil.Graph) -> nsil.Graph:
    return nsil.Graph.from_edges(((e.source, e.target, e.label) for e in g.edges), nodes=g.nodes)


def _farthest(g: nsil.Graph, root: str) -> tuple[str, int]:
    dist = {root: 0}
    frontier = [root]
    while frontier:
        nxt = []
        for n in frontier:
            for m in g.successors(n):
                if m not in dist:
                    dist[m] = dist[n] + 1
                    nxt.append(m)
        frontier = nxt
    far = max(dist, key=lambda n: dist[n])
    return far, dist[far]


def test_cli_learn_writes_the_domain_and_checks_held_out_graphs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from nsil.cli import main

    train = tmp_path / "nuts-2x2.json"
    held_out = tmp_path / "nuts-2x3.json"
    anonymous(reference.nut_assembly(2, 2)).save(train)
    anonymous(reference.nut_assembly(2, 3)).save(held_out)
    out = tmp_path / "learned"
    assert main(["learn", str(train), "--verify", str(held_out), "-o", str(out), "-q"]) == 0
    # The files hold what the API learns from the same graph (the learner is deterministic);
    # the problem starts where it ends, so its plan is empty.
    api = learn_domain(anonymous(reference.nut_assembly(2, 2)), timeout=120)
    assert (out / "domain.pddl").read_text() == api.domain_pddl
    assert (out / "problem-0.pddl").read_text() == api.problem_pddl(0)
    assert len(nsil.plan(out / "domain.pddl", out / "problem-0.pddl")) == 0
    capsys.readouterr()
    # Too tight: exit status 1 and the bounds named.
    assert (
        main(
            [
                "learn",
                str(train),
                "-o",
                str(out),
                "--max-predicates",
                "1",
                "--max-predicate-arity",
                "0",
            ]
        )
        == 1
    )
    err = capsys.readouterr().err
    assert err.startswith("nsil: error: ") and err.count("\n") == 1
    assert re.search(r"max_predicates\W+1\b", err) and re.search(r"max_predicate_arity\W+0\b", err)


def test_a_state_seen_twice_is_merged_and_reported() -> None:
    """Noisy matching: one Hanoi state became two nodes (each with the state's moves, the
    in-edges split between them). With ``max_merged`` the learner takes them as one state,
    says so, and verifies the domain against the graph with them merged."""
    g = anonymous(reference.hanoi(3, 3))
    noisy = nsil.Graph()
    for n in g.nodes:
        noisy.add_node(n, **g.node_attrs(n))
    noisy.add_node("s5-again")
    arrivals = 0
    for k, e in enumerate(g.edges):
        attrs = g.edge_attrs(k)
        target = e.target
        if target == "s5":
            arrivals += 1
            target = "s5-again" if arrivals % 2 == 0 else target
        noisy.add_edge(e.source, target, e.label, **attrs)
        if e.source == "s5":
            noisy.add_edge("s5-again", target, e.label, **attrs)
    learned = learn_domain(noisy, timeout=300, max_merged=1)
    assert learned.stats.merged == [[["s5", "s5-again"]]]
    assert induces(learned, 0, g)  # the domain induces the clean graph


@pytest.mark.slow
def test_one_domain_for_several_graphs_generalises_where_one_graph_did_not() -> None:
    # Learned from gripper with 1 ball alone, the domain has no instance for 2 balls (it
    # overfits); learned from 1 and 2 balls together it fits 3 balls (88 states).
    one, two = anonymous(reference.gripper(1)), anonymous(reference.gripper(2))
    alone = learn_domain(one, timeout=120)
    with pytest.raises(DomainNotFound) as info:
        fit_instance(alone, two, timeout=120)
    assert info.value.proven
    learned = learn_domain([one, two], timeout=300)
    assert len(learned.instances) == 2
    for gi, g in enumerate((one, two)):
        assert induces(learned, gi, g)
    big = anonymous(reference.gripper(3))
    assert big.num_nodes == 88
    assert induces(fit_instance(learned, big, timeout=300), 0, big)


def test_ternary_predicates_and_bounds_checked() -> None:
    # A signature with one ternary predicate: the encoding grounds it and the model verifies.
    from nsil.asp.instance import Problem
    from nsil.asp.learner import _encoding, _graph_data, _read_model, _solve
    from nsil.asp.model import LearnStats
    from nsil.asp.signature import Signature

    g = anonymous(reference.nut_assembly(2, 2))
    problem = Problem(_graph_data([g], None, "entities"), sorted(set(g.labels)))
    sig = Signature((3,), (3,))
    out = _solve(_encoding() + "\n" + problem.facts(sig), 1, 60, None)
    assert out.symbols is not None
    learned = _read_model(out.symbols, sig, problem, "ternary", LearnStats())
    assert learned.predicates[0].arity == 3
    assert induces(learned, 0, g)
    with pytest.raises(ValueError, match="max_predicate_arity"):
        learn_domain(g, max_predicate_arity=4)


def test_a_transition_never_recorded_is_predicted_and_reported() -> None:
    """Noisy exploration: one Hanoi move is missing from the graph. With ``max_missing``
    the learner finds the domain anyway and names the transition it predicts there."""
    g = anonymous(reference.hanoi(3, 3))
    gap = 10
    noisy = nsil.Graph()
    for n in g.nodes:
        noisy.add_node(n, **g.node_attrs(n))
    for k, e in enumerate(g.edges):
        if k != gap:
            noisy.add_edge(e.source, e.target, e.label, **g.edge_attrs(k))
    learned = learn_domain(noisy, timeout=300, max_missing=1)
    lost = g.edges[gap]
    assert learned.stats.missing == [
        [
            {
                "source": lost.source,
                "label": lost.label,
                "args": g.edge_attrs(gap)["entities"],
                "target": lost.target,
            }
        ]
    ]
    assert induces(learned, 0, g)  # the domain induces the complete graph


def test_cli_reports_missing_transitions(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from nsil.cli import main

    g = anonymous(reference.hanoi(3, 3))
    noisy = nsil.Graph()
    for n in g.nodes:
        noisy.add_node(n, **g.node_attrs(n))
    for k, e in enumerate(g.edges):
        if k != 10:
            noisy.add_edge(e.source, e.target, e.label, **g.edge_attrs(k))
    path = tmp_path / "gappy.json"
    noisy.save(path)
    assert main(["learn", str(path), "-o", str(tmp_path / "out"), "--max-missing", "1", "-q"]) == 0
    lost = g.edges[10]
    moved = ", ".join(g.edge_attrs(10)["entities"])
    expected = f"missing MOVE({moved}) from {lost.source} to {lost.target}"
    assert expected in capsys.readouterr().out
