"""Labelled-multigraph isomorphism through the Python API."""

from __future__ import annotations

import random
from collections import Counter

import networkx as nx
from hypothesis import given, settings
from hypothesis import strategies as st

from nsil import Graph, isomorphic, isomorphism
from nsil.examples import hanoi_graph


def relabelled(g: Graph, seed: int) -> tuple[Graph, dict[str, str]]:
    """A copy of ``g`` with shuffled node names and node order."""
    rng = random.Random(seed)
    names = g.nodes
    shuffled = names[:]
    rng.shuffle(shuffled)
    rename = {a: f"x{i}" for i, a in enumerate(shuffled)}
    edges = g.edges
    rng.shuffle(edges)
    h = Graph.from_edges([(rename[e.source], rename[e.target], e.label) for e in edges],
                         nodes=sorted(rename.values()))
    return h, rename


def is_valid_mapping(a: Graph, b: Graph, m: dict[str, str]) -> bool:
    image = sorted((m[e.source], m[e.target], e.label) for e in a.edges)
    return len(set(m.values())) == a.num_nodes and image == sorted(tuple(e) for e in b.edges)


def test_hanoi_against_a_shuffled_copy() -> None:
    for disks, pegs in [(3, 3), (4, 3), (3, 4)]:
        g = hanoi_graph(disks, pegs)
        h, _ = relabelled(g, seed=disks * 10 + pegs)
        m = isomorphism(g, h)
        assert m is not None and is_valid_mapping(g, h, m)
    assert not isomorphic(hanoi_graph(3, 3), hanoi_graph(2, 4))


def test_labels_and_multiplicity_matter() -> None:
    a = Graph.from_edges([("p", "q", "MOVE"), ("p", "q", "MOVE")])
    b = Graph.from_edges([("p", "q", "MOVE"), ("q", "p", "MOVE")])
    c = Graph.from_edges([("p", "q", "MOVE"), ("p", "q", "WAIT")])
    assert not isomorphic(a, b)
    assert not isomorphic(a, c)
    assert isomorphic(a, Graph.from_edges([("y", "x", "MOVE"), ("y", "x", "MOVE")]))


def oracle(a: Graph, b: Graph) -> bool:
    """networkx's isomorphism test, each pair of nodes' edges compared as a multiset of labels."""

    def same_labels(x: dict[object, dict[str, str]], y: dict[object, dict[str, str]]) -> bool:
        return Counter(d["label"] for d in x.values()) == Counter(d["label"] for d in y.values())

    return bool(nx.is_isomorphic(a.to_networkx(), b.to_networkx(), edge_match=same_labels))


def test_same_degrees_and_labels_but_other_structure() -> None:
    # A directed 6-cycle and two directed triangles: every node has one edge in and one out,
    # all labelled alike, so only the search tells them apart.
    six = Graph.from_edges([(f"v{i}", f"v{(i + 1) % 6}", "A") for i in range(6)])
    two = Graph.from_edges([(f"v{i}", f"v{3 * (i // 3) + (i + 1) % 3}", "A") for i in range(6)])
    assert not isomorphic(six, two) and isomorphism(six, two) is None
    # Swapping the labels of a 2-cycle's edges gives the same graph up to renaming; swapping
    # them along a path does not.
    cycle = Graph.from_edges([("a", "b", "A"), ("b", "a", "B")])
    swapped = Graph.from_edges([("a", "b", "B"), ("b", "a", "A")])
    assert isomorphism(cycle, swapped) == {"a": "b", "b": "a"}
    path = Graph.from_edges([("a", "b", "A"), ("b", "c", "B")])
    assert not isomorphic(path, Graph.from_edges([("a", "b", "B"), ("b", "c", "A")]))


def edited(
    n: int, edges: list[tuple[int, int, str]], rng: random.Random
) -> list[tuple[str, Graph]]:
    """Copies of the graph with one edit each that keeps the node and edge counts and the
    label set: one edge's label flipped to the other label, two edges' labels swapped
    (the label counts stay too) and one edge pointed at another node."""
    out: list[tuple[str, Graph]] = []
    labels = {lab for _, _, lab in edges}
    if labels == {"A", "B"}:
        k = rng.randrange(len(edges))
        flip = edges[:]
        s, t, lab = flip[k]
        flip[k] = (s, t, "B" if lab == "A" else "A")
        out.append(("flip", build(n, flip)))
        i = rng.choice([j for j, e in enumerate(edges) if e[2] == "A"])
        j = rng.choice([j for j, e in enumerate(edges) if e[2] == "B"])
        swap = edges[:]
        swap[i], swap[j] = (*edges[i][:2], "B"), (*edges[j][:2], "A")
        out.append(("swap", build(n, swap)))
    if edges and n > 1:
        k = rng.randrange(len(edges))
        moved = edges[:]
        s, t, lab = moved[k]
        moved[k] = (s, rng.choice([v for v in range(n) if v != t]), lab)
        out.append(("move", build(n, moved)))
    return out


def build(n: int, edges: list[tuple[int, int, str]]) -> Graph:
    return Graph.from_edges([(f"v{s}", f"v{t}", lab) for s, t, lab in edges],
                            nodes=[f"v{i}" for i in range(n)])


@settings(max_examples=200, deadline=None)
@given(st.integers(1, 9).flatmap(lambda n: st.tuples(
    st.just(n),
    st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1), st.sampled_from("AB")),
             max_size=3 * n),
    st.integers(0, 2**32))))
def test_shuffled_copies_are_isomorphic_and_edits_are_caught(case: tuple) -> None:
    n, edges, seed = case
    g = build(n, edges)
    h, _ = relabelled(g, seed)
    m = isomorphism(g, h)
    assert m is not None and is_valid_mapping(g, h, m)
    for edit, k in edited(n, edges, random.Random(seed)):
        # A flipped label changes the label counts: never isomorphic. The other edits may
        # or may not change the structure: the answer must agree with networkx's.
        expected = oracle(g, k)
        assert not (edit == "flip" and expected)
        m = isomorphism(g, k)
        assert (m is not None) == isomorphic(g, k) == expected
        if m is not None:
            assert is_valid_mapping(g, k, m)
