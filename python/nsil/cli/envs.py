"""The environment commands of the ``nsil`` CLI: ``nsil demos`` records scripted
demonstrations into a zarr dataset, ``nsil explore`` builds the transition graph of an
environment (or of a dataset). Both import robosuite only when they run."""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

__all__ = ["add_parsers"]


def _cmd_demos(args: argparse.Namespace) -> int:
    import numpy as np

    from nsil import envs
    from nsil.cli.progress import progress_bar
    from nsil.datasets import Dataset
    from nsil.demos import Demo
    from nsil.demos.recording import PRELUDE, Recorded, record, shown_in
    from nsil.envs.options import from_pairs
    from nsil.errors import InputError, NoResult

    options = from_pairs(args.env, args.set)
    Dataset.check(args.output, args.env, options)  # made when the first one is kept
    data: Dataset | None = None
    env = envs.make(args.env, seed=args.seed, **options)
    if args.skill is None:  # the environment's first skill (the arm's: MOVE)
        args.skill = env.labels[0]
    if args.skill not in env.labels:
        raise InputError(
            f"{args.env} has no skill {args.skill!r}; it has {', '.join(env.labels)}"
        )
    if (Path(args.output) / "zarr.json").exists():
        data = Dataset(args.output, env=args.env, mode="a")

    def keep(demo: Demo) -> None:
        nonlocal data
        if data is None:
            data = Dataset(args.output, env=args.env, env_config=options, mode="a")
        data.append(demo)

    t0 = time.monotonic()
    with progress_bar(args.n) as bar:
        task = bar.add_task(f"{args.env} {args.skill}", total=args.n, rate="", info="")

        def kept(done: Recorded) -> None:
            rate = done.kept / (time.monotonic() - t0)
            bar.update(
                task,
                advance=1,
                rate=f"{rate:.2f} demos/s",
                info=f"{env.steps_per_second():.0f} steps/s, {done.failed} failed",
            )

        done = record(
            env,
            args.skill,
            args.n,
            np.random.default_rng(args.seed),
            keep,
            shown=shown_in(data, args.skill) if data is not None else None,
            noise=_noise(args),
            prelude=PRELUDE if args.prelude is None else args.prelude,
            on_kept=kept,
        )
    if done.kept < args.n:
        attempts = done.kept + done.failed
        where = f"; the {done.kept} kept are in {args.output}" if done.kept else ""
        raise NoResult(
            f"only {done.kept} of {args.n} demonstrations succeeded in {attempts} "
            f"attempts{where}"
        )
    assert data is not None  # n >= 1 were kept
    print(
        f"wrote {done.kept} {args.skill} demonstrations to {args.output} "
        f"({len(data)} in the dataset; {done.failed} failed attempts not kept)"
    )
    return 0


def _cmd_explore(args: argparse.Namespace) -> int:
    from nsil.datasets import Dataset
    from nsil.explore import graph_from_dataset, matcher
    from nsil.explore.explorer import check_snapshots
    from nsil.outputs import Outputs

    with Outputs() as out:
        target = out.file(args.output)
        pictures = check_snapshots(target.with_name(target.stem + "-snapshots"))
        data = Dataset(args.from_dataset) if args.from_dataset is not None else None

        def build(m: Any) -> Any:
            return graph_from_dataset(data, m) if data is not None else _explore_env(args, m)

        if args.matcher == "page":
            return _explore_with_page(args, out, target, pictures, build, data)
        kw: dict[str, Any] = {}
        if args.matcher == "ask":
            kw["folder"] = args.pairs
        g = _write_graph(build(matcher(args.matcher, **kw)), out, target, pictures)
    print(_wrote(target, g, pictures))
    return 0


def _write_graph(ex: Any, out: Any, target: Path, pictures: Path) -> Any:
    from nsil.explore import finish, save_snapshots

    save_snapshots(ex, pictures, target.parent, outputs=out)
    g = finish(ex.graph)
    out.put(target, g.to_json())
    out.commit()
    return g


def _wrote(target: Path, g: Any, pictures: Path) -> str:
    return (f"wrote {target}: {g.num_nodes} states, {g.num_edges} transitions; "
            f"node pictures in {pictures}/")


