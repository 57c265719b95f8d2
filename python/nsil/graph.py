"""The labelled transition graph of high-level states.

A :class:`Graph` is a directed multigraph: nodes are high-level states with a unique string id
and optional JSON attributes (a snapshot reference, for instance); edges are skill transitions
with a label (the skill's name) and optional JSON attributes (the entities a demonstration
manipulated, say). Storage and algorithms are in Rust (``nsil._core``); this class is the
typed Python face of it.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Iterator, Mapping
from typing import TYPE_CHECKING, Any, NamedTuple

from nsil import _core
from nsil.errors import EdgeIndexError, InputError, InputTypeError
from nsil.outputs import check_file

if TYPE_CHECKING:
    import networkx  # type: ignore[import-untyped]

__all__ = ["Edge", "Graph"]


class Edge(NamedTuple):
    """One transition: ``source --label--> target``."""

    source: str
    target: str
    label: str


def _loads(text: str) -> dict[str, Any]:
    value: dict[str, Any] = json.loads(text)
    return value


def _dumps(attrs: Mapping[str, Any]) -> str | None:
    if not isinstance(attrs, Mapping):
        raise InputTypeError(f"attributes must be a mapping, not {type(attrs).__name__}")
    if not attrs:
        return None
    try:
        return json.dumps(dict(attrs), allow_nan=False)
    except TypeError as e:
        raise InputTypeError(f"attributes must be JSON-serialisable: {e}") from None
    except ValueError as e:  # NaN or infinity, which JSON cannot hold
        raise InputError(f"attributes must be JSON-serialisable: {e}") from None


def _text(value: object, what: str) -> str:
    """``value`` if it is a string: ids and labels are text (a number is a TypeError)."""
    if not isinstance(value, str):
        raise InputTypeError(f"{what} must be a string, not {type(value).__name__}")
    return value


def _items(value: object, what: str) -> list[Any]:
    """An iterable (not a string) as a list."""
    if isinstance(value, (str, bytes)) or not isinstance(value, Iterable):
        raise InputTypeError(f"{what} must be an iterable of items, not {type(value).__name__}")
    return list(value)


def _path(value: object) -> str:
    """A file path as text (``str`` or ``os.PathLike``)."""
    if isinstance(value, (str, os.PathLike)):
        path = os.fspath(value)
        if isinstance(path, str):
            return path
    raise InputTypeError(f"a path must be a str or os.PathLike, not {type(value).__name__}")


class Graph:
    """A labelled directed multigraph of high-level states.

    >>> g = Graph()
    >>> g.add_node("s0", snapshot="s0.png")
    >>> g.add_node("s1")
    >>> g.add_edge("s0", "s1", "MOVE", entities=["cube1"])
    >>> g.num_nodes, g.num_edges, g.labels
    (2, 1, ['MOVE'])
    """

    __slots__ = ("_g",)

    def __init__(self, *, attrs: Mapping[str, Any] | None = None) -> None:
        self._g = _core.Graph(_dumps(attrs or {}))

    @classmethod
    def _wrap(cls, core: _core.Graph) -> Graph:
        g = cls.__new__(cls)
        g._g = core
        return g

    # -- building -----------------------------------------------------------------------------

    def add_node(self, id: str, **attrs: Any) -> None:
        """Adds a node; raises :class:`nsil.errors.GraphError` if ``id`` is taken or empty."""
        self._g.add_node(_text(id, "a node id"), _dumps(attrs))

    def add_edge(self, source: str, target: str, label: str, **attrs: Any) -> None:
        """Adds an edge between existing nodes (parallel edges and self-loops are allowed)."""
        self._g.add_edge(
            _text(source, "source"), _text(target, "target"), _text(label, "label"), _dumps(attrs)
        )

    @classmethod
    def from_edges(
        cls, edges: Iterable[tuple[str, str, str]], *, nodes: Iterable[str] = ()
    ) -> Graph:
        """A graph from ``(source, target, label)`` triples; nodes are created as they appear
        (``nodes`` adds isolated ones, or fixes the node order)."""
        g = cls()
        for n in _items(nodes, "nodes"):
            g.add_node(n)
        for k, edge in enumerate(_items(edges, "edges")):
            if not isinstance(edge, (tuple, list)) or len(edge) != 3:
                raise InputTypeError(
                    f"edge {k} must be a (source, target, label) triple, not {edge!r}"
                )
            s, t, label = edge
            for n in (s, t):
                if n not in g:
                    g.add_node(n)
            g.add_edge(s, t, label)
        return g

    # -- querying -----------------------------------------------------------------------------

    @property
    def num_nodes(self) -> int:
        """Number of nodes."""
        return self._g.num_nodes

    @property
    def num_edges(self) -> int:
        """Number of edges, parallel edges counted separately."""
        return self._g.num_edges

    @property
    def nodes(self) -> list[str]:
        """Node ids in insertion order."""
        return self._g.node_ids()

    @property
    def edges(self) -> list[Edge]:
        """Edges in insertion order."""
        return [Edge(*e) for e in self._g.edge_list()]

    @property
    def labels(self) -> list[str]:
        """Distinct edge labels in first-use order."""
        return self._g.labels()

    @property
    def attrs(self) -> dict[str, Any]:
        """Graph-level metadata (a copy; assign to replace it)."""
        return _loads(self._g.attrs_json)

    @attrs.setter
    def attrs(self, value: Mapping[str, Any]) -> None:
        self._g.attrs_json = _dumps(value) or "{}"

    def node_attrs(self, id: str) -> dict[str, Any]:
        """A copy of a node's attributes."""
        return _loads(self._g.node_attrs_json(_text(id, "a node id")))

    def set_node_attrs(self, id: str, **attrs: Any) -> None:
        """Replaces a node's attributes."""
        self._g.set_node_attrs_json(_text(id, "a node id"), _dumps(attrs) or "{}")

    def edge_attrs(self, index: int) -> dict[str, Any]:
        """A copy of the attributes of the edge at ``index`` (insertion order)."""
        if isinstance(index, bool) or not isinstance(index, int):
            raise InputTypeError(f"an edge index must be an int, not {type(index).__name__}")
        if not 0 <= index < self._g.num_edges:
            raise EdgeIndexError(
                f"edge index {index} out of range (the graph has {self.num_edges} edges)"
            )
        return _loads(self._g.edge_attrs_json(index))

    def successors(self, id: str, label: str | None = None) -> list[str]:
        """Targets of ``id``'s out-edges (with ``label`` only, if given), in edge order."""
        out = self._g.out_edges(_text(id, "a node id"))
        return [t for lab, t in out if label is None or lab == label]

    def out_edges(self, id: str) -> list[Edge]:
        """``id``'s out-edges in edge order."""
        return [Edge(id, t, lab) for lab, t in self._g.out_edges(_text(id, "a node id"))]

    def __len__(self) -> int:
        return self._g.num_nodes

    def __contains__(self, id: object) -> bool:
        return isinstance(id, str) and self._g.has_node(id)

    def __iter__(self) -> Iterator[str]:
        return iter(self._g.node_ids())

    def __repr__(self) -> str:
        return (
            f"<nsil.Graph: {self.num_nodes} nodes, {self.num_edges} edges, "
            f"labels {self.labels}>"
        )

    def copy(self) -> Graph:
        """An independent copy."""
        return Graph._wrap(self._g.copy())

    # -- I/O ----------------------------------------------------------------------------------

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Graph:
        """Reads a JSON graph file.

        Raises :class:`nsil.errors.GraphFormatError` (with path, line, column and reason) when
        the file is malformed, and ``FileNotFoundError``/``OSError`` when it cannot be read.
        """
        return cls._wrap(_core.Graph.load(_path(path)))

    @classmethod
    def from_json(cls, text: str) -> Graph:
        """Parses a graph from JSON text (see :meth:`load`)."""
        return cls._wrap(_core.Graph.from_json(_text(text, "JSON text")))

    def to_json(self) -> str:
        """The graph as JSON text (format ``nsil-graph``, version 1)."""
        return self._g.to_json()

    def save(self, path: str | os.PathLike[str]) -> None:
        """Writes the graph as JSON, atomically (the file is complete or untouched)."""
        check_file(path)
        self._g.save(_path(path))

    def to_dot(self) -> str:
        """The graph in Graphviz DOT syntax."""
        return self._g.to_dot()

    def save_dot(self, path: str | os.PathLike[str]) -> None:
        """Writes the graph as DOT, atomically."""
        check_file(path)
        self._g.save_dot(_path(path))

    def to_networkx(self) -> networkx.MultiDiGraph:
        """The graph as a ``networkx.MultiDiGraph`` (needs networkx installed): node
        attributes as node data, the label and attributes of each edge as edge data."""
        import networkx

        g = networkx.MultiDiGraph(**self.attrs)
        for n in self.nodes:
            g.add_node(n, **self.node_attrs(n))
        for i, e in enumerate(self.edges):
            g.add_edge(e.source, e.target, label=e.label, **self.edge_attrs(i))
        return g


def expect(value: object, name: str = "graph") -> Graph:
    """``value`` if it is a :class:`Graph`; :class:`nsil.errors.InputTypeError` otherwise
    (rather than an ``AttributeError`` from deep inside): the check of every function that
    takes a graph."""
    if not isinstance(value, Graph):
        raise InputTypeError(f"{name} must be an nsil.Graph, not {type(value).__name__}")
    return value
