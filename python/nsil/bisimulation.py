"""Minimisation up to bisimulation: merge the states whose futures cannot be told apart.

Two nodes are bisimilar when every labelled move of one is matched by a move of the other with
the same label into bisimilar states. :func:`minimise` computes the coarsest bisimulation (in
Rust, by partition refinement, O(m log n)) and the quotient graph.

With a single label and no dead ends, every node is bisimilar to every other: the Towers of
Hanoi state graph (one ``MOVE`` label) collapses to one node. Pass ``initial`` to say which
nodes are known to differ (the start and goal pictures, for instance) and they, and everything
their distinction implies, stay apart.
"""

from __future__ import annotations

from collections.abc import Hashable, Mapping

from nsil import _core
from nsil.graph import Graph, expect

__all__ = ["Minimised", "bisimilar", "is_minimal", "minimise"]


class Minimised:
    """The result of :func:`minimise`: the quotient graph and the map from nodes to classes."""

    __slots__ = ("_class_of", "_classes", "_source", "graph")

    def __init__(self, graph: Graph, source: Graph, class_of: list[int]) -> None:
        self.graph = graph
        """The quotient: one node per class (id and attributes of the class's first node), one
        edge per distinct (class, label, class) (attributes of the first such edge)."""
        self._source = source
        self._class_of = class_of
        self._classes: dict[str, str] | None = None

    @property
    def num_classes(self) -> int:
        """Number of bisimulation classes."""
        return self.graph.num_nodes

    @property
    def class_of(self) -> list[int]:
        """The class (node index in :attr:`graph`) of each original node, in node order."""
        return list(self._class_of)

    @property
    def classes(self) -> dict[str, str]:
        """For every original node id, the id of its class's node in :attr:`graph`."""
        if self._classes is None:
            ids = self.graph.nodes
            self._classes = {
                n: ids[c] for n, c in zip(self._source.nodes, self._class_of, strict=True)
            }
        return self._classes

    def members(self) -> dict[str, list[str]]:
        """For every class node id, the original node ids it stands for (in node order)."""
        out: dict[str, list[str]] = {c: [] for c in self.graph.nodes}
        for node, c in self.classes.items():
            out[c].append(node)
        return out

    def __repr__(self) -> str:
        return f"<nsil.Minimised: {self._source.num_nodes} nodes -> {self.num_classes} classes>"


def minimise(
    graph: Graph, initial: Mapping[str, Hashable] | str | None = None
) -> Minimised:
    """The quotient of ``graph`` by its coarsest bisimulation.

    ``initial`` optionally says which nodes may never be merged: a mapping from node id to any
    hashable key (nodes with different keys stay apart; nodes it does not mention share one
    key), or the name of a node attribute whose values serve as keys (nodes without it share
    one key).
    """
    from nsil.errors import GraphError, InputTypeError

    expect(graph)
    keys: list[int] | None = None
    if initial is not None:
        ids: dict[object, int] = {}
        if isinstance(initial, str):
            attrs = [graph.node_attrs(n) for n in graph.nodes]
            if attrs and not any(initial in a for a in attrs):
                raise GraphError(f"no node has the attribute {initial!r} to keep nodes apart by")
            values = [_hashable(a.get(initial)) for a in attrs]
        elif isinstance(initial, Mapping):
            unknown = [n for n in initial if n not in graph]
            if unknown:
                raise GraphError(f"initial partition names unknown node {unknown[0]!r}")
            values = [initial.get(n) for n in graph.nodes]
        else:
            raise InputTypeError(
                "initial must be a mapping from node id to key or a node attribute's name, "
                f"not {type(initial).__name__}"
            )
        try:
            keys = [ids.setdefault(v, len(ids)) for v in values]
        except TypeError:
            raise InputTypeError("the initial partition's keys must be hashable") from None
    core, class_of = _core.minimise(graph._g, keys)
    return Minimised(Graph._wrap(core), graph, class_of)


def _hashable(v: object) -> Hashable:
    """JSON values as hashable keys (lists and objects become their canonical JSON text)."""
    if isinstance(v, (list, dict)):
        import json

        return json.dumps(v, sort_keys=True)
    return v


def is_minimal(graph: Graph) -> bool:
    """Whether no two distinct nodes of ``graph`` are bisimilar."""
    return _core.is_minimal(expect(graph)._g)


def bisimilar(a: Graph, b: Graph) -> bool:
    """Whether every node of ``a`` is bisimilar to some node of ``b`` and vice versa
    (labels compared by name)."""
    return _core.bisimilar(expect(a, "a")._g, expect(b, "b")._g)
