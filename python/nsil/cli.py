"""The ``nsil`` command line.

Subcommands import what they need when they run, so ``nsil --help``, ``nsil plan`` and the
graph commands start fast. Exit status: 0 success, 1 no plan (or an invalid plan, or no
domain within the learner's bounds), 2 bad input.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

__all__ = ["main"]


def _version() -> str:
    from nsil import __version__

    return __version__


def _cmd_demo(args: argparse.Namespace) -> int:
    from nsil.demo import run_demo

    s = run_demo(args.output)
    print(f"nsil demo: {Path(str(s['input'])).name}")
    print(
        f"  input      {s['input_nodes']} nodes, {s['input_edges']} edges "
        "(two unmatched demonstration sessions of Hanoi 3x3)"
    )
    print(
        f"  minimised  {s['classes']} classes, {s['quotient_edges']} edges "
        f"in {float(str(s['seconds'])) * 1e3:.2f} ms"
    )
    ok = bool(s["isomorphic_to_hanoi_3x3"]) and bool(s["classes_are_states"])
    ok = ok and bool(s["plan_valid"]) and s["plan_length"] == 7
    print(f"  verified   isomorphic to the Hanoi 3x3 state graph: {s['isomorphic_to_hanoi_3x3']}")
    print(f"             every class holds the copies of one state: {s['classes_are_states']}")
    print(
        f"  learned    PDDL domain with {s['predicates']} predicate(s), {s['actions']}, in "
        f"{float(str(s['learn_seconds'])):.1f} s (clingo; simplest proven: "
        f"{s['proven_optimal']}; its induced graph verified)"
    )
    print(
        f"  planned    start -> goal: {s['plan_length']} moves (optimal: 7), "
        f"valid: {s['plan_valid']}"
    )
    print(
        f"  wrote      {s['out_dir']}/hanoi-3x3-minimal.json, .dot, classes.json, learned/, "
        "plan.txt"
    )
    if args.no_robot:
        return 0 if ok else 1
    return _demo_robot(args.output, args.seed) if ok else 1


def _demo_robot(out: str, seed: int = 0) -> int:
    """The demo's second half: the learned skills solve the shipped task (Hanoi 3x3: the
    tower from the first peg to the third) in the simulator."""
    from nsil.demo import run_robot

    print("nsil demo: the robot (robosuite, shipped skills trained from 5 MOVE demonstrations)")
    count = [0]

    def moved(op: Any) -> None:
        count[0] += 1
        what = "ok" if op.success else f"missed: reached {op.reached or 'no known state'}"
        print(
            f"  move {count[0]:<2}     {op.label}({', '.join(op.args)}) in {sum(op.steps)} "
            f"control steps: {what}",
            flush=True,
        )

    r = run_robot(out, seed=seed, on_operator=moved)
    print(
        f"  domain     learned from the explored graph ({r['graph_nodes']} states, "
        f"{r['graph_edges']} moves) in {float(str(r['learn_seconds'])):.1f} s"
    )
    print(
        f"  solved     {r['success']}: {r['moves']} moves ({r['moves_missed']} missed), "
        f"{r['plans']} plan(s), {r['control_steps']} control steps in "
        f"{float(str(r['seconds'])):.0f} s" + ("" if r["success"] else f" [{r['reason']}]")
    )
    print(f"  wrote      {out}/robot-start.png, robot-end.png, robot.json")
    return 0 if r["success"] else 1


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


def _cmd_plan(args: argparse.Namespace) -> int:
    from nsil.outputs import Outputs
    from nsil.planning import plan

    with Outputs() as out:
        target = out.file(args.output) if args.output is not None else None
        p = plan(args.domain, args.problem, search=args.search, heuristic=args.heuristic,
                 timeout=args.timeout)
        if target is not None:
            out.put(target, p.to_ipc())
            out.commit()
    if not args.quiet:
        sys.stdout.write(p.to_ipc())
    print(f"; {p.summary()}", file=sys.stdout if not args.quiet else sys.stderr)
    if target is not None:
        print(f"; wrote {args.output}", file=sys.stderr)
    return 0


def _cmd_validate(args: argparse.Namespace) -> int:
    from nsil.planning import validate

    n = validate(args.domain, args.problem, Path(args.plan))
    print(f"valid: {args.plan} solves {args.problem} in {n} steps")
    return 0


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


def _parser() -> argparse.ArgumentParser:
    from nsil.asp.learner import MAX_PREDICATES, MAX_THREADS
    from nsil.cli_args import Parser, count, seconds
    from nsil.cli_args import seed as seed_arg

    p = Parser(
        prog="nsil",
        description="Neuro-symbolic imitation learning: graphs of demonstrated states, "
        "learned PDDL domains, planning and learned skills.",
    )
    p.add_argument("--version", action="version", version=f"nsil {_version()}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", required=True)

    d = sub.add_parser("demo", help="run the main job on the embedded default example")
    d.add_argument(
        "-o", "--output", default="nsil-demo", help="output folder (default: %(default)s)"
    )
    d.add_argument(
        "--no-robot",
        action="store_true",
        help="stop after planning (skip solving the task with the robot in the simulator)",
    )
    d.add_argument(
        "--seed",
        type=seed_arg,
        default=0,
        help="seed of the robot half's scene layout and the policies' sampling noise "
        "(default: %(default)s)",
    )
    d.set_defaults(func=_cmd_demo)

    pl = sub.add_parser("plan", help="find a plan for a PDDL problem (FF-style planner)")
    pl.add_argument("domain", help="PDDL domain file")
    pl.add_argument("problem", help="PDDL problem file")
    pl.add_argument("-o", "--output", help="also write the plan (IPC format) to this file")
    pl.add_argument("--search", choices=["ff", "ehc", "gbfs", "optimal"], default="ff",
                    help="ff: hill-climbing then best-first (default); ehc; gbfs; "
                         "optimal: A* for a shortest plan (small tasks)")
    pl.add_argument("--heuristic", choices=["ff", "add", "max", "lmcut"],
                    help="default ff; for --search optimal lmcut (or max)")
    pl.add_argument("--timeout", type=seconds, metavar="SECONDS",
                    help="time limit for parsing, grounding and search together")
    pl.add_argument("-q", "--quiet", action="store_true", help="print only the statistics")
    pl.set_defaults(func=_cmd_plan)

    va = sub.add_parser("validate", help="check that a plan solves a PDDL problem")
    va.add_argument("domain")
    va.add_argument("problem")
    va.add_argument("plan", help="plan file (IPC format)")
    va.set_defaults(func=_cmd_validate)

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

    from nsil import cli_envs, cli_skills, cli_solve

    cli_envs.add_parsers(sub)
    cli_skills.add_parsers(sub)
    cli_solve.add_parsers(sub)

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
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``nsil`` console script; returns the exit status: 0 done, 1 no
    result (no plan, no domain, an invalid plan, a time limit, an interrupt, a bug), 2 bad
    input. Every failure is one line on standard error (``NSIL_TRACEBACK=1`` adds the
    traceback of a bug). Interrupted as the program (``argv`` None), it exits at once, with
    the outputs already cleaned up."""
    from nsil import errors

    def say(message: str) -> None:
        sys.stderr.write(f"nsil: error: {message}\n")

    try:
        args = _parser().parse_args(argv)
        return int(args.func(args))
    except BrokenPipeError:  # the reader went away (`nsil graph dot G | head`): stop quietly
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except KeyboardInterrupt:
        return _exit_interrupted(argv, say)
    except (errors.PlanningError, errors.TimeLimitExceeded) as e:
        say(f"no plan: {e}" if isinstance(e, errors.PlanningError) else f"time limit: {e}")
        return 1
    except errors.InvalidPlan as e:
        say(f"invalid plan: {e}")
        return 1
    except errors.DomainNotFound as e:
        say(f"no domain: {e}")
        return 1
    except errors.NoResult as e:
        say(f"no result: {e}")
        return 1
    except errors.InternalError as e:
        say(str(e))
        return 1
    except (errors.InputError, errors.GraphError) as e:
        say(str(e))
        return 2
    except OSError as e:
        say(_os_message(e))
        return 2
    except Exception as e:  # a bug: one line, and the traceback on request
        if _interrupted(e):  # Ctrl-C inside compiled code (numba) comes back wrapped
            return _exit_interrupted(argv, say)
        import os

        if os.environ.get("NSIL_TRACEBACK"):
            import traceback

            traceback.print_exc()
        say(
            f"internal error: {type(e).__name__}: {e} (a bug in nsil: please report it; "
            "NSIL_TRACEBACK=1 shows where)"
        )
        return 1


def _interrupted(e: BaseException) -> bool:
    """Whether ``e`` is Ctrl-C in disguise: a ``KeyboardInterrupt`` that compiled code (a
    numba function in robosuite's controller) passed on as the cause of a ``SystemError``."""
    seen: set[int] = set()
    cause: BaseException | None = e
    while cause is not None and id(cause) not in seen:
        if isinstance(cause, KeyboardInterrupt):
            return True
        seen.add(id(cause))
        cause = cause.__cause__ or cause.__context__
    return False


def _exit_interrupted(argv: Sequence[str] | None, say: Callable[[str], None]) -> int:
    """Reports Ctrl-C (the outputs are already cleaned up: every staged file is dropped as
    the stack unwinds). Run as the program (``argv`` None), it exits at once, skipping the
    seconds of tearing down MuJoCo and torch."""
    say("interrupted; no output was written beyond what is complete")
    if argv is None:
        sys.stdout.flush()
        sys.stderr.flush()
        import os

        os._exit(130)
    return 130


def _os_message(e: OSError) -> str:
    """``path: reason`` for a failed file operation."""
    if e.filename is not None and e.strerror:
        return f"{e.filename}: {e.strerror}"
    return str(e)


if __name__ == "__main__":
    sys.exit(main())
