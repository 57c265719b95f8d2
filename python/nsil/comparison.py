"""The paper's comparison (issue 20, its Figure 4): N-S beside the end-to-end baselines IL,
H-IL and H-IL Dense, each trained on a few demonstration counts with several trainings, all
evaluated on the same held-out tasks (:func:`nsil.evaluate.evaluate` and
:func:`~nsil.evaluate.evaluate_baseline`: one evaluation seed, one graph of states).

What a demonstration is differs by method, as in the paper: for N-S, ``demos`` is per skill
(label), each one skill shown once; for the baselines, ``demos`` full tasks, each a chain of
skills from a start to a goal (:mod:`nsil.baselines.full_task`; tower tasks and random
tasks in turn). Training ``k`` of every method and count uses the same seeds, so the cells
are paired. Every cell has its own folder, ``OUT/METHOD/demos-D/training-K``, with its
demonstrations, what it trained and ``evaluation/results.json``; a finished cell is kept
and a stopped one goes on (recorded demonstrations, training checkpoints, the evaluation's
journal), so the same call started again finishes the grid.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from nsil.errors import InputError

__all__ = ["METHODS", "Grid", "cell_folder", "plot", "rows", "run_cell", "run_grid",
           "training_seeds"]

METHODS = ("ns", "il", "hil", "hil-dense")
"""N-S and the paper's three baselines."""
NAMES = {"ns": "N-S", "il": "IL", "hil": "H-IL", "hil-dense": "H-IL Dense"}

Progress = Callable[[dict[str, Any]], None]


@dataclass(frozen=True)
class Grid:
    """What the comparison runs."""

    env: str
    eval_seed: int
    methods: tuple[str, ...] = METHODS
    demos: tuple[int, ...] = (5, 10, 30)
    trainings: int = 3
    episodes: int = 30
    """Evaluation tasks per kind and cell."""
    tasks: str = "both"
    env_options: Mapping[str, Any] = field(default_factory=dict)
    train_seed: int = 0
    explore_seed: int = 0
    iterations: int = 5000
    """Per policy (each step policy of N-S and H-IL, IL's one policy)."""
    rotations: int = 16
    miss: float | None = None
    """The demonstrator's lining-up error in metres (default: :class:`~nsil.demos.Noise`'s)."""

    def check(self) -> None:
        """Refuses a grid that cannot run, before anything does."""
        unknown = [m for m in self.methods if m not in METHODS]
        if unknown or not self.methods:
            raise InputError(f"methods are {', '.join(METHODS)}, not {unknown or 'none'}")
        if not self.demos or any(isinstance(d, bool) or d < 1 for d in self.demos):
            raise InputError(f"demonstration counts must be 1 or more, not {list(self.demos)}")
        if self.trainings < 1:
            raise InputError(f"trainings must be 1 or more, not {self.trainings}")
        used = {self.train_seed, self.explore_seed,
                *(s for seeds in training_seeds(self.train_seed, self.trainings) for s in seeds)}
        if self.eval_seed in used:
            raise InputError(f"evaluation seed {self.eval_seed} is one of the training seeds")


def training_seeds(train_seed: int, trainings: int) -> list[tuple[int, int, int]]:
    """(demonstration, policy, termination seed) per training, from ``train_seed``'s
    SeedSequence children: trainings independent of each other, and of the evaluation's
    streams (spawned from another seed). The evaluate bench draws its trainings' seeds
    here too, so its trainings and the grid's N-S cells with one ``train_seed`` agree."""
    out = []
    for child in np.random.SeedSequence(train_seed).spawn(trainings):
        demo, policy, stop = (int(x) for x in child.generate_state(3, np.uint32))
        out.append((demo, policy, stop))
    return out


def cell_folder(out: Path, method: str, demos: int, training: int) -> Path:
    return out / method / f"demos-{demos}" / f"training-{training}"


