"""Minimisation through the Python API, checked against a pure-Python refinement."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

import nsil
from conftest import naive_bisimulation
from nsil import Graph, bisimilar, is_minimal, isomorphic, minimise
from nsil.errors import GraphError
from nsil.examples import hanoi_graph, hanoi_sessions


def same_partition(a: dict[str, object], b: dict[str, object]) -> bool:
    pairs = set(zip(a.values(), b.values(), strict=True))
    return len(pairs) == len(set(a.values())) == len(set(b.values()))


def test_hanoi_collapses_to_one_state_without_initial_partition(hanoi33: Graph) -> None:
    m = minimise(hanoi33)
    assert m.num_classes == 1
    assert m.graph.edges == [nsil.Edge("aaa", "aaa", "MOVE")]
    assert not is_minimal(hanoi33)


def test_hanoi_sessions_minimise_to_the_state_graph() -> None:
    g = hanoi_sessions(3, 3, sessions=3, crossing=0.3, seed=1)
    assert (g.num_nodes, g.num_edges) == (81, 234)
    m = minimise(g, initial="role")
    assert (m.num_classes, m.graph.num_edges) == (27, 78)
    assert isomorphic(m.graph, hanoi_graph(3, 3))
    for members in m.members().values():
        assert len({n.split(":")[1] for n in members}) == 1
        assert len(members) == 3
    assert is_minimal(m.graph) is False  # unmarked, the quotient itself still collapses
    assert bisimilar(m.graph, g)


def test_initial_as_mapping_and_unknown_nodes(hanoi33: Graph) -> None:
    m = minimise(hanoi33, initial={"aaa": "start", "ccc": "goal"})
    assert m.num_classes == 27
    assert m.classes["aab"] == "aab"
    try:
        minimise(hanoi33, initial={"zzz": 1})
    except GraphError as e:
        assert "zzz" in str(e)
    else:
        raise AssertionError("expected GraphError")


def test_quotient_keeps_first_members_and_attributes() -> None:
    g = Graph()
    for n in ["root", "x1", "x2", "leaf1", "leaf2"]:
        g.add_node(n, snapshot=f"{n}.png")
    g.add_edge("root", "x1", "MOVE", episode=1)
    g.add_edge("root", "x2", "MOVE", episode=2)
    g.add_edge("x1", "leaf1", "WAIT", episode=3)
    g.add_edge("x2", "leaf2", "WAIT", episode=4)
    m = minimise(g)
    assert m.graph.nodes == ["root", "x1", "leaf1"]
    assert m.classes == {"root": "root", "x1": "x1", "x2": "x1", "leaf1": "leaf1",
                         "leaf2": "leaf1"}
    assert m.members()["x1"] == ["x1", "x2"]
    assert m.graph.node_attrs("x1") == {"snapshot": "x1.png"}
    assert [m.graph.edge_attrs(i)["episode"] for i in range(m.graph.num_edges)] == [1, 3]


graphs = st.integers(1, 12).flatmap(
    lambda n: st.tuples(
        st.just(n),
        st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1),
                           st.sampled_from(["A", "B", "C"])), max_size=3 * n),
        st.lists(st.integers(0, 2), min_size=n, max_size=n),
    )
)


def build(n: int, edges: list[tuple[int, int, str]]) -> Graph:
    return Graph.from_edges([(f"v{s}", f"v{t}", lab) for s, t, lab in edges],
                            nodes=[f"v{i}" for i in range(n)])


@settings(max_examples=300, deadline=None)
@given(graphs)
def test_agrees_with_pure_python_refinement(case: tuple[int, list, list[int]]) -> None:
    n, edges, colours = case
    g = build(n, edges)
    initial = {f"v{i}": c for i, c in enumerate(colours)}
    for init in (None, initial):
        m = minimise(g, initial=init)
        assert same_partition(m.classes, naive_bisimulation(g, init))
    m = minimise(g)
    assert bisimilar(g, m.graph)
    assert minimise(m.graph).num_classes == m.num_classes
