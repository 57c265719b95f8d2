"""nsil.state_graph and the reference domains: sizes known in closed form, attributes,
errors, and every reference task solvable by the planner."""

from __future__ import annotations

import pytest

import nsil
from nsil import reference
from nsil.errors import GraphError, PddlError


@pytest.mark.parametrize(
    ("disks", "pegs", "nodes", "edges"), [(3, 3, 27, 78), (4, 3, 81, 240), (3, 4, 64, 336)]
)
def test_hanoi_graph_sizes(disks: int, pegs: int, nodes: int, edges: int) -> None:
    g = nsil.state_graph(*reference.hanoi(disks, pegs))
    assert (g.num_nodes, g.num_edges) == (nodes, edges)
    assert g.labels == ["move"]


def test_attributes_mark_init_goal_atoms_and_arguments() -> None:
    d, p = reference.hanoi(2, 3)
    g = nsil.state_graph(d, p)
    init = [n for n in g.nodes if g.node_attrs(n)["init"]]
    goal = [n for n in g.nodes if g.node_attrs(n)["goal"]]
    assert init == ["s0"] and len(goal) == 1
    assert "(on disk2 peg1)" in g.node_attrs("s0")["atoms"]
    assert "(on disk2 peg3)" in g.node_attrs(goal[0])["atoms"]
    assert any(a.startswith("(smaller") for a in g.attrs["statics"])
    for i in range(g.num_edges):
        assert len(g.edge_attrs(i)["args"]) == 3
    # The planner's optimal plan is a shortest path in this graph: 3 moves.
    assert len(nsil.plan(d, p)) == 3


@pytest.mark.parametrize(
    ("task", "nodes", "edges", "labels"),
    [
        (reference.forklift(2, 2), 16, 32, {"move", "load", "unload"}),
        (reference.nut_assembly(2, 2), 4, 8, {"move"}),
        (reference.kitchen(), 24, 97, {"move", "turnon", "turnoff", "wait"}),
        (reference.kitchen(1, 2), 64, 449, {"move", "turnon", "turnoff", "wait"}),
        (reference.kitchen(2, 8), 200, 2801, {"move", "turnon", "turnoff", "wait"}),
        (reference.blocksworld(3), 22, 42, {"pick-up", "put-down", "stack", "unstack"}),
        (reference.gripper(2), 28, 104, {"move", "pick", "drop"}),
    ],
)
def test_reference_domains(task: tuple[str, str], nodes: int, edges: int, labels: set[str]) -> None:
    g = nsil.state_graph(*task)
    assert (g.num_nodes, g.num_edges) == (nodes, edges)
    assert set(g.labels) == labels
    # The IPC gripper lets the robot "move" within a room; the paper's domains have no skill
    # that changes nothing.
    loops = sum(e.source == e.target for e in g.edges)
    assert loops == (g.num_nodes if "gripper" in task[0] else 0)
    assert any(g.node_attrs(n)["goal"] for n in g.nodes)
    plan = nsil.plan(*task)
    assert nsil.validate(*task, plan) == len(plan)


def test_kitchen_wait_is_one_way() -> None:
    g = nsil.state_graph(*reference.kitchen())
    waits = [e for e in g.edges if e.label == "wait"]
    assert waits
    for e in waits:
        assert "(cooked bread)" in g.node_attrs(e.target)["atoms"]
        assert "(cooked bread)" not in g.node_attrs(e.source)["atoms"]


def test_limits_and_bad_input() -> None:
    with pytest.raises(GraphError, match="more than 80 states"):
        nsil.state_graph(*reference.hanoi(4, 3), max_states=80)
    with pytest.raises(ValueError):
        nsil.state_graph(*reference.hanoi(2, 3), max_states=0)
    d, p = reference.hanoi(2, 3)
    with pytest.raises(PddlError) as info:
        nsil.state_graph(d.replace("(clear ?d)", "(clear ?d ?d)"), p)
    # At the second argument of (clear ?d ?d), in the move's precondition.
    assert (info.value.line, info.value.column) == (7, 34)
    assert info.value.reason == 'predicate "clear" takes 1 argument(s), given 2'
