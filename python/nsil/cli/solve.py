"""The scene commands of the ``nsil`` CLI: ``nsil ground`` learns to read the learned
predicates from scenes of an explored graph (:mod:`nsil.grounding`), ``nsil solve`` poses a
task on a scene of any size and solves it with the learned domain, skills and grounding
(:mod:`nsil.execution.solving`). torch and robosuite are imported only when they run."""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path
from typing import Any

__all__ = ["add_parsers"]

GROUNDING_FILE = "grounding.pt"
"""Where ``nsil ground`` saves a grounding by default: beside the domain it reads."""


def _cmd_ground(args: argparse.Namespace) -> int:
    from nsil import envs
    from nsil._atomic import write_text
    from nsil.asp.model import LearnedDomain
    from nsil.cli.args import set_threads
    from nsil.envs.options import from_pairs
    from nsil.errors import InputError
    from nsil.graph import Graph
    from nsil.grounding import Grounding, arranged_scenes, truth
    from nsil.grounding.classifier import ClassifierConfig
    from nsil.outputs import check_file

    out = check_file(args.output or Path(args.domain) / GROUNDING_FILE)
    set_threads(args.threads)
    report_path = check_file(args.json) if args.json is not None else None
    learned = LearnedDomain.load(args.domain)
    graph = Graph.load(args.graph)
    if not 0 <= args.instance < len(learned.instances):
        raise InputError(
            f"--instance {args.instance}: the domain has {len(learned.instances)} instance(s)"
        )
    inst = learned.instances[args.instance]
    if set(inst.valuations) != set(graph.nodes):
        raise InputError(
            f"{args.graph} is not the graph the domain's instance {args.instance} was learned "
            f"from ({graph.num_nodes} nodes against {len(inst.valuations)} states)"
        )
    options = from_pairs(args.env, args.set)
    env = envs.make(args.env, seed=args.seed, **options)
    try:
        print(f"arranging {args.per_node} scene(s) of each of {graph.num_nodes} states", flush=True)
        scenes = list(arranged_scenes(env, graph, args.per_node, seed=args.seed))
        for path in args.dataset or ():
            from nsil.datasets import Dataset
            from nsil.grounding import layout_of, recorded_scenes

            data = Dataset(path)
            if data.env != args.env:
                raise InputError(f"{path} holds {data.env} demonstrations, not {args.env}")
            before = len(scenes)
            scenes += list(recorded_scenes(layout_of(env), graph, data))
            print(f"{len(scenes) - before} scene(s) that the demonstrations in {path} left",
                  flush=True)
        grounding = Grounding.fit(
            learned,
            scenes,
            instance=args.instance,
            config=ClassifierConfig(iterations=args.iterations),
            seed=args.seed,
            progress=lambda line: print(line, flush=True),
        )
        # Checked on fresh scenes: other layouts than any it trained on.
        fresh = [
            (truth(learned, args.instance, n), s)
            for n, s in arranged_scenes(env, graph, 1, seed=args.seed + 1)
        ]
    finally:
        env.close()
    report = grounding.report(fresh, inst.objects)
    print(f"fresh scenes: {report.summary()}")
    grounding.save(out)
    if report_path is not None:
        write_text(report_path, json.dumps(report.to_json(), indent=1) + "\n")
    print(f"wrote {out}")
    return 0


def _cmd_solve(args: argparse.Namespace) -> int:
    from nsil.asp.model import LearnedDomain
    from nsil.cli.args import set_threads
    from nsil.cli.skills import say_transfer
    from nsil.envs.goals import entities, named_configs, parse_config
    from nsil.envs.options import from_pairs, with_defaults
    from nsil.errors import InputError
    from nsil.execution.solving import KEYWORDS, pictures_folder, solve, write_report
    from nsil.grounding import Grounding
    from nsil.outputs import check_file
    from nsil.skills.library import SkillLibrary

    report = check_file(args.json) if args.json is not None else None
    if args.pictures and report is None:
        raise InputError("--pictures goes with --json REPORT (they are written beside it)")
    if report is not None and args.pictures:
        pictures_folder(report)  # refused before anything runs
    set_threads(args.threads)
    options = from_pairs(args.env, args.set)
    learned = LearnedDomain.load(args.domain)
    library = SkillLibrary.load(args.skills)
    say_transfer(library, args.env, options)
    grounding = Grounding.load(args.grounding or Path(args.domain) / GROUNDING_FILE)
    full = with_defaults(args.env, options)
    named = set(named_configs(args.env, full)) | set(KEYWORDS)
    objects = entities(args.env, full)
    predicates = {p.name for p in learned.predicates}

    def where(text: str, what: str) -> Any:
        """A name as it is; atoms of learned predicates (goal only) as a set; else a
        configuration of the scene's objects."""
        text = text.strip()
        if text in named:
            return text
        learned_atoms = re.findall(r"\(([^()]*)\)", text)
        if (
            what == "goal"
            and learned_atoms
            and all(a.split() and a.split()[0] in predicates for a in learned_atoms)
        ):
            return frozenset("(" + " ".join(a.split()) + ")" for a in learned_atoms)
        if not learned_atoms and len(text.split()) == 1:
            raise InputError(
                f"--{what} {text!r} is not a configuration {args.env} names here "
                f"({', '.join(sorted(named))}) nor atoms"
            )
        if objects is None:
            raise InputError(
                f"--{what}: {args.env} names no configurations and has no atoms "
                "to set up from the command line; use learned atoms"
            )
        return parse_config(text, objects)

    goal, start = where(args.goal, "goal"), where(args.start, "start")

    def on_operator(i: int, op: Any) -> None:
        mark = "ok" if op.success else "missed"
        print(
            f"  task {i + 1}: {op.label}({', '.join(op.args)}) {mark}, {sum(op.steps)} steps",
            flush=True,
        )

    def on_task(i: int, solved: Any) -> None:
        ep = solved.episode
        how = "solved" if ep.success else f"FAILED ({ep.reason or 'an operator missed'})"
        print(
            f"task {i + 1}/{args.episodes}: {solved.start} -> {solved.goal}: {how} in "
            f"{ep.seconds:.1f} s, {len(ep.operators)} operator(s), {ep.plans} plan(s) "
            f"{ep.lengths}",
            flush=True,
        )
        for miss in ep.misses:
            print(f"  missed {miss}")

    result = solve(
        args.env,
        learned,
        library,
        grounding,
        goal=goal,
        start=start,
        episodes=args.episodes,
        seed=args.seed,
        env_options=options,
        max_plans=args.max_plans,
        optimal_seconds=args.optimal_seconds,
        on_operator=on_operator,
        on_task=on_task,
        experts=args.experts,
        max_experts=args.max_experts,
        pictures=args.pictures,
    )
    print(result.summary())
    if args.experts is not None:
        print(
            f"kept {len(result.experts)} expert demonstration(s) in {args.experts}"
            + (f": {', '.join(result.experts)}" if result.experts else "")
        )
    if report is not None:
        write_report(result, report, pictures=args.pictures)
    return 0 if result.successes else 1


