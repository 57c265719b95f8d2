"""The held-out evaluation over independent trainings (issue 17's protocol): explore and
learn the domain once, then for each of ``--trainings`` trainings record ``--demos``
demonstrations per skill and train every action step (each training its own demonstration
and training seeds, derived from ``--train-seed``), and evaluate every training on the
held-out ``--eval-seed`` with ``nsil.evaluate``.

    python benches/evaluate_skills.py hanoi --eval-seed 1000 --episodes 30
    python benches/evaluate_skills.py stack --eval-seed 1000 --demos 10
    python benches/evaluate_skills.py hanoi --eval-seed 1000 --iterations 20 --demos 1 \\
        --episodes 1 --set disks=2        # a smoke run (minutes)

On two cores, run the trainings side by side, then put them in one table. Start the second
only once the first has printed "training 1/3" (it has saved the explored graph and the
learned domain, which the others then read instead of writing them too):

    python benches/evaluate_skills.py hanoi --eval-seed 1000 --only 1 &
    python benches/evaluate_skills.py hanoi --eval-seed 1000 --only 2; wait
    python benches/evaluate_skills.py hanoi --eval-seed 1000 --only 3
    python benches/evaluate_skills.py hanoi --eval-seed 1000 --combine

Demonstrations and evaluation share the layout range: Hanoi's pegs move up to the
option's maximum (``peg_jitter`` 0.1 m) unless ``--set`` says otherwise. Writes under
``--out``/ENV: ``graph.json`` and ``learned/`` (reused when there), per training
``training-K/`` (``demos.zarr``, ``skills/``, ``evaluation/results.{json,png}``,
``training.json``: its seeds and timings), and the combined table in
``combined/results.json`` and ``results.png``.

A training stopped midway (the machine, a session's end) goes on when the same command is
run again: the recorded demonstrations are kept, the training resumes from its
checkpoints, and the evaluation from the episodes in ``evaluation/partial.json``; the
seconds each part took are summed over the runs (``spent.json`` until it is done).
"""

from __future__ import annotations

import argparse
import json
import time
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

from nsil.comparison import training_seeds
from nsil.demos.recording import PRELUDE
from nsil.envs import ENVIRONMENTS
from skills_end_to_end import record_demonstrations, train


