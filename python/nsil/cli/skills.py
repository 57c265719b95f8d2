"""The skill commands of the ``nsil`` CLI: ``nsil train`` learns every action step's policy
and termination from a dataset, ``nsil finetune`` trains chosen steps further on more
demonstrations, ``nsil run`` plans and acts in a simulated environment,
``nsil evaluate`` measures skills on held-out tasks (:mod:`nsil.evaluate`). torch and
robosuite are imported only when they run."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

__all__ = ["add_parsers"]


def say_transfer(library: Any, env: str, options: dict[str, Any]) -> None:
    """One line where skills trained on one arm are about to act on another."""
    from nsil.envs.arms import transfer
    from nsil.envs.options import robot_of

    note = transfer(library.trained_on, robot_of(env, options))
    if note:
        print(f"note: {note} (a zero-shot transfer)")


def _cmd_train(args: argparse.Namespace) -> int:
    from nsil.asp.model import LearnedDomain
    from nsil.cli.args import set_threads
    from nsil.cli.progress import progress_bar
    from nsil.datasets import Dataset
    from nsil.options import key_values
    from nsil.policy import PolicyConfig, TerminationConfig
    from nsil.policy.config import resolve_device
    from nsil.skills.library import actions_of, check_folder, train_skills, training_sets

    folder = check_folder(args.output)
    set_threads(args.threads)
    learned = LearnedDomain.load(args.domain)
    episodes = list(Dataset(args.dataset))
    cfg = PolicyConfig(
        **{
            "iterations": args.iterations,
            "seed": args.seed,
            "device": args.device,
            **key_values(args.policy, "--policy", options=PolicyConfig.options, owner="policy"),
        }
    )
    resolve_device(cfg.device)  # refused before the progress bar, not under it
    training_sets(
        episodes, learned, args.labels, args.dataset, actions_of(episodes, source=args.dataset)
    )
    with progress_bar(cfg.iterations) as bar:
        task = bar.add_task("training", total=cfg.iterations, rate="", info="")

        def progress(ev: dict[str, Any]) -> None:
            if ev["event"] == "step":
                bar.reset(
                    task,
                    total=cfg.iterations,
                    description=f"{ev['label']} step {ev['step']}/{ev['of']}",
                    rate="",
                    info="",
                )
            elif ev["event"] == "train":
                rate = ev["iteration"] / max(1e-9, ev["seconds"])
                bar.update(
                    task,
                    completed=ev["iteration"],
                    rate=f"{rate:.0f} it/s",
                    info=f"loss {ev['loss']:.4f}",
                )

        lib = train_skills(
            episodes,
            learned,
            labels=args.labels,
            policy_config=cfg,
            termination_config=TerminationConfig(seed=args.seed),
            folder=folder,
            progress=progress,
            rotations=args.rotations,
            source=args.dataset,
        )
    for label, skill in lib.skills.items():
        for st in skill.steps:
            what = f"outputs {st.free}" if st.policy is not None else "holds every dimension"
            print(
                f"{label} step {st.index + 1}: {what}; observes objects {st.focus} of gamma's"
                + (f" from the carried object {st.anchor}" if st.anchor is not None else "")
                + f"; {st.stop.describe()}; {st.seconds:.0f} s"
            )
    print(f"wrote {args.output}/skills.json")
    return 0


def _cmd_finetune(args: argparse.Namespace) -> int:
    from nsil.asp.model import LearnedDomain
    from nsil.cli.args import set_threads
    from nsil.cli.progress import progress_bar
    from nsil.datasets import Dataset
    from nsil.errors import InputError, OutputError
    from nsil.skills.finetune import finetune_skills
    from nsil.skills.library import SkillLibrary, check_folder

    folder = check_folder(args.output)
    if folder.resolve() == Path(args.skills).resolve():
        raise OutputError("the fine-tuned skills go into a new folder, not over the ones "
                          "they start from", path=str(folder))
    if folder.exists() and any(folder.iterdir()):
        raise OutputError("the folder is not empty; fine-tuned skills go into a new folder",
                          path=str(folder))
    steps: dict[str, list[int]] = {}
    for item in args.step:
        label, _, k = item.partition(":")
        if not label or not k.isdigit():
            raise InputError(f"--step {item!r}: expected LABEL:K, e.g. MOVE:1")
        steps.setdefault(label, []).append(int(k))
    set_threads(args.threads)
    learned = LearnedDomain.load(args.domain)
    library = SkillLibrary.load(args.skills)
    episodes = [ep for path in args.datasets for ep in Dataset(path)]
    bar = progress_bar(args.iterations)
    task = bar.add_task("fine-tuning", total=args.iterations, rate="", info="")

    def progress(ev: dict[str, Any]) -> None:
        if ev["event"] == "step":
            bar.start()
            bar.reset(task, total=args.iterations, description=f"{ev['label']} step {ev['step']}")
        elif ev["event"] == "train":
            rate = ev["iteration"] / max(1e-9, ev["seconds"])
            bar.update(task, completed=ev["iteration"], rate=f"{rate:.0f} it/s",
                       info=f"loss {ev['loss']:.4f}")

    try:
        tuned = finetune_skills(
            library, episodes, learned, steps, iterations=args.iterations,
            lr_scale=args.lr_scale, rotations=args.rotations, seed=args.seed,
            progress=progress, source=", ".join(args.datasets),
        )
    finally:
        bar.stop()
    tuned.save(folder)
    for label, ks in steps.items():
        for k in sorted(set(ks)):
            st = tuned.skills[label].steps[k - 1]
            print(f"{label} step {k}: {args.iterations} more iterations on "
                  f"{tuned.skills[label].demos} demonstrations, {st.seconds:.0f} s")
    print(f"wrote {folder}/skills.json")
    return 0


def _cmd_run(args: argparse.Namespace) -> int:
    import numpy as np

    from nsil import envs
    from nsil.asp.model import LearnedDomain
    from nsil.envs.options import from_pairs, with_defaults
    from nsil.errors import InputError
    from nsil.execution import Executor
    from nsil.execution.solving import Solved, SolveResult, pictures_folder, write_report
    from nsil.explore import matcher
    from nsil.graph import Graph
    from nsil.outputs import check_file
    from nsil.skills.library import SkillLibrary

    if args.pictures and args.json is None:
        raise InputError("--pictures goes with --json REPORT (they are written beside it)")
    report = check_file(args.json) if args.json is not None else None
    if report is not None and args.pictures:
        pictures_folder(report)  # refused before anything runs
    graph = Graph.load(args.graph)
    if args.task not in graph:
        raise InputError(f"--task must be a node of {args.graph}, not {args.task!r}")
    options = from_pairs(args.env, args.set)
    library = SkillLibrary.load(args.skills)
    say_transfer(library, args.env, options)
    env = envs.make(args.env, seed=args.seed, **options)
    runner = Executor(
        env,
        LearnedDomain.load(args.domain),
        library,
        graph,
        matcher=matcher(args.matcher),
        pictures=Path(args.graph).parent,
        seed=args.seed,
    )
    runner.pictures = args.pictures
    result = SolveResult(args.env, with_defaults(args.env, options), args.seed)
    for i in range(args.episodes):
        env.rng = np.random.default_rng(args.seed * 1000 + i)
        env.reset(env.initial_config())
        t0 = time.monotonic()
        start = runner.observe()  # the node the scene shows, for the report
        ep = runner.solve(args.task, start=start)
        ops = " ".join(
            f"{o.label}({','.join(o.args)}){'' if o.success else '!'}" for o in ep.operators
        )
        print(
            f"episode {i + 1}: {'success' if ep.success else 'failure'} in "
            f"{time.monotonic() - t0:.1f} s, {ep.plans} plan(s): {ops}"
            + ("" if ep.success else f" [{ep.failed_step or ep.reason}]")
        )
        result.tasks.append(Solved(start or "no known state", args.task, ep))
    print(result.summary())
    if report is not None:
        write_report(result, report, pictures=args.pictures)
        print(f"wrote {report}" + (f" and its pictures in {pictures_folder(report)}/"
                                   if args.pictures else ""))
    return 0 if result.successes else 1


def _cmd_compare(args: argparse.Namespace) -> int:
    """``nsil evaluate --method ...``: the comparison grid (:mod:`nsil.comparison`)."""
    from nsil._atomic import write_bytes, write_text
    from nsil.comparison import METHODS, Grid, plot, run_grid
    from nsil.envs.options import OPTIONS, from_pairs
    from nsil.errors import InputError

    given = [f"--{k}" for k in ("domain", "graph", "skills") if getattr(args, k) is not None]
    if given:
        raise InputError(f"--method trains what it evaluates: leave out {', '.join(given)}")
    methods = tuple(m.strip() for m in args.method.split(",") if m.strip())
    if "all" in methods:
        methods = METHODS
    try:
        demos = tuple(int(x) for x in args.demos.split(",") if x.strip())
    except ValueError:
        raise InputError(f"--demos {args.demos!r}: counts separated by commas, e.g. 5,10,30") \
            from None
    options = from_pairs(args.env, args.set)
    if args.env == "hanoi":
        options.setdefault("peg_jitter", OPTIONS["hanoi"]["peg_jitter"].high)
    grid = Grid(args.env, args.seed, methods, demos, args.seeds, args.episodes, args.tasks,
                options, args.train_seed, iterations=args.iterations, miss=args.miss)
    grid.check()
    out = Path(args.output)
    from nsil.cli.progress import training_line
    from nsil.errors import OutputError

    if out.exists() and (not out.is_dir() or any(out.iterdir())) and not (
        out / "grid.json"
    ).is_file():
        raise OutputError("not a comparison folder nsil wrote (no grid.json): choose a new "
                          "or empty folder", path=str(out))

    def progress(ev: dict[str, Any]) -> None:
        if ev["event"] == "cell":
            what = f"{ev['method']} demos {ev['demos']} training {ev['training']}"
            if ev["state"] in ("start", "queued"):
                print(f"{what}: training and evaluating", flush=True)
            else:
                print(f"{what}: done in {ev['seconds'] / 60:.1f} min", flush=True)
        elif ev["event"] == "step":
            print(f"  {ev['method']}: training {ev['label']} step {ev['step']}/{ev['of']}",
                  flush=True)
        elif ev["event"] == "train":
            line = training_line(ev)
            if line:
                print(f"  {ev['method']} {line}", flush=True)
        elif ev["event"] == "episode":
            ran = ev["done"] - ev["resumed"]
            rate = ev["seconds"] / max(1, ran)
            print(f"  episode {ev['done']}/{ev['of']}: {ev['successes']} solved, "
                  f"{rate:.0f} s/episode, ETA {rate * (ev['of'] - ev['done']) / 60:.0f} min",
                  flush=True)

    table = run_grid(grid, out, progress, workers=args.workers, ray=args.ray,
                     gpus=args.cell_gpus)
    from dataclasses import asdict

    write_text(out / "comparison.json", json.dumps({"grid": asdict(grid), "rows": table},
                                                   indent=1) + "\n")
    write_bytes(out / "comparison.png", plot(table, args.env))
    print("| method | demos | trainings | tasks | rate | 95 % interval | hours (1 thread) |")
    print("|---|---|---|---|---|---|---|")
    for r in table:
        lo, hi = r["interval"]
        print(f"| {r['name']} | {r['demos']} | {r['trainings']} | {r['solved']}/{r['of']} | "
              f"{100 * r['rate']:.1f} % | {100 * lo:.1f}-{100 * hi:.1f} % | {r['hours']} |")
    print(f"wrote {out / 'comparison.json'} and {out / 'comparison.png'}")
    return 0


def _cmd_evaluate(args: argparse.Namespace) -> int:
    if args.method is not None:
        if args.pictures:
            from nsil.errors import InputError

            raise InputError("--pictures keeps one evaluation's pictures; not with --method")
        return _cmd_compare(args)
    from nsil.asp.model import LearnedDomain
    from nsil.cli.progress import progress_bar
    from nsil.envs.options import from_pairs
    from nsil.evaluate import JOURNAL, PICTURES, TASKS, check_output, evaluate
    from nsil.explore import matcher
    from nsil.graph import Graph
    from nsil.skills.library import SkillLibrary

    missing = [f"--{k}" for k in ("domain", "graph", "skills") if getattr(args, k) is None]
    if missing:
        from nsil.errors import InputError

        raise InputError(f"{', '.join(missing)} needed (or --method, to train and compare)")
    folder = check_output(args.output)
    options = from_pairs(args.env, args.set)
    graph = Graph.load(args.graph)
    learned = LearnedDomain.load(args.domain)
    library = SkillLibrary.load(args.skills)
    say_transfer(library, args.env, options)
    total = args.episodes * len(TASKS[args.tasks])
    bar = progress_bar(total)
    task = bar.add_task(f"{args.env} {args.tasks}", total=total, rate="", info="")
    started: list[bool] = []

    def progress(ev: dict[str, Any]) -> None:
        if ev["event"] == "start":  # the checks passed: no bar above a refusal's one line
            if ev["resumed"]:
                print(f"resuming: {ev['resumed']} of {ev['of']} episodes done, kept in "
                      f"{folder / JOURNAL}")
            bar.reset(task, completed=ev["resumed"])  # no rate from the kept episodes
            bar.start()
            started.append(True)
            return
        ran = ev["done"] - ev["resumed"]
        bar.update(
            task,
            completed=ev["done"],
            rate=f"{ran / max(1e-9, ev['seconds']) * 60:.1f} episodes/min",
            info=f"{ev['successes']}/{ev['done']} solved",
        )

    try:
        result = evaluate(
            args.env,
            learned,
            library,
            graph,
            episodes=args.episodes,
            seed=args.seed,
            tasks=args.tasks,
            env_options=options,
            matcher=matcher(args.matcher),
            pictures=Path(args.graph).parent,
            max_plans=args.max_plans,
            progress=progress,
            journal=folder / JOURNAL,
            operator_pictures=folder / PICTURES if args.pictures else None,
        )
    finally:
        if started:
            bar.stop()
    result.save(folder)  # drops the journal: its episodes are in results.json now
    print(result.table())
    print(f"wrote {folder / 'results.json'} and {folder / 'results.png'}")
    return 0


def add_parsers(sub: Any) -> None:
    from nsil.cli.args import add_env_options, add_threads, count, seed, share
    from nsil.envs import ENVIRONMENTS

    tr = sub.add_parser("train", help="train every action step's policy from a dataset")
    tr.add_argument("dataset", help="demonstration dataset (X.zarr)")
    tr.add_argument("--domain", required=True, help="folder written by `nsil learn`")
    tr.add_argument("-o", "--output", required=True, help="skills folder (resumed if present)")
    tr.add_argument("--labels", nargs="+", help="only these skills (default: all)")
    tr.add_argument("--iterations", type=count(1), default=5000, help="per policy")
    tr.add_argument("--device", default="auto", help="auto (a GPU if present), cpu, cuda")
    add_threads(tr)
    tr.add_argument("--seed", type=seed, default=0)
    tr.add_argument(
        "--rotations", type=count(0), default=16, help="turned copies per demonstration (0: none)"
    )
    tr.add_argument(
        "--policy",
        action="append",
        metavar="KEY=VALUE",
        help="policy setting, e.g. --policy width=64 --policy layers=2",
    )
    tr.set_defaults(func=_cmd_train)

    ft = sub.add_parser(
        "finetune",
        help="train chosen step policies further on more demonstrations, into a new folder",
    )
    ft.add_argument("datasets", nargs="+", metavar="X.zarr",
                    help="the demonstrations to learn from: the old ones and the new ones")
    ft.add_argument("--domain", required=True, help="folder written by `nsil learn`")
    ft.add_argument("--skills", required=True, help="the trained skills to start from")
    ft.add_argument("-o", "--output", required=True, help="new folder for the fine-tuned skills")
    ft.add_argument("--step", action="append", required=True, metavar="LABEL:K",
                    help="a step to fine-tune (repeatable), e.g. --step MOVE:1")
    ft.add_argument("--iterations", type=count(1), default=1000, help="per step")
    ft.add_argument("--lr-scale", type=share, default=0.3,
                    help="the learning rate as a share of the training's")
    ft.add_argument("--rotations", type=count(0), default=16,
                    help="turned copies per demonstration (0: none)")
    add_threads(ft)
    ft.add_argument("--seed", type=seed, default=0)
    ft.set_defaults(func=_cmd_finetune)

    ru = sub.add_parser(
        "run",
        help="plan and act with learned skills in an environment (exit 1 if no episode succeeded)",
    )
    _acting_inputs(ru, ENVIRONMENTS)
    ru.add_argument("--task", required=True, metavar="NODE", help="the goal state (a node)")
    ru.add_argument("--episodes", type=count(1), default=1)
    ru.add_argument("--matcher", choices=["detector", "image"], default="detector")
    add_env_options(ru, "peg_jitter=0.1")
    ru.add_argument("--seed", type=seed, default=0)
    ru.add_argument("--json", metavar="REPORT",
                    help="also write the episodes here (what `nsil serve` shows)")
    ru.add_argument("--pictures", action="store_true",
                    help="with --json: keep a snapshot before and after every operator in "
                    "REPORT-pictures/ beside it")
    ru.set_defaults(func=_cmd_run)

    ev = sub.add_parser(
        "evaluate",
        help="the held-out evaluation: tasks, layouts and noise from a seed no training used",
    )
    _acting_inputs(ev, ENVIRONMENTS, required=False)
    ev.add_argument("--method", metavar="M[,M...]",
                    help="train and compare methods instead (ns, il, hil, hil-dense, or all): "
                    "each on --demos counts with --seeds trainings, into -o")
    ev.add_argument("--demos", default="5,10,30",
                    help="with --method: demonstration counts (N-S: per skill; baselines: "
                    "full tasks)")
    ev.add_argument("--seeds", type=count(1, 100), default=3,
                    help="with --method: trainings per method and count")
    ev.add_argument("--train-seed", type=seed, default=0,
                    help="with --method: where the trainings' seeds come from")
    ev.add_argument("--iterations", type=count(1), default=5000,
                    help="with --method: per policy")
    ev.add_argument("--miss", type=share, default=None,
                    help="with --method: the demonstrator's lining-up error in metres")
    ev.add_argument("--workers", type=count(1, 256), default=1,
                    help="with --method: cells run at once, each in its own process")
    ev.add_argument("--ray", nargs="?", const="local", default=None, metavar="ADDRESS",
                    help="with --method: run the cells as Ray tasks, on a Ray cluster started "
                    "here for the run or on the one at ADDRESS (e.g. auto); needs nsil[ray]")
    ev.add_argument("--cell-gpus", type=share, default=0.0, metavar="F",
                    help="with --ray: the share of a GPU each cell asks Ray for")
    ev.add_argument("--episodes", type=count(1), default=30, help="tasks per kind")
    ev.add_argument("--seed", type=seed, required=True,
                    help="evaluation seed (refused if the skills' training used it)")
    ev.add_argument("--tasks", choices=["random", "tower", "both"], default="random",
                    help="random start and goal states, the full tower (hanoi, stack), or both")
    ev.add_argument("--matcher", choices=["detector", "image"], default="detector")
    ev.add_argument("--max-plans", type=count(1, 100), default=4,
                    help="plans per task (replanning after a missed operator)")
    add_env_options(ev, "peg_jitter=0.1 (the full range)")
    ev.add_argument("--pictures", action="store_true",
                    help="keep a snapshot before and after every operator in OUT_DIR/pictures/ "
                    "(what `nsil serve` shows)")
    ev.add_argument("-o", "--output", required=True,
                    help="folder for results.json and results.png; the episodes done so far "
                    "are kept in its partial.json, and a run stopped midway, started again "
                    "the same, goes on from them")
    ev.set_defaults(func=_cmd_evaluate)


def _acting_inputs(
    p: argparse.ArgumentParser, environments: tuple[str, ...], required: bool = True
) -> None:
    """What `nsil run` and `nsil evaluate` act with: the environment, the learned domain,
    the explored graph it came from and the trained skills (``required``: by argparse;
    else the command checks)."""
    p.add_argument("env", choices=environments)
    p.add_argument("--domain", required=required, help="folder written by `nsil learn`")
    p.add_argument("--graph", required=required,
                   help="the explored graph the domain came from")
    p.add_argument("--skills", required=required, help="folder written by `nsil train`")
