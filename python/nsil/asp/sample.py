"""A part of the input graphs whose learning problem is a relaxation of the whole one.

Grounding the learner's program grows with nodes x bindings, and most signatures tried
before the simplest one are refuted (unsatisfiable). A signature refuted on a part of the
graphs is refuted on all of them when every constraint of the part's program also holds,
restricted, in any model of the whole: the part keeps, around each graph's initial node, a
*core* of nodes with every edge leaving them, their successors, and every edge between the
nodes it keeps; "every applicable binding is an edge" is required at the core only (the
other nodes' edges are not all there). Every other constraint is about the nodes and edges
present, so a model of the whole, restricted, satisfies it; the symmetry breaking of
unnamed objects ranks the part's own edges, which any model can be renamed to meet.

So the learner refutes on parts of growing size first and solves the whole only for a
signature every part admits: the same walk and the same domain as on the whole alone.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

__all__ = ["Sample", "ladder"]

MIN_CORE = 8
"""The smallest part's core, in nodes per graph; each next part's core is twice as big."""
MAX_SHARE = 0.5
"""Parts keep cores below this share of a graph's nodes (a bigger part saves little)."""


@dataclass(frozen=True)
class Sample:
    """Node and edge numbers (the :class:`~nsil.asp.instance.Problem`'s) of a part."""

    core: frozenset[int]
    nodes: frozenset[int]
    edges: frozenset[int]


class _Numbered(Protocol):
    node_of: dict[int, tuple[int, str]]
    edge_label: dict[int, tuple[int, int]]
    edge_ends: dict[int, tuple[int, int]]
    root_node: dict[int, int]


def ladder(problem: _Numbered) -> list[Sample]:
    """Parts of growing size, each inside the next: cores of :data:`MIN_CORE`, twice that,
    ... nodes per graph, while below :data:`MAX_SHARE` of the biggest graph (none for
    graphs of fewer than ``2 * MIN_CORE`` nodes).

    A core is made of balls in breadth-first order around each graph's root and, for each
    label, around the first node (from the root) one of whose edges has it (so that every
    action is seen acting: a ball around the root alone can miss the kitchen's WAIT)."""
    sizes: dict[int, int] = {}
    for gi, _ in problem.node_of.values():
        sizes[gi] = sizes.get(gi, 0) + 1
    biggest = max(sizes.values(), default=0)
    out_edges: dict[int, list[int]] = {}
    acts: dict[int, set[int]] = {}
    for e, (src, _) in problem.edge_ends.items():
        out_edges.setdefault(src, []).append(e)
        acts.setdefault(src, set()).add(problem.edge_label[e][1])
    seeds: list[list[int]] = []
    for gi, root in problem.root_node.items():
        order = _breadth_first(root, sizes[gi - 1], out_edges, problem.edge_ends)
        mine = [root]
        for label in sorted({lab for g, lab in problem.edge_label.values() if g == gi}):
            first = next(n for n in order if label in acts.get(n, ()))
            if first not in mine:
                mine.append(first)
        seeds.append(mine)
    out = []
    core_size = MIN_CORE
    while core_size < MAX_SHARE * biggest:
        core: set[int] = set()
        for mine in seeds:
            ball = max(2, core_size // len(mine))
            for seed in mine:
                core.update(_breadth_first(seed, ball, out_edges, problem.edge_ends))
        nodes = core | {problem.edge_ends[e][1] for n in core for e in out_edges.get(n, [])}
        if len(nodes) < len(problem.node_of):
            edges = {e for e, (a, b) in problem.edge_ends.items() if a in nodes and b in nodes}
            out.append(Sample(frozenset(core), frozenset(nodes), frozenset(edges)))
        core_size *= 2
    return out


def _breadth_first(
    root: int, want: int, out_edges: dict[int, list[int]], ends: dict[int, tuple[int, int]]
) -> list[int]:
    """The first ``want`` nodes reached from ``root``, in breadth-first order."""
    order = [root]
    seen = {root}
    k = 0
    while k < len(order) and len(order) < want:
        for e in out_edges.get(order[k], []):
            m = ends[e][1]
            if m not in seen and len(order) < want:
                seen.add(m)
                order.append(m)
        k += 1
    return order
