"""Isomorphism of labelled multigraphs, node for node.

Used to verify learned domains: the state graph a learned PDDL domain induces must be
isomorphic to the demonstrated graph. Labels are compared by name and parallel edges count.

Colour refinement settles most graphs in near-linear time (a 100,000-node cycle in well under
a second), but highly regular graphs that are not isomorphic can take exponential time, as
with every known algorithm: ``timeout`` (seconds) bounds a call, raising
:class:`nsil.errors.TimeLimitExceeded`, and Ctrl-C stops one within a fraction of a second.
"""

from __future__ import annotations

from nsil import _core
from nsil.graph import Graph, expect

__all__ = ["isomorphic", "isomorphism"]


def isomorphism(a: Graph, b: Graph, *, timeout: float | None = None) -> dict[str, str] | None:
    """A label-preserving isomorphism from ``a`` to ``b`` as ``{a node id: b node id}``, or
    ``None`` when the graphs are not isomorphic. Raises
    :class:`nsil.errors.TimeLimitExceeded` (``stage="isomorphism"``) once ``timeout``
    seconds pass without an answer."""
    image = _core.isomorphism(expect(a, "a")._g, expect(b, "b")._g, timeout)
    if image is None:
        return None
    b_ids = b.nodes
    return {n: b_ids[i] for n, i in zip(a.nodes, image, strict=True)}


def isomorphic(a: Graph, b: Graph, *, timeout: float | None = None) -> bool:
    """Whether ``a`` and ``b`` are isomorphic as labelled multigraphs (``timeout`` as for
    :func:`isomorphism`)."""
    return _core.isomorphism(expect(a, "a")._g, expect(b, "b")._g, timeout) is not None

