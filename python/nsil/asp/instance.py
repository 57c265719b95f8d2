"""The learner's input as ASP facts: graphs, objects, entity hints, and a signature.

Nodes and edges get global numbers (1, 2, ...) across all graphs; objects are numbered per
graph, in the order of that graph's entity list. :class:`Problem` keeps the mapping back.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

from nsil.asp.sample import Sample
from nsil.asp.signature import Signature
from nsil.errors import GraphError
from nsil.graph import Graph


@dataclass
class GraphData:
    """One input graph with its objects and what the learner knows about its edges."""

    graph: Graph
    objects: list[str]
    root: str
    """The node the problem starts from (the one marked ``init``, else the first)."""
    node_ids: list[str] = field(default_factory=list)
    """Global node number - 1 - offset -> node id (filled by :class:`Problem`)."""
    hints: list[list[int]] = field(default_factory=list)
    """Per edge, the hinted objects (1-based object numbers), in parameter order."""
    constants: int = 0
    """The first ``constants`` objects may be named by schemas (numbered alike in every
    graph)."""


def root_of(graph: Graph) -> str:
    """The node marked ``init`` (by ``nsil.state_graph``, or the explorer), else the first."""
    for n in graph.nodes:
        if graph.node_attrs(n).get("init"):
            return n
    if not graph.nodes:
        raise GraphError("the graph has no nodes")
    return graph.nodes[0]


def check_reachable(graph: Graph, root: str) -> None:
    """Every node must be reachable from ``root``: the learned problem starts there."""
    seen = {root}
    stack = [root]
    while stack:
        n = stack.pop()
        for m in graph.successors(n):
            if m not in seen:
                seen.add(m)
                stack.append(m)
    missing = [n for n in graph.nodes if n not in seen]
    if missing:
        raise GraphError(
            f"{len(missing)} node(s) cannot be reached from the initial node {root!r} "
            f"(first: {missing[0]!r}); the learned problem could not induce them"
        )


class Problem:
    """Facts for one learning call and the numbering needed to read a model back."""

    def __init__(self, data: Sequence[GraphData], labels: Sequence[str]) -> None:
        self.data = list(data)
        self.labels = list(labels)
        self.node_of: dict[int, tuple[int, str]] = {}
        self.edge_of: dict[int, tuple[int, int]] = {}
        # Edge number -> (graph number, label index), for the per-signature facts.
        self.edge_label: dict[int, tuple[int, int]] = {}
        # Edge number -> (source node number, target node number).
        self.edge_ends: dict[int, tuple[int, int]] = {}
        self.root_node: dict[int, int] = {}
        """Graph number -> its root's node number."""
        label_index = {label: i for i, label in enumerate(self.labels)}
        self._graph_facts: list[str] = []
        self._node_facts: dict[int, str] = {}
        self._edge_facts: dict[int, str] = {}
        n = e = 0
        for gi, d in enumerate(self.data, start=1):
            lines = [f"graph({gi})."]
            ids: dict[str, int] = {}
            for node in d.graph.nodes:
                n += 1
                ids[node] = n
                self.node_of[n] = (gi - 1, node)
                self._node_facts[n] = f"node({gi},{n})."
            self.root_node[gi] = ids[d.root]
            lines += [f"obj({gi},{o})." for o in range(1, len(d.objects) + 1)]
            if gi == 1:
                lines += [f"const({o})." for o in range(1, d.constants + 1)]
            if any(d.hints):
                lines.append(f"named({gi}).")
            self._graph_facts += lines
            for k, edge in enumerate(d.graph.edges):
                e += 1
                self.edge_of[e] = (gi - 1, k)
                lab = label_index[edge.label]
                self.edge_label[e] = (gi, lab)
                src, tgt = ids[edge.source], ids[edge.target]
                self.edge_ends[e] = (src, tgt)
                facts = [f"edge({e},{src},{lab},{tgt}). egraph({e},{gi})."]
                for i, o in enumerate(d.hints[k] if d.hints else [], start=1):
                    facts.append(f"hint({e},{i},{o}).")
                self._edge_facts[e] = " ".join(facts)
        self.base = self._base(self._node_facts, self._edge_facts)

    def _base(self, nodes: Iterable[int], edges: Iterable[int]) -> str:
        return "\n".join(
            [
                *self._graph_facts,
                *(self._node_facts[n] for n in nodes),
                *(self._edge_facts[e] for e in edges),
            ]
        )

    def facts(self, sig: Signature, sample: Sample | None = None) -> str:
        """The base facts plus the signature's, and the parameter ranks for symmetry
        breaking; with ``sample``, only its part of the graphs (ranked among themselves)."""
        if sample is None:
            out = [self.base]
            edges: Iterable[int] = self.edge_label
        else:
            edges = sorted(sample.edges)
            out = [self._base(sorted(sample.nodes), edges), "sampled."]
            out += [f"core({n})." for n in sorted(sample.core)]
        for lab, k in enumerate(sig.action_arities):
            out.append(f"arity({lab},{k}).")
            if sig.constants:
                out.append(f"constants({lab}).")
        for p, a in enumerate(sig.predicate_arities, start=1):
            out.append(f"pred({p}). parity({p},{a}).")
        rank: dict[int, int] = {}
        for e in edges:
            gi, lab = self.edge_label[e]
            for i in range(1, sig.action_arities[lab] + 1):
                rank[gi] = rank.get(gi, 0) + 1
                out.append(f"rank({gi},{e},{i},{rank[gi]}).")
        out += [f"maxrank({gi},{r})." for gi, r in rank.items()]
        return "\n".join(out)