def run_grid(
    grid: Grid,
    out: str | Path,
    progress: Progress | None = None,
    workers: int = 1,
    ray: str | None = None,
    gpus: float = 0.0,
) -> list[dict[str, Any]]:
    """Runs every cell of ``grid`` not yet finished under ``out`` and returns every cell's
    summary (:func:`rows`); ``progress`` hears ``{"event": "cell", ...}`` as each starts and
    ends (and, with one worker, the evaluations' events in between). With ``workers`` > 1
    the cells run in that many processes at once (``"queued"`` as each is handed over):
    each cell's seeds are its own, so the results are the ones one worker would have had.
    With ``ray`` (a cluster's address, or ``"local"``) the cells run as Ray tasks instead,
    each with one CPU and ``gpus`` of a GPU, a task whose worker died run again
    (:mod:`nsil.ray_cells`)."""
    import nsil
    from nsil._atomic import write_text
    from nsil.envs import make
    from nsil.explore import DetectorMatcher, explore, finish

    grid.check()
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError(f"workers must be an integer of at least 1, not {workers!r}")
    if ray is not None and workers != 1:
        raise InputError("workers and ray do not go together: Ray places the cells itself")
    root = Path(out)
    root.mkdir(parents=True, exist_ok=True)
    settings = root / "grid.json"
    mine = json.loads(json.dumps(asdict(grid)))
    if settings.exists() and json.loads(settings.read_text()) != mine:
        raise InputError("holds another comparison's cells (its settings differ): choose "
                         "another folder", path=str(settings))
    write_text(settings, json.dumps(mine, indent=1) + "\n")
    # The graph and the domain, once for every cell.
    if not (root / "graph.json").exists():
        env = make(grid.env, seed=grid.explore_seed, **dict(grid.env_options))
        try:
            finish(explore(env, DetectorMatcher(), seed=grid.explore_seed).graph).save(
                root / "graph.json")
        finally:
            env.close()
    if "ns" in grid.methods and not (root / "learned" / "learned.json").exists():
        nsil.learn_domain(nsil.Graph.load(root / "graph.json"), timeout=600).save(
            root / "learned")
    todo = [(method, d, k + 1) for d in grid.demos for k in range(grid.trainings)
            for method in grid.methods
            if not (cell_folder(root, method, d, k + 1) / "evaluation" / "results.json").exists()]

    def tell(cell: tuple[str, int, int], state: str, **more: Any) -> None:
        if progress is not None:
            progress({"event": "cell", "method": cell[0], "demos": cell[1],
                      "training": cell[2], "state": state, **more})

    if ray is not None:
        from nsil.ray_cells import run_on_ray

        run_on_ray(ray, mine, root, todo, tell, gpus=gpus)
    elif workers == 1:
        for cell in todo:
            tell(cell, "start")
            seconds = run_cell(mine, str(root), *cell, progress)
            tell(cell, "done", seconds=seconds)
    else:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor, as_completed

        ctx = multiprocessing.get_context("spawn")  # no forked torch or MuJoCo state
        with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
            futures = {}
            for cell in todo:
                tell(cell, "queued")
                futures[pool.submit(run_cell, mine, str(root), *cell)] = cell
            for done in as_completed(futures):
                tell(futures[done], "done", seconds=done.result())
    return rows(root, grid)


def run_cell(grid: Mapping[str, Any], out: str, method: str, demos: int, training: int,
             progress: Progress | None = None) -> float:
    """One cell of the grid (``grid``: :class:`Grid`'s fields) from the graph and domain
    under ``out``, in a scene of its own; returns its seconds. A worker process runs this."""
    import torch

    import nsil
    from nsil.envs import make

    torch.set_num_threads(1)
    g = Grid(**{**grid, "methods": tuple(grid["methods"]), "demos": tuple(grid["demos"])})
    root = Path(out)
    graph = nsil.Graph.load(root / "graph.json")
    learned = nsil.LearnedDomain.load(root / "learned") if method == "ns" else None
    seeds = training_seeds(g.train_seed, g.trainings)[training - 1]
    t0 = time.monotonic()
    env = make(g.env, seed=g.explore_seed, **dict(g.env_options))
    try:
        _run_cell(g, env, graph, learned, method, demos, seeds,
                  cell_folder(root, method, demos, training), progress)
    finally:
        env.close()
    return time.monotonic() - t0


