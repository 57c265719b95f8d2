"""Shared fixtures for the Python test suite."""

from __future__ import annotations

import signal

import pytest

from nsil import Graph
from nsil.examples import hanoi_graph

# A test run started in the background of a non-interactive shell (`bash .ci/run &`)
# inherits SIGINT ignored, and so would every command the tests start, since Python keeps an
# ignored SIGINT ignored: the tests that press Ctrl-C on a command would see it ignored.
# With Python's own handler here, a command started from the tests gets SIGINT's default.
if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

TINY_POLICY = dict(horizon=8, n_obs=2, n_action=4, width=32, layers=1, heads=2)
"""Policy sizes small enough to train in seconds (tests add their own training settings)."""


@pytest.fixture
def hanoi33() -> Graph:
    """The Towers of Hanoi state graph, 3 disks on 3 pegs (27 nodes, 78 edges)."""
    return hanoi_graph(3, 3)


def naive_bisimulation(g: Graph, initial: dict[str, object] | None = None) -> dict[str, int]:
    """Coarsest bisimulation by fixed-point signature refinement, in pure Python: the
    reference the Rust implementation is checked against."""
    nodes = g.nodes
    cls = {n: (initial or {}).get(n) for n in nodes}
    renum: dict[object, int] = {}
    cls = {n: renum.setdefault(cls[n], len(renum)) for n in nodes}
    succ: dict[str, list[tuple[str, str]]] = {n: [] for n in nodes}
    for e in g.edges:
        succ[e.source].append((e.label, e.target))
    while True:
        sigs = {n: (cls[n], frozenset((lab, cls[t]) for lab, t in succ[n])) for n in nodes}
        table: dict[object, int] = {}
        new = {n: table.setdefault(sigs[n], len(table)) for n in nodes}
        if len(set(new.values())) == len(set(cls.values())):
            return new
        cls = new
