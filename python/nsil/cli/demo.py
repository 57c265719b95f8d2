"""``nsil demo``: the main job on the embedded default example (:mod:`nsil.main_job`), then
its robot half in the simulator."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

__all__ = ["add_parsers"]


def _cmd_demo(args: argparse.Namespace) -> int:
    from nsil.main_job import run_demo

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
    if not ok:
        return 1
    code = _demo_robot(args.output, args.seed)
    if args.zero_shot is None:
        return code
    return _demo_zero_shot(args.output, args.seed, *args.zero_shot) or code


def _demo_robot(out: str, seed: int = 0) -> int:
    """The demo's second half: the learned skills solve the shipped task (Hanoi 3x3: the
    tower from the first peg to the third) in the simulator."""
    from nsil.main_job import run_robot

    print("nsil demo: the robot (robosuite, shipped skills trained from 5 MOVE demonstrations)")
    r = run_robot(out, seed=seed, on_operator=_moves())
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


def _moves() -> Any:
    """A progress line per operator, counted."""
    count = [0]

    def moved(op: Any) -> None:
        count[0] += 1
        what = "ok" if op.success else f"missed: reached {op.reached or 'no known state'}"
        print(
            f"  move {count[0]:<2}     {op.label}({', '.join(op.args)}) in {sum(op.steps)} "
            f"control steps: {what}",
            flush=True,
        )

    return moved


def _demo_zero_shot(out: str, seed: int, disks: int, pegs: int) -> int:
    """The optional third stage: the 3x3 skills, domain and grounding move a bigger tower,
    a scene nothing was explored or demonstrated on."""
    from nsil.main_job import run_zero_shot

    print(
        f"nsil demo: zero-shot on Hanoi {disks}x{pegs} (the 3x3 domain, skills and grounding; "
        "start and goal grounded from scenes)"
    )
    r = run_zero_shot(out, disks, pegs, seed=seed, on_operator=_moves())
    print(
        f"  solved     {r['success']}: {r['moves']} moves ({r['moves_missed']} missed), "
        f"{r['plans']} plan(s) of {r['lengths']} moves (optimal: {2**disks - 1}), "
        f"{r['control_steps']} control steps in {float(str(r['seconds'])):.0f} s"
        + ("" if r["success"] else f" [{r['reason']}]")
    )
    print(f"  wrote      {out}/robot-{disks}x{pegs}.json")
    return 0 if r["success"] else 1


def add_parsers(sub: Any) -> None:
    from nsil.cli.args import seed as seed_arg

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
    d.add_argument(
        "--zero-shot",
        nargs="?",
        const=(4, 3),
        type=_size,
        metavar="DISKSxPEGS",
        help="then move a bigger tower (default 4x3) with the 3x3 skills, zero-shot",
    )
    d.set_defaults(func=_cmd_demo)


def _size(text: str) -> tuple[int, int]:
    """``DISKSxPEGS``, e.g. 4x3, within the Hanoi scene's ranges."""
    from nsil.envs.options import check
    from nsil.errors import OptionError

    disks, _, pegs = text.lower().partition("x")
    if not (disks.isdigit() and pegs.isdigit()):
        raise argparse.ArgumentTypeError(f"expected DISKSxPEGS such as 4x3, not {text!r}")
    try:
        check("hanoi", {"disks": int(disks), "pegs": int(pegs)})
    except OptionError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
    return int(disks), int(pegs)