def _run_cell(grid: Grid, env: Any, graph: Any, learned: Any, method: str, demos: int,
              seeds: tuple[int, int, int], folder: Path, progress: Progress | None) -> None:
    from nsil._atomic import write_text
    from nsil.datasets import Dataset
    from nsil.demos import Noise
    from nsil.evaluate import JOURNAL, evaluate, evaluate_baseline
    from nsil.policy import PolicyConfig, TerminationConfig

    demo_seed, policy_seed, stop_seed = seeds
    noise = Noise() if grid.miss is None else Noise(miss=grid.miss)
    pcfg = PolicyConfig(iterations=grid.iterations, seed=policy_seed)
    tcfg = TerminationConfig(seed=stop_seed)
    options = dict(grid.env_options)
    folder.mkdir(parents=True, exist_ok=True)
    spent: dict[str, float] = {}
    t0 = time.monotonic()
    if method == "ns":
        from nsil.skills.library import train_skills

        data = Dataset(folder / "demos.zarr", env=env.name, env_config=options, mode="a")
        _record_skills(env, data, demos, demo_seed, noise)
        spent["demonstrations_s"] = time.monotonic() - t0
        t0 = time.monotonic()
        library = train_skills(list(Dataset(data.path)), learned, policy_config=pcfg,
                               termination_config=tcfg, folder=folder / "skills",
                               rotations=grid.rotations,
                               progress=_training(progress, method, "step policies"))
        spent["training_s"] = time.monotonic() - t0
        t0 = time.monotonic()
        result = evaluate(grid.env, learned, library, graph, episodes=grid.episodes,
                          seed=grid.eval_seed, tasks=grid.tasks, env_options=options,
                          progress=progress, journal=folder / "evaluation" / JOURNAL)
    else:
        data = Dataset(folder / "tasks.zarr", env=env.name, env_config=options, mode="a")
        _record_tasks(env, data, demos, demo_seed, noise, options)
        spent["demonstrations_s"] = time.monotonic() - t0
        t0 = time.monotonic()
        episodes = list(Dataset(data.path))
        agent: Any
        if method == "il":
            from nsil.baselines.il import train_il

            agent = train_il(episodes, config=pcfg, folder=folder / "il",
                             progress=_training(progress, method, "whole-task policy"))
        else:
            from nsil.baselines.high_level import HighLevelConfig
            from nsil.baselines.hil import train_hil

            agent = train_hil(episodes, dense=method == "hil-dense", policy_config=pcfg,
                              termination_config=tcfg, rotations=grid.rotations,
                              high_config=HighLevelConfig(seed=policy_seed),
                              folder=folder / "hil",
                              progress=_training(progress, method, "high level"))
        spent["training_s"] = time.monotonic() - t0
        t0 = time.monotonic()
        result = evaluate_baseline(grid.env, agent, graph, episodes=grid.episodes,
                                   seed=grid.eval_seed, tasks=grid.tasks, env_options=options,
                                   progress=progress, journal=folder / "evaluation" / JOURNAL)
    spent["evaluation_s"] = time.monotonic() - t0
    write_text(folder / "cell.json", json.dumps(
        {"method": method, "demos": demos, "seeds": list(seeds), **spent}, indent=1) + "\n")
    result.save(folder / "evaluation")


def _training(progress: Progress | None, method: str, what: str) -> Progress | None:
    """A training's events as the grid reports them: ``{"event": "train", "what": ...}``
    per iteration (``what`` names the policy: a skill's step, IL's policy, H-IL's high
    level), ``{"event": "step", ...}`` as each step policy starts; every one with the
    method."""
    if progress is None:
        return None
    report = progress

    def relay(ev: dict[str, Any]) -> None:
        if ev.get("event") == "step":
            report({**ev, "method": method})
            return
        name = f"{ev['label']} step {ev['step']}" if "label" in ev and "step" in ev else what
        report({**ev, "event": "train", "what": name, "method": method})

    return relay


def _record_skills(env: Any, data: Any, demos: int, seed: int, noise: Any) -> None:
    """Tops ``data`` up to ``demos`` successful demonstrations per label, tasks and layouts
    from ``seed`` alone (as the evaluate bench draws them)."""
    from nsil.demos.recording import top_up

    task_seq, layout_seq = np.random.SeedSequence(seed).spawn(2)
    env.rng = np.random.default_rng(layout_seq)
    try:
        top_up(env, data, demos, np.random.default_rng(task_seq), noise=noise)
    except ValueError as e:
        raise InputError(str(e)) from None


