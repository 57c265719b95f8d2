"""``nsil graph``: inspect, minimise (bisimulation), draw and compare state graphs."""

from __future__ import annotations

import argparse
import json
import sys
import time
from typing import Any

__all__ = ["add_parsers"]


def _describe(g: object) -> str:
    from nsil.graph import Graph

    assert isinstance(g, Graph)
    return f"{g.num_nodes} nodes, {g.num_edges} edges, labels {', '.join(g.labels) or '-'}"


def _cmd_graph_info(args: argparse.Namespace) -> int:
    from collections import Counter

    from nsil.bisimulation import is_minimal
    from nsil.graph import Graph

    g = Graph.load(args.graph)
    print(f"{args.graph}: {_describe(g)}")
    counts = Counter(e.label for e in g.edges)
    for label, n in sorted(counts.items()):
        print(f"  {label}: {n} edges")
    print(f"  minimal up to bisimulation: {is_minimal(g)}")
    return 0


def _cmd_graph_minimise(args: argparse.Namespace) -> int:
    from nsil.bisimulation import minimise
    from nsil.graph import Graph
    from nsil.outputs import Outputs

    with Outputs() as out:
        target = out.file(args.output)
        dot = out.file(args.dot) if args.dot is not None else None
        classes = out.file(args.classes) if args.classes is not None else None
        g = Graph.load(args.graph)
        t0 = time.perf_counter()
        m = minimise(g, initial=args.initial)
        dt = time.perf_counter() - t0
        out.put(target, m.graph.to_json())
        if dot is not None:
            out.put(dot, m.graph.to_dot())
        if classes is not None:
            out.put(classes, json.dumps(m.classes, indent=1) + "\n")
        out.commit()
    print(f"{args.graph}: {g.num_nodes} nodes, {g.num_edges} edges")
    print(
        f"minimised: {m.num_classes} classes, {m.graph.num_edges} edges "
        f"({g.num_nodes - m.num_classes} nodes merged) in {dt * 1e3:.2f} ms"
    )
    print(f"wrote {args.output}" + (f", {args.dot}" if args.dot else "")
          + (f", {args.classes}" if args.classes else ""))
    return 0


def _cmd_graph_dot(args: argparse.Namespace) -> int:
    from nsil.graph import Graph
    from nsil.outputs import Outputs

    with Outputs() as out:
        target = out.file(args.output) if args.output is not None else None
        g = Graph.load(args.graph)
        if target is None:
            sys.stdout.write(g.to_dot())
        else:
            out.put(target, g.to_dot())
            out.commit()
    return 0


def _cmd_graph_iso(args: argparse.Namespace) -> int:
    from nsil.graph import Graph
    from nsil.isomorphism import isomorphism

    a, b = Graph.load(args.a), Graph.load(args.b)
    m = isomorphism(a, b, timeout=args.timeout)
    if m is None:
        print(f"not isomorphic: {args.a} ({_describe(a)}) and {args.b} ({_describe(b)})")
        return 1
    print(f"isomorphic: {args.a} and {args.b} ({_describe(a)})")
    if args.mapping:
        print(json.dumps(m, indent=1))
    return 0


def add_parsers(sub: Any) -> None:
    from nsil.cli.args import seconds

    g = sub.add_parser("graph", help="inspect, minimise and compare state graphs")
    gs = g.add_subparsers(dest="graph_command", metavar="ACTION", required=True)

    info = gs.add_parser("info", help="summarise a graph file")
    info.add_argument("graph", help="graph JSON file")
    info.set_defaults(func=_cmd_graph_info)

    mn = gs.add_parser("minimise", aliases=["minimize"], help="minimise up to bisimulation")
    mn.add_argument("graph", help="graph JSON file")
    mn.add_argument("-o", "--output", required=True, help="where to write the quotient (JSON)")
    mn.add_argument("--initial", metavar="ATTR",
                    help="node attribute whose values must stay apart (e.g. role)")
    mn.add_argument("--dot", metavar="FILE", help="also write the quotient as DOT")
    mn.add_argument("--classes", metavar="FILE",
                    help="also write the map node id -> class node id (JSON)")
    mn.set_defaults(func=_cmd_graph_minimise)

    dot = gs.add_parser("dot", help="convert a graph to Graphviz DOT")
    dot.add_argument("graph", help="graph JSON file")
    dot.add_argument("-o", "--output", help="DOT file (default: standard output)")
    dot.set_defaults(func=_cmd_graph_dot)

    iso = gs.add_parser("iso", help="test two graphs for labelled isomorphism (exit 1 if not)")
    iso.add_argument("a")
    iso.add_argument("b")
    iso.add_argument("--mapping", action="store_true", help="print the node mapping")
    iso.add_argument("--timeout", type=seconds, metavar="SECONDS", help="time limit")
    iso.set_defaults(func=_cmd_graph_iso)