def add_parsers(sub: Any) -> None:
    from nsil.cli.args import add_env_options, add_threads, count, seconds, seed
    from nsil.envs import ENVIRONMENTS

    gr = sub.add_parser(
        "ground", help="learn to read the learned predicates from scenes of an explored graph"
    )
    gr.add_argument("env", choices=ENVIRONMENTS)
    gr.add_argument("--graph", required=True, help="the explored graph the domain came from")
    gr.add_argument("--domain", required=True, help="folder written by `nsil learn`")
    gr.add_argument(
        "--instance", type=count(0), default=0, help="which of the domain's instances the graph is"
    )
    gr.add_argument("-o", "--output", help=f"grounding file (default: DOMAIN/{GROUNDING_FILE})")
    gr.add_argument(
        "--per-node",
        type=count(1, 1000),
        default=6,
        help="scenes arranged in each state (other layouts each time)",
    )
    gr.add_argument(
        "--dataset",
        action="append",
        metavar="X.zarr",
        help="also train on the scenes these recorded demonstrations started and ended in "
        "(where moves leave boxes off-centre and turned; repeatable)",
    )
    gr.add_argument("--iterations", type=count(1), default=1500, help="per classifier")
    add_env_options(gr, "peg_jitter=0.1")
    gr.add_argument("--seed", type=seed, default=0)
    add_threads(gr)
    gr.add_argument("--json", help="also write the accuracy on fresh scenes here")
    gr.set_defaults(func=_cmd_ground)

    so = sub.add_parser(
        "solve",
        help="pose a task on a scene of any size and solve it with learned parts "
        "(exit 1 if none was solved)",
    )
    so.add_argument("env", choices=ENVIRONMENTS)
    so.add_argument("--domain", required=True, help="folder written by `nsil learn`")
    so.add_argument("--skills", required=True, help="folder written by `nsil train`")
    so.add_argument(
        "--grounding", help=f"file written by `nsil ground` (default: DOMAIN/{GROUNDING_FILE})"
    )
    so.add_argument(
        "--goal",
        required=True,
        help="a named configuration (hanoi: tower:pegK; stack: tower), random, "
        "atoms of the environment ('on disk1 disk2, on disk2 peg3') or learned "
        "atoms ('(p1 disk1 disk2) (p2 peg3)')",
    )
    so.add_argument(
        "--start",
        default="initial",
        help="initial (default), random, a named configuration or atoms",
    )
    add_env_options(so, "disks=5 --set pegs=4")
    so.add_argument("--episodes", type=count(1), default=1)
    so.add_argument("--seed", type=seed, default=0)
    add_threads(so)
    so.add_argument(
        "--max-plans",
        type=count(1, 100),
        default=4,
        help="plans per task (replanning after a missed operator)",
    )
    so.add_argument(
        "--optimal-seconds",
        type=seconds,
        default=5.0,
        help="time for a shortest plan before the FF-style search takes over",
    )
    so.add_argument(
        "--experts",
        metavar="DATASET",
        help="where an operator misses, have the scripted expert show it from the state "
        "before and keep the showing in this dataset (for `nsil finetune`); the task ends there",
    )
    so.add_argument(
        "--max-experts", type=count(0), default=5, help="expert demonstrations kept at most"
    )
    so.add_argument("--json", help="also write the per-task results here")
    so.add_argument(
        "--pictures",
        action="store_true",
        help="with --json: keep a snapshot before and after every operator, in "
        "REPORT-pictures/ beside it (what `nsil serve` shows)",
    )
    so.set_defaults(func=_cmd_solve)