def _explore_with_page(
    args: argparse.Namespace, out: Any, target: Path, pictures: Path, build: Any, data: Any
) -> int:
    """``--matcher page``: ``build(matcher)`` (from the dataset ``data``, or exploring) asks
    the browser page (:mod:`nsil.web`); the answers are kept in ``<graph>-matching.json``
    beside the graph, so a run started again asks only what was never answered."""
    from nsil.errors import InputError
    from nsil.web.matching import Journal, MatchingSession, PageMatcher, build_with_page
    from nsil.web.server import start

    if data is None and args.dataset is not None:
        raise InputError(
            "--matcher page with --dataset: an undone answer explores again, and would record "
            "every demonstration twice; record first (--dataset, another matcher) and match "
            "the recording with --from-dataset X.zarr --matcher page"
        )
    journal = Journal(target.with_name(target.stem + "-matching.json"))
    total = 2 * data.successes() if data is not None else None
    session = MatchingSession(journal, total=total)
    m = PageMatcher(session)
    running = start(target.parent, host=args.host, port=args.port, session=session)
    print(f"matching page: {running.url} (answers kept in {journal.path})", flush=True)
    try:
        g = _write_graph(build_with_page(session, lambda: build(m)), out, target, pictures)
        session.finish(_wrote(target, g, pictures))
        time.sleep(1.0)  # the page's next poll shows it done
    finally:
        session.stop()
        running.stop()
    print(_wrote(target, g, pictures))
    return 0


def _explore_env(args: argparse.Namespace, m: Any) -> Any:
    """``nsil explore ENV``: runs the explorer with a progress line."""
    from nsil import envs
    from nsil.datasets import Dataset
    from nsil.envs.options import from_pairs

    options = from_pairs(args.env, args.set)
    data = None
    if args.dataset is not None:
        data = Dataset(args.dataset, env=args.env, env_config=options, mode="a")
    env = envs.make(args.env, seed=args.seed, **options)
    try:
        return _explore_in(args, env, data, m)
    finally:
        env.close()


def _explore_in(args: argparse.Namespace, env: Any, data: Any, m: Any) -> Any:
    from nsil.cli.progress import progress_bar
    from nsil.explore import explore

    with progress_bar(None) as bar:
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
            noise=_noise(args),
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
    return ex


def _noise(args: argparse.Namespace) -> Any:
    """The demonstrator's noise: the flags given, Noise's defaults for the rest."""
    from nsil.demos import Noise

    given = {"mean": args.noise_mean, "std": args.noise_std, "miss": args.noise_miss}
    return Noise(**{k: v for k, v in given.items() if v is not None})


def add_parsers(sub: Any) -> None:
    from nsil.cli.args import count, fraction
    from nsil.envs import ENVIRONMENTS

    de = sub.add_parser("demos", help="record scripted demonstrations into a zarr dataset")
    de.add_argument("env", choices=ENVIRONMENTS)
    de.add_argument("--skill", help="skill label (default: the environment's first: MOVE, or "
                    "LOAD for the forklift)")
    de.add_argument("-n", type=count(1), default=5, help="demonstrations (default: %(default)s)")
    de.add_argument("-o", "--output", required=True, help="dataset folder (X.zarr); appended to")
    de.add_argument(
        "--prelude",
        type=fraction,
        help="share of demonstrations started where another, unrecorded, scripted skill left "
        "the arm, as mid-task operators start (default: nsil.demos.recording's, 0.5)",
    )
    _common(de)
    de.set_defaults(func=_cmd_demos)

    ex = sub.add_parser("explore", help="build the transition graph of an environment")
    ex.add_argument("env", choices=ENVIRONMENTS, nargs="?", default="hanoi")
    ex.add_argument("-o", "--output", required=True, help="graph JSON file")
    ex.add_argument(
        "--matcher",
        choices=["detector", "image", "ask", "page"],
        default="detector",
        help="who decides that two snapshots show one state: the detector stand-in, the "
        "image matcher, a person at the terminal (ask) or in the browser (page; "
        "default: %(default)s)",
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
    from nsil.cli.serve import add_address

    add_address(ex)
    _common(ex)
    ex.set_defaults(func=_cmd_explore)


def _common(p: argparse.ArgumentParser) -> None:
    from nsil.cli.args import add_env_options, seed, share

    # No defaults here: nsil.demos.Noise holds them (the paper's noise, no lining-up error).
    add_env_options(p)
    p.add_argument("--seed", type=seed, default=0)
    p.add_argument(
        "--noise-mean",
        type=share,
        help="action noise mean, as a fraction of the command (default: the paper's, 0.5)",
    )
    p.add_argument(
        "--noise-std",
        type=share,
        help="action noise standard deviation, fraction of the command (default: the "
        "paper's, 0.3)",
    )
    p.add_argument(
        "--noise-miss",
        type=share,
        help="lining-up error before a descent, metres at most, corrected on the way down "
        "(default: none)",
    )
