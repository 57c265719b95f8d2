"""nsil's minimisation against a published partition-refinement library and a naive one.

All run in this process, on the same seeded random graphs (10 out-edges per node, 4 labels;
and a replicated family whose quotient has 1,000 classes), and must find the same number of
classes:

- ``nsil-1core``: ``nsil.minimise`` (refinement plus the quotient graph) with the process
  pinned to one core (its signature rounds then run on one thread, as the peers do);
- ``nsil``: the same with every core (signatures of large graphs on up to 8 threads);
- ``bispy``: BisPy's Paige-Tarjan (PyPI ``BisPy``, pure Python, on a networkx ``DiGraph``).
  It refines unlabelled graphs, so each labelled edge ``s -a-> t`` goes through a node
  ``(a, t)`` whose initial block is its label (the standard reduction: two states are
  bisimilar in the labelled graph exactly when they are in this one); its time excludes
  building that graph;
- ``naive``: signature refinement in plain Python over a networkx ``MultiDiGraph`` (each
  round, every node's block and its set of (label, successor block) pairs), the baseline of
  what a straightforward implementation costs; its time excludes the conversion.

Every one is timed ``--repeat`` times (median), the peers pinned to the same one core as
``nsil-1core``. The naive refinement is skipped above ``--peer-limit`` nodes (pure Python at
10^6 nodes takes minutes and gigabytes), BisPy above ``--bispy-limit`` (at 10^5 nodes its
reduced graph has about 4 * 10^5 nodes, and one run takes minutes).

    python benches/bisim_vs_peers.py                 # 10^4 and 10^5 nodes
    python benches/bisim_vs_peers.py --sizes 100000 --repeat 1 --bispy-limit 100000
    python benches/bisim_vs_peers.py --sizes 1000000 --peer-limit 0   # nsil alone at 10^6
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import json
import os
import statistics
import time
from collections.abc import Callable, Iterator
from typing import Any

import networkx

import nsil
from nsil import _core

OUT_DEGREE = 10
LABELS = 4
CORE = 1_000
ONE_CORE = {0}
"""The core the single-threaded runs are pinned to."""


@contextlib.contextmanager
def pinned(cores: set[int] | None) -> Iterator[None]:
    """This process on ``cores`` only (None: as it was) while the block runs."""
    before = os.sched_getaffinity(0)
    if cores is not None:
        os.sched_setaffinity(0, cores)
    try:
        yield
    finally:
        os.sched_setaffinity(0, before)


def naive_refinement(g: networkx.MultiDiGraph) -> int:
    """Coarsest bisimulation by naive signature refinement; returns the number of classes."""
    block = dict.fromkeys(g, 0)
    count = 1
    while True:
        ids: dict[object, int] = {}
        new = {}
        for v in g:
            sig = (block[v], frozenset((d, block[t]) for _, t, d in g.out_edges(v, data="label")))
            new[v] = ids.setdefault(sig, len(ids))
        if len(ids) == count:
            return count
        block, count = new, len(ids)


def to_multidigraph(g: nsil.Graph) -> networkx.MultiDiGraph:
    nx = networkx.MultiDiGraph()
    nx.add_nodes_from(g.nodes)
    nx.add_edges_from((e.source, e.target, {"label": e.label}) for e in g.edges)
    return nx


def to_bispy(g: nsil.Graph) -> tuple[networkx.DiGraph, list[list[int]], int]:
    """The unlabelled graph BisPy refines, its initial partition (the states; one block per
    label for the edge nodes) and the number of states (nodes ``0 .. n - 1``)."""
    index = {v: i for i, v in enumerate(g.nodes)}
    n = len(index)
    via: dict[tuple[str, int], int] = {}
    arcs = []
    for e in g.edges:
        t = index[e.target]
        mid = via.setdefault((e.label, t), n + len(via))
        arcs.append((index[e.source], mid))
    dg = networkx.DiGraph()
    dg.add_nodes_from(range(n + len(via)))
    dg.add_edges_from(arcs)
    dg.add_edges_from((mid, t) for (_, t), mid in via.items())
    by_label: dict[str, list[int]] = {}
    for (label, _), mid in via.items():
        by_label.setdefault(label, []).append(mid)
    return dg, [list(range(n)), *by_label.values()], n


def bispy_refinement(dg: networkx.DiGraph, initial: list[list[int]], n: int) -> int:
    from bispy import Algorithms, compute_maximum_bisimulation

    blocks = compute_maximum_bisimulation(dg, initial, Algorithms.PaigeTarjan)
    return sum(1 for b in blocks if b and min(b) < n)


def timed(repeat: int, f: Callable[[], Any]) -> tuple[float, Any]:
    """Median wall time of ``repeat`` calls, and the last result. The previous result is
    freed, and garbage collected, before each timed call, so freeing it is not charged."""
    times, result = [], None
    for _ in range(repeat):
        result = None
        gc.collect()
        t = time.perf_counter()
        result = f()
        times.append(time.perf_counter() - t)
    return statistics.median(times), result


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", default="10000,100000", help="comma-separated node counts")
    ap.add_argument("--repeat", type=int, default=3, help="timed runs of each (median)")
    ap.add_argument("--peer-limit", type=int, default=100_000,
                    help="largest graph (nodes) the naive refinement runs on")
    ap.add_argument("--bispy-limit", type=int, default=10_000,
                    help="largest graph (nodes) BisPy runs on")
    ap.add_argument("--json", help="also write the rows to this JSON file")
    args = ap.parse_args()
    try:
        import bispy  # noqa: F401
    except ImportError:
        raise SystemExit('BisPy is not installed: pip install ".[bench]"') from None
    rows = []
    cols = ("nsil-1core", "nsil", "bispy", "naive")
    print(f"{'graph':<12}{'nodes':>10}{'edges':>11}{'classes':>9}"
          + "".join(f"{c + ' s':>14}" for c in cols) + f"{'bispy/1core':>13}{'naive/1core':>13}")
    for n in (int(s) for s in args.sizes.split(",")):
        for family in ("random", "replicated"):
            if family == "random":
                core = _core.random_graph(n, OUT_DEGREE, LABELS, 42)
            else:
                core = _core.replicated_graph(CORE, max(1, n // CORE), OUT_DEGREE, LABELS, 42)
            g = nsil.Graph._wrap(core)
            row: dict[str, Any] = {"graph": family, "nodes": g.num_nodes, "edges": g.num_edges,
                                   "repeat": args.repeat}
            with pinned(ONE_CORE):
                row["nsil-1core"], m = timed(args.repeat, lambda g=g: nsil.minimise(g))
            row["nsil"], _ = timed(args.repeat, lambda g=g: nsil.minimise(g))
            row["classes"] = m.num_classes
            if g.num_nodes <= args.bispy_limit:
                dg, initial, states = to_bispy(g)
                with pinned(ONE_CORE):
                    row["bispy"], found = timed(
                        args.repeat,
                        lambda dg=dg, initial=initial, states=states: bispy_refinement(
                            dg, initial, states))
                if found != m.num_classes:
                    raise SystemExit(f"disagreement: bispy {found}, nsil {m.num_classes}")
                del dg
            if g.num_nodes <= args.peer_limit:
                mg = to_multidigraph(g)
                with pinned(ONE_CORE):
                    row["naive"], found = timed(args.repeat, lambda mg=mg: naive_refinement(mg))
                if found != m.num_classes:
                    raise SystemExit(f"disagreement: naive {found}, nsil {m.num_classes}")
                del mg
            rows.append(row)
            cells = "".join(f"{row[c]:>14.3f}" if c in row else f"{'-':>14}" for c in cols)
            ratios = "".join(f"{row[c] / row['nsil-1core']:>12.0f}x" if c in row else f"{'-':>13}"
                             for c in ("bispy", "naive"))
            print(f"{family:<12}{row['nodes']:>10}{row['edges']:>11}{row['classes']:>9}"
                  f"{cells}{ratios}", flush=True)
    print(f"\nmedian of {args.repeat} runs each, in this process; ratios against nsil-1core")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)


if __name__ == "__main__":
    main()