def _record_tasks(env: Any, data: Any, demos: int, seed: int, noise: Any,
                  options: Mapping[str, Any]) -> None:
    """Tops ``data`` up to ``demos`` successful full-task demonstrations (a failed one is
    kept as such and another task drawn, at most ``3 demos + 10`` in all)."""
    from nsil.baselines.full_task import demonstrate_task, tasks

    have = list(data)
    kept = sum(1 for ep in have if ep["success"])
    limit = 3 * demos + 10
    for i, (_, start, goal, demo_seed) in enumerate(tasks(env, limit, seed, options=options)):
        if kept >= demos:
            return
        if i < len(have):  # drawn and recorded by an earlier run
            continue
        demo = demonstrate_task(env, start, goal, seed=demo_seed, noise=noise)
        data.append(demo)
        kept += demo.success
    if kept < demos:
        raise InputError(f"only {kept} of {demos} full-task demonstrations succeeded in "
                         f"{limit} attempts")


def rows(out: str | Path, grid: Grid) -> list[dict[str, Any]]:
    """Per method and demonstration count: each finished training's tasks solved, and all
    of them pooled (rate, 95 % Wilson interval, the trainings' mean, mean advancement where
    the method reports it), with the compute the cells took (``hours``: the wall-clock
    time of their one-thread work, summed; on a shared machine more than its CPU time)."""
    from nsil.evaluate import Evaluation, wilson

    out = Path(out)
    table = []
    for method in grid.methods:
        for d in grid.demos:
            solved = ran = 0
            rates, advance, seconds, done = [], [], 0.0, 0
            for k in range(grid.trainings):
                folder = cell_folder(out, method, d, k + 1)
                if not (folder / "evaluation" / "results.json").exists():
                    continue
                ev = Evaluation.load(folder / "evaluation")
                s, n = ev.solved()
                solved, ran, done = solved + s, ran + n, done + 1
                rates.append(s / n)
                advance += [1.0 if e.success else (e.advancement or 0.0) for e in ev.episodes
                            if e.advancement is not None or e.success]
                cell = json.loads((folder / "cell.json").read_text())
                seconds += sum(v for k2, v in cell.items() if k2.endswith("_s"))
            if not ran:
                continue
            lo, hi = wilson(solved, ran)
            table.append({
                "method": method, "name": NAMES[method], "demos": d, "trainings": done,
                "solved": solved, "of": ran, "rate": solved / ran, "interval": [lo, hi],
                "mean": float(np.mean(rates)),
                "advancement": float(np.mean(advance)) if advance else None,
                "hours": round(seconds / 3600, 3),
            })
    return table


def plot(table: Sequence[dict[str, Any]], env: str) -> bytes:
    """Success over demonstrations, one line per method, 95 % intervals (the paper's
    Figure 4, one panel)."""
    from nsil.plots import png

    def draw(ax: Any) -> None:
        for method in dict.fromkeys(r["method"] for r in table):
            mine = sorted((r for r in table if r["method"] == method), key=lambda r: r["demos"])
            x = [r["demos"] for r in mine]
            y = [100 * r["rate"] for r in mine]
            err = [[100 * (r["rate"] - r["interval"][0]) for r in mine],
                   [100 * (r["interval"][1] - r["rate"]) for r in mine]]
            ax.errorbar(x, y, yerr=err, marker="o", capsize=3, label=NAMES[method])
        ax.set_xscale("log")
        ticks = sorted({r["demos"] for r in table})
        ax.set_xticks(ticks, [str(t) for t in ticks])
        ax.set_ylim(-3, 103)
        ax.set_xlabel("demonstrations (N-S: per skill; baselines: full tasks)")
        ax.set_ylabel("tasks solved (%), 95 % Wilson interval")
        ax.set_title(env)
        ax.legend(fontsize=8)

    return png(draw, figsize=(5.5, 3.8))
