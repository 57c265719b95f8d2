"""The environment commands of the ``nsil`` CLI: ``nsil demos`` records scripted
demonstrations into a zarr dataset, ``nsil explore`` builds the transition graph of an
environment (or of a dataset). Both import robosuite only when they run."""

from __future__ import annotations

import argparse
import json
import time
from collections import Counter
from typing import Any

__all__ = ["add_parsers"]


def key_values(pairs: list[str] | None, flag: str = "--set") -> dict[str, Any]:
    """Repeated ``KEY=VALUE`` options (``--set disks=4``, ``--policy width=64``) ->
    keyword arguments, values read as JSON where they parse."""
    out: dict[str, Any] = {}
    for pair in pairs or []:
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise ValueError(f"{flag} needs KEY=VALUE, not {pair!r}")
        try:
            out[key.replace("-", "_")] = json.loads(value)
        except json.JSONDecodeError:
            out[key.replace("-", "_")] = value
    return out


def _progress(total: int | None, what: str) -> Any:
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    columns: list[Any] = [TextColumn("[bold]{task.description}")]
    if total is not None:
        columns += [BarColumn(), MofNCompleteColumn()]
    columns += [
        TextColumn("{task.fields[rate]}"),
        TimeElapsedColumn(),
    ]
    if total is not None:
        columns.append(TimeRemainingColumn())
    columns.append(TextColumn("{task.fields[info]}"))
    return Progress(*columns, transient=False)


def _cmd_demos(args: argparse.Namespace) -> int:
    import numpy as np

    from nsil import envs
    from nsil.datasets import Dataset
    from nsil.demos import Noise, demonstrate, next_task

    options = key_values(args.set)
    env = envs.make(args.env, seed=args.seed, **options)
    if args.skill not in env.labels:
        raise ValueError(f"{args.env} has no skill {args.skill!r}; it has {', '.join(env.labels)}")
    data = Dataset(args.output, env=env.name, env_config=options, mode="a")
    noise = Noise(args.noise_mean, args.noise_std, args.noise_miss)
    rng = np.random.default_rng(args.seed)
    saved = failed = 0
    shown: Counter[str] = Counter(ep["entities"][0] for ep in data if ep["label"] == args.skill)
    t0 = time.monotonic()
    with _progress(args.n, f"{args.env} {args.skill}") as bar:
        task = bar.add_task(f"{args.env} {args.skill}", total=args.n, rate="", info="")
        attempt = 0
        while saved < args.n:
            attempt += 1
            if attempt > 3 * args.n + 10:
                raise RuntimeError(f"only {saved} of {args.n} demonstrations succeeded")
            config, skill = next_task(env, args.skill, shown, rng)
            env.reset(config)
            demo = demonstrate(env, skill, seed=int(rng.integers(2**31)), noise=noise)
            if not demo.success:
                failed += 1
                continue
            data.append(demo)
            shown[skill.entities[0]] += 1
            saved += 1
            rate = saved / (time.monotonic() - t0)
            bar.update(
                task,
                advance=1,
                rate=f"{rate:.2f} demos/s",
                info=f"{env.steps_per_second():.0f} steps/s, {failed} failed",
            )
    print(
        f"wrote {saved} {args.skill} demonstrations to {args.output} "
        f"({len(data)} in the dataset; {failed} failed attempts not kept)"
    )
    return 0


def _cmd_explore(args: argparse.Namespace) -> int:
    from nsil.datasets import Dataset
    from nsil.demos import Noise
    from nsil.explore import explore, finish, graph_from_dataset, matcher

    kw: dict[str, Any] = {}
    if args.matcher == "ask":
        kw["folder"] = args.pairs
    m = matcher(args.matcher, **kw)
    if args.from_dataset:
        ex = graph_from_dataset(Dataset(args.from_dataset), m)
    else:
        from nsil import envs

        options = key_values(args.set)
        env = envs.make(args.env, seed=args.seed, **options)
        data = (
            Dataset(args.dataset, env=env.name, env_config=options, mode="a")
            if args.dataset
            else None
        )
        with _progress(None, f"exploring {args.env}") as bar:
            task = bar.add_task(f"exploring {args.env}", total=None, rate="", info="")
            t0 = time.monotonic()

            def progress(ev: dict[str, Any]) -> None:
                rate = ev["demos"] / max(1e-9, time.monotonic() - t0)
                bar.update(
                    task,
                    rate=f"{rate:.2f} demos/s",
                    info=f"{ev['nodes']} states, {ev['edges']} transitions, "
                    f"{ev['frontier']} to visit",
                )

            ex = explore(
                env,
                m,
                noise=Noise(args.noise_mean, args.noise_std, args.noise_miss),
                seed=args.seed,
                dataset=data,
                progress=progress,
            )
        print(
            f"{ex.demos} demonstrations, {ex.steps} steps in {ex.seconds:.1f} s "
            f"({env.steps_per_second():.0f} control steps/s)"
        )
        for f in ex.failures:
            print(f"failed every try: {f}")
    from pathlib import Path

    from nsil.explore import save_snapshots

    out = Path(args.output)
    pictures = out.with_name(out.stem + "-snapshots")
    save_snapshots(ex, pictures, out.parent)
    g = finish(ex.graph)
    g.save(out)
    print(f"wrote {out}: {g.num_nodes} states, {g.num_edges} transitions; "
          f"node pictures in {pictures}/")
    return 0


def add_parsers(sub: Any) -> None:
    from nsil.envs import ENVIRONMENTS

    de = sub.add_parser("demos", help="record scripted demonstrations into a zarr dataset")
    de.add_argument("env", choices=ENVIRONMENTS)
    de.add_argument("--skill", default="MOVE", help="skill label (default: %(default)s)")
    de.add_argument("-n", type=int, default=5, help="demonstrations (default: %(default)s)")
    de.add_argument("-o", "--output", required=True, help="dataset folder (X.zarr); appended to")
    _common(de)
    de.set_defaults(func=_cmd_demos)

    ex = sub.add_parser("explore", help="build the transition graph of an environment")
    ex.add_argument("env", choices=ENVIRONMENTS, nargs="?", default="hanoi")
    ex.add_argument("-o", "--output", required=True, help="graph JSON file")
    ex.add_argument(
        "--matcher",
        choices=["detector", "image", "ask"],
        default="detector",
        help="who decides that two snapshots show one state (default: %(default)s)",
    )
    ex.add_argument(
        "--pairs",
        default="nsil-matching",
        help="with --matcher ask: folder for the side-by-side pictures",
    )
    ex.add_argument("--dataset", metavar="X.zarr", help="also record every demonstration")
    ex.add_argument(
        "--from-dataset",
        metavar="X.zarr",
        help="build the graph from recorded demonstrations instead",
    )
    _common(ex)
    ex.set_defaults(func=_cmd_explore)


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="environment option, e.g. --set disks=4 --set pegs=3",
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--noise-mean",
        type=float,
        default=0.5,
        help="action noise mean, as a fraction of the command (paper: 0.5)",
    )
    p.add_argument(
        "--noise-std",
        type=float,
        default=0.3,
        help="action noise standard deviation, fraction of the command (paper: 0.3)",
    )
    p.add_argument(
        "--noise-miss",
        type=float,
        default=0.0,
        help="lining-up error before a descent, metres at most, corrected on the way down "
        "(default 0: none)",
    )
