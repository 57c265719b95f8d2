"""``nsil learn``: a PDDL domain from state graphs (clingo), with a live line of the
signatures tried."""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

__all__ = ["add_parsers"]


def _cmd_learn(args: argparse.Namespace) -> int:
    from rich.console import Console
    from rich.live import Live
    from rich.text import Text

    from nsil.asp import fit_instance, learn_domain
    from nsil.asp.model import check_folder
    from nsil.errors import InputError
    from nsil.graph import Graph
    from nsil.outputs import Outputs

    folder = check_folder(args.output)
    graphs = [Graph.load(g) for g in args.graphs]
    checks = [Graph.load(g) for g in args.verify or []]
    entities: list[list[str]] | None = None
    if args.entities:
        lists = [[x.strip() for x in e.split(",")] for e in args.entities]
        if any(not x for names in lists for x in names):
            raise InputError("--entities needs comma-separated names, none of them empty")
        if len(lists) not in (1, len(graphs)):
            raise InputError(
                f"--entities is given {len(lists)} times for {len(graphs)} graphs: give it "
                "once for all of them or once per graph"
            )
        entities = lists * len(graphs) if len(lists) == 1 else lists
    console = Console(stderr=True)
    start = time.monotonic()
    state = {"signature": "-", "index": 0, "models": 0}

    def line() -> Text:
        return Text(
            f"signature {state['index']}: {state['signature']}  models {state['models']}  "
            f"{time.monotonic() - start:6.1f} s"
        )

    with Live(line(), console=console, refresh_per_second=4, transient=True) as live:

        def progress(event: dict[str, object]) -> None:
            if event["event"] == "signature":
                state["signature"] = str(event["signature"])
                state["index"] = int(str(event["index"]))
                state["models"] = 0
            elif event["event"] == "model":
                state["models"] = int(str(event["models"]))
            live.update(line())

        learned = learn_domain(
            graphs,
            entities,
            max_predicates=args.max_predicates,
            max_predicate_arity=args.max_predicate_arity,
            max_action_arity=args.max_action_arity,
            timeout=args.timeout,
            threads=args.threads,
            max_merged=args.max_merged,
            max_missing=args.max_missing,
            progress=progress,
        )
    st = learned.stats
    print(
        f"learned {len(learned.predicates)} predicates, {len(learned.actions)} actions in "
        f"{st.seconds:.2f} s ({st.signatures_tried} signatures, {st.signatures_refuted} "
        f"refuted; optimal {'proven' if st.proven_optimal else 'not proven'}); "
        f"verified on {len(graphs)} graph(s)"
    )
    for gi, groups in enumerate(st.merged):
        for group in groups:
            print(f"graph {gi}: took {', '.join(group)} as one state")
    for gi, extra in enumerate(st.missing):
        for tr in extra:
            target = tr["target"] or "a state not in the graph"
            print(
                f"graph {gi}: missing {tr['label']}({', '.join(tr['args'])}) "
                f"from {tr['source']} to {target}"
            )
    for path, big in zip(args.verify or [], checks, strict=True):
        t = time.monotonic()
        fit_instance(learned, big, timeout=args.timeout, threads=args.threads)
        print(f"generalises to {path}: an instance induces it ({time.monotonic() - t:.2f} s)")
    with Outputs() as out:
        written = learned.save(folder, outputs=out)
        out.commit()
    for p in written:
        print(f"wrote {p}")
    if not args.quiet:
        sys.stdout.write(learned.domain_pddl)
    return 0


def add_parsers(sub: Any) -> None:
    from nsil.asp.limits import MAX_PREDICATES, MAX_THREADS
    from nsil.cli.args import count, seconds

    le = sub.add_parser("learn", help="learn a PDDL domain from state graphs (clingo)")
    le.add_argument("graphs", nargs="+", metavar="GRAPH", help="graph JSON files")
    le.add_argument("-o", "--output", required=True, help="folder for domain.pddl, problems, JSON")
    le.add_argument("--entities", action="append", metavar="A,B,...",
                    help="objects (comma-separated); once for all graphs or once per graph; "
                    "default: the entities named by the edges' 'entities' attribute")
    le.add_argument("--verify", action="append", metavar="GRAPH",
                    help="also check that the domain has an instance inducing this graph")
    le.add_argument("--max-predicates", type=count(1, MAX_PREDICATES), default=4,
                    metavar=f"1..{MAX_PREDICATES}")
    le.add_argument("--max-predicate-arity", type=count(0, 3), default=2, metavar="0..3")
    le.add_argument("--max-action-arity", type=count(0, 3), default=3, metavar="0..3")
    le.add_argument("--max-merged", type=count(0), default=0, metavar="K",
                    help="tolerate up to K node pairs that are one state seen twice")
    le.add_argument("--max-missing", type=count(0), default=0, metavar="K",
                    help="tolerate up to K transitions missing from the graphs")
    le.add_argument("--timeout", type=seconds, default=600.0, metavar="SECONDS",
                    help="time limit for the whole search, clingo's grounding included")
    le.add_argument("--threads", type=count(1, MAX_THREADS), default=1,
                    metavar=f"1..{MAX_THREADS}",
                    help="clingo threads (more can be faster; one is reproducible)")
    le.add_argument("-q", "--quiet", action="store_true", help="do not print the domain")
    le.set_defaults(func=_cmd_learn)
