"""``nsil plan`` and ``nsil validate``: the Rust planner and plan validator on PDDL files."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

__all__ = ["add_parsers"]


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


def add_parsers(sub: Any) -> None:
    from nsil.cli.args import seconds

    pl = sub.add_parser("plan", help="find a plan for a PDDL problem (FF-style planner)")
    pl.add_argument("domain", help="PDDL domain file")
    pl.add_argument("problem", help="PDDL problem file")
    pl.add_argument("-o", "--output", help="also write the plan (IPC format) to this file")
    pl.add_argument("--search", choices=["portfolio", "ff", "ehc", "gbfs", "bfs", "optimal"],
                    default="portfolio",
                    help="portfolio: ff and bfs raced, the one needing less work wins "
                         "(default); ff: hill-climbing along the goal agenda, then on the whole "
                         "goal, then best-first; ehc: hill-climbing on the whole goal; gbfs; bfs: "
                         "breadth-first, shortest plans; optimal: A* for a shortest plan")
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