class Spent:
    """The seconds each part of one training took (demonstrations, training, evaluation),
    summed over the runs that worked on it: a run stopped midway leaves them in
    ``spent.json``, which the finished training's ``training.json`` replaces."""

    def __init__(self, folder: Path) -> None:
        self.path = folder / "spent.json"
        self.parts: dict[str, float] = (
            json.loads(self.path.read_text()) if self.path.is_file() else {}
        )
        self.last = time.monotonic()

    def add(self, part: str, seconds: float) -> float:
        """Adds ``seconds`` to ``part``, saves, and returns its total."""
        from nsil._atomic import write_text

        self.parts[part] = self.parts.get(part, 0.0) + seconds
        self.path.parent.mkdir(parents=True, exist_ok=True)
        write_text(self.path, json.dumps(self.parts) + "\n")
        self.last = time.monotonic()
        return self.parts[part]

    def progress(self, ev: dict[str, Any]) -> None:
        """The evaluation's progress: one line per episode, its time added as it ends."""
        if ev["event"] == "start":
            self.last = time.monotonic()
            if ev["resumed"]:
                print(f"  resuming the evaluation after {ev['resumed']}/{ev['of']} episodes",
                      flush=True)
            return
        if ev["event"] != "episode":
            return
        self.add("evaluation_s", time.monotonic() - self.last)
        e = ev["episode"]
        rate = ev["seconds"] / (ev["done"] - ev["resumed"])
        print(f"  episode {ev['done']}/{ev['of']} {e.kind} {e.start}->{e.goal}: "
              f"{'ok' if e.success else 'FAIL (' + e.cause.key + ')'}; "
              f"{ev['successes']} solved, {rate:.0f} s/episode, "
              f"ETA {rate * (ev['of'] - ev['done']) / 60:.0f} min", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("env", choices=list(ENVIRONMENTS))
    ap.add_argument("--eval-seed", type=int, required=True,
                    help="held-out evaluation seed (never a training or tuning seed)")
    ap.add_argument("--train-seed", type=int, default=0,
                    help="seed the trainings' demonstration and training seeds come from")
    ap.add_argument("--explore-seed", type=int, default=0)
    ap.add_argument("--trainings", type=int, default=3)
    ap.add_argument("--demos", type=int, default=5, help="demonstrations per label")
    ap.add_argument("--episodes", type=int, default=30, help="evaluation tasks per kind")
    ap.add_argument("--tasks", choices=["random", "tower", "both"], default=None,
                    help="default: both for hanoi and stack, else random")
    ap.add_argument("--iterations", type=int, default=5000)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="environment option for demonstrations and evaluation")
    ap.add_argument("--out", default="bench-results/evaluate")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--prelude", type=float, default=PRELUDE,
                    help="share of demonstrations recorded after an unrecorded scripted skill")
    ap.add_argument("--rotations", type=int, default=16)
    ap.add_argument("--miss", type=float, default=None,
                    help="the demonstrator's lining-up error in metres (default: Noise's)")
    ap.add_argument("--policy", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--termination", action="append", default=[], metavar="KEY=VALUE")
    which = ap.add_mutually_exclusive_group()
    which.add_argument("--only", type=int, default=None, metavar="K",
                       help="run training K (1-based) alone, without the combined table")
    which.add_argument("--combine", action="store_true",
                       help="only put the trainings' saved evaluations in one table")
    args = ap.parse_args()
    if args.only is not None and not 1 <= args.only <= args.trainings:
        ap.error(f"--only {args.only}: the trainings are 1-{args.trainings}")

    import torch

    torch.set_num_threads(args.threads)
    import nsil
    from nsil._atomic import write_text
    from nsil.datasets import Dataset
    from nsil.demos import Noise
    from nsil.envs import make
    from nsil.envs.options import OPTIONS, from_pairs
    from nsil.evaluate import JOURNAL, Evaluation, check_output, combine, evaluate
    from nsil.explore import DetectorMatcher, explore, finish
    from nsil.skills.library import SkillLibrary

    options = from_pairs(args.env, args.set)
    if args.env == "hanoi":
        options.setdefault("peg_jitter", OPTIONS["hanoi"]["peg_jitter"].high)
    tasks = args.tasks or ("both" if args.env in ("hanoi", "stack") else "random")
    seeds = training_seeds(args.train_seed, args.trainings)
    used = {args.train_seed, args.explore_seed, *(s for pair in seeds for s in pair)}
    if args.eval_seed in used:
        ap.error(f"--eval-seed {args.eval_seed} is one of the training seeds {sorted(used)}")
    out = Path(args.out) / args.env
    folders = [out / f"training-{k + 1}" for k in range(args.trainings)]
    runs = [k for k in range(args.trainings) if args.only in (None, k + 1)]
    if args.combine:
        runs = []
        missing = [f.name for f in folders
                   if not (f / "training.json").is_file() or not (f / "evaluation").is_dir()]
        if missing:
            ap.error(f"not trained and evaluated yet: {', '.join(missing)} under {out} "
                     "(--only K)")
    else:
        for k in runs:
            check_output(folders[k] / "evaluation")  # checked before hours of work
    if args.only is None:
        check_output(out / "combined")

    graph_path = out / "graph.json"
    env = make(args.env, seed=args.explore_seed, **options)
    t0 = time.monotonic()
    if graph_path.exists():
        graph = nsil.Graph.load(graph_path)
    else:
        out.mkdir(parents=True, exist_ok=True)
        graph = finish(explore(env, DetectorMatcher(), seed=args.explore_seed).graph)
        graph.save(graph_path)
    if (out / "learned" / "learned.json").exists():
        learned = nsil.LearnedDomain.load(out / "learned")
    else:
        learned = nsil.learn_domain(graph, timeout=600)
        learned.save(out / "learned")
    print(f"graph {graph.num_nodes}/{graph.num_edges}, domain in {time.monotonic() - t0:.0f} s; "
          f"options {options}, tasks {tasks}, evaluation seed {args.eval_seed}", flush=True)

    noise = Noise() if args.miss is None else Noise(miss=args.miss)
    for k in runs:
        folder, (demo_seed, policy_seed, stop_seed) = folders[k], seeds[k]
        print(f"training {k + 1}/{args.trainings}: demonstration seed {demo_seed}, policy "
              f"seed {policy_seed}, termination seed {stop_seed}", flush=True)
        spent = Spent(folder)
        t0 = time.monotonic()
        data = Dataset(folder / "demos.zarr", env=env.name, env_config=options, mode="a")
        # The demonstrations' tasks and their layouts (the env's resets) from this
        # training's seed alone, not from what earlier trainings left in the env.
        task_seq, layout_seq = np.random.SeedSequence(demo_seed).spawn(2)
        env.rng = np.random.default_rng(layout_seq)
        record_demonstrations(env, data, args.demos, np.random.default_rng(task_seq),
                              prelude=args.prelude, noise=noise)
        demos_s = spent.add("demonstrations_s", time.monotonic() - t0)
        shown = dict(sorted(Counter(
            f"{ep['label']} {ep['entities'][0]}" for ep in Dataset(data.path) if ep["success"]
        ).items()))
        print(f"  demonstrated: {shown}", flush=True)
        t0 = time.monotonic()
        train(list(Dataset(data.path)), learned, folder / "skills", iterations=args.iterations,
              seed=policy_seed, policy=args.policy, termination=args.termination,
              rotations=args.rotations, termination_seed=stop_seed)
        train_s = spent.add("training_s", time.monotonic() - t0)
        lib = SkillLibrary.load(folder / "skills")
        ev = evaluate(args.env, learned, lib, graph, episodes=args.episodes, seed=args.eval_seed,
                      tasks=tasks, env_options=options, progress=spent.progress,
                      journal=folder / "evaluation" / JOURNAL)
        ev.save(folder / "evaluation")  # and drops the journal
        timing = {"demonstration_seed": demo_seed, "policy_seed": policy_seed,
                  "termination_seed": stop_seed, "demonstrated": shown,
                  "demonstrations_s": demos_s, "training_s": train_s,
                  "evaluation_s": spent.add("evaluation_s", time.monotonic() - spent.last),
                  "policy_s": {f"{label} step {st.index + 1}": st.seconds
                               for label, sk in lib.skills.items() for st in sk.steps
                               if st.policy is not None}}
        write_text(folder / "training.json", json.dumps(timing, indent=1) + "\n")
        spent.path.unlink()
        print(ev.table(), flush=True)
    if args.only is not None:
        env.close()
        return
    evaluations = [Evaluation.load(f / "evaluation") for f in folders]
    timing = [json.loads((f / "training.json").read_text()) for f in folders]
    settings = dict(vars(args)) | {"env_options": options}
    table = combine(evaluations, [f.name for f in folders],
                    info={"settings": settings, "trainings": timing})
    table.save(out / "combined")
    print(table.table())
    for f, t in zip(folders, timing, strict=True):
        per = list(t["policy_s"].values()) or [0.0]
        print(f"{f.name}: demonstrations {t['demonstrations_s']:.0f} s, training "
              f"{t['training_s']:.0f} s ({len(t['policy_s'])} policies, {min(per):.0f}-"
              f"{max(per):.0f} s each), evaluation {t['evaluation_s']:.0f} s")
    print(f"wrote {out / 'combined' / 'results.json'} and results.png")
    env.close()


if __name__ == "__main__":
    main()
