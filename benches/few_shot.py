"""Few-shot repair of zero-shot skills (issue 18's "5 + experts"): where skills learned on
Hanoi 3x3 miss on a bigger Hanoi, the scripted demonstrator (the expert) shows each missed
operator again from the state before it; the steps that failed are fine-tuned on the old
demonstrations and these showings together, and the fine-tuned skills are then evaluated
like the zero-shot ones (``benches/zero_shot.py`` with the same evaluation seed, so that
before and after are the same tasks).

    python benches/few_shot.py --domain D --skills S --demos T/demos.zarr --size 7x5 \\
        --expert-seed 31 --experts 5 --out bench-results/few-shot/training-1
    python benches/zero_shot.py --domain D --skills bench-results/few-shot/training-1/skills \\
        --eval-seed E --sizes 7x5 --label "training 1, 5 + experts" --out ...

Expert tasks (tower transfers and random tasks in turn, drawn from ``--expert-seed``, never
an evaluation seed) run one at a time until ``--experts`` showings are kept or
``--max-tasks`` tasks have run; a task ends at its first miss. The steps fine-tuned are
those that ran to their step limit in a missed operator; a miss with none (the operator's
steps all ended, the scene elsewhere than predicted) counts every step of its operator that
has a policy. Each task is journaled (``experts.json``) and the showings are kept in
``experts.zarr``, so a stopped run goes on; the fine-tuned skills go to ``--out``/``skills``.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import tempfile
import time
from pathlib import Path
from typing import Any

from zero_shot import KINDS, size_seed

JOURNAL = "experts.json"


def affected(tasks: list[dict[str, Any]], library: Any) -> dict[str, list[int]]:
    """Per label, the 1-based steps to fine-tune: see the module's doc."""
    out: dict[str, set[int]] = {}
    for task in tasks:
        for op in task["operators"]:
            if op["success"]:
                continue
            steps = library.skills[op["label"]].steps
            trained = [k + 1 for k, st in enumerate(steps) if st.policy is not None]
            limited = [k + 1 for k, hit in enumerate(op["limited"]) if hit and k + 1 in trained]
            out.setdefault(op["label"], set()).update(limited or trained)
    return {label: sorted(ks) for label, ks in sorted(out.items())}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--domain", required=True, help="folder written by `nsil learn`")
    ap.add_argument("--skills", required=True, help="the zero-shot skills (`nsil train`)")
    ap.add_argument("--demos", required=True, nargs="+",
                    help="the datasets those skills were trained on")
    ap.add_argument("--grounding", help="default: DOMAIN/grounding.pt")
    ap.add_argument("--size", default="7x5", help="disks x pegs")
    ap.add_argument("--jitter", type=float, default=0.1, help="peg displacement (m)")
    ap.add_argument("--expert-seed", type=int, required=True)
    ap.add_argument("--experts", type=int, default=5, help="showings to keep")
    ap.add_argument("--max-tasks", type=int, default=30)
    ap.add_argument("--miss", type=float, default=None,
                    help="the expert's lining-up error in metres (default: Noise's)")
    ap.add_argument("--iterations", type=int, default=1000, help="fine-tuning iterations")
    ap.add_argument("--seed", type=int, default=0, help="fine-tuning seed")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    out = Path(args.out)
    disks, pegs = (int(x) for x in args.size.split("x"))
    settings = {"domain": str(args.domain), "skills": str(args.skills), "demos": args.demos,
                "size": args.size, "jitter": args.jitter, "expert_seed": args.expert_seed,
                "experts": args.experts, "max_tasks": args.max_tasks, "miss": args.miss}
    log = out / JOURNAL
    state: dict[str, Any] = {"settings": settings, "tasks": [], "seconds": 0.0}
    if log.exists():
        state = json.loads(log.read_text())
        if state.get("settings") != settings:
            ap.error(f"{log} is another run's; choose another --out")
        print(f"going on after {len(state['tasks'])} journaled task(s)", flush=True)

    import torch

    torch.set_num_threads(args.threads)
    from nsil._atomic import write_text
    from nsil.asp.model import LearnedDomain
    from nsil.datasets import Dataset
    from nsil.demos import Noise
    from nsil.evaluate import recorded_seeds
    from nsil.execution import solve
    from nsil.grounding import Grounding
    from nsil.skills.finetune import finetune_skills
    from nsil.skills.library import SkillLibrary

    learned = LearnedDomain.load(args.domain)
    library = SkillLibrary.load(args.skills)
    grounding = Grounding.load(args.grounding or Path(args.domain) / "grounding.pt")
    if any(args.expert_seed in seeds for seeds in recorded_seeds(library).values()):
        ap.error(f"--expert-seed {args.expert_seed} is a seed the skills were trained with")
    noise = Noise() if args.miss is None else Noise(miss=args.miss)
    options = {"disks": disks, "pegs": pegs, "peg_jitter": args.jitter}
    data = out / "experts.zarr"
    out.mkdir(parents=True, exist_ok=True)

    def shown() -> int:  # the dataset, not the journal: a showing kept just before a stop
        return len(Dataset(data)) if data.exists() else 0

    t0, spent = time.monotonic(), float(state["seconds"])
    while shown() < args.experts and len(state["tasks"]) < args.max_tasks:
        i = len(state["tasks"])
        kind = KINDS[i % 2]
        start, goal = ("initial", f"tower:peg{pegs}") if kind == "tower" else ("random",) * 2
        seed = size_seed(args.expert_seed, disks, pegs, 2 + i)
        result = solve("hanoi", learned, library, grounding, goal=goal, start=start,
                       episodes=1, seed=seed, env_options=options, experts=data,
                       max_experts=args.experts - shown(), expert_noise=noise)
        task = result.tasks[0].to_json() | {"kind": kind, "index": i, "seed": seed,
                                             "experts": result.experts}
        state["tasks"].append(task)
        state["seconds"] = spent + time.monotonic() - t0
        write_text(log, json.dumps(state, indent=1) + "\n")
        ok = sum(o["success"] for o in task["operators"])
        print(f"expert task {i + 1}: {kind}, {ok}/{len(task['operators'])} operators; "
              f"{'solved' if task['success'] else task['reason']}; showings {shown()}"
              f"/{args.experts}, {state['seconds'] / 60:.0f} min", flush=True)

    steps = affected(state["tasks"], library)
    target = out / "skills"
    if (target / "skills.json").exists():
        print(f"fine-tuned skills are there already: {target}")
        return
    if not steps or not shown():
        ap.error("no operator missed (or no showing was kept): nothing to fine-tune")
    print(f"fine-tuning {steps} on {shown()} showing(s) and the old demonstrations", flush=True)
    episodes = [ep for path in [*args.demos, str(data)] for ep in Dataset(path)]
    t1 = time.monotonic()
    tuned = finetune_skills(library, episodes, learned, steps, iterations=args.iterations,
                            seed=args.seed, source=", ".join([*args.demos, str(data)]))
    # Saved into a folder this run makes, then moved into place: nothing another run or a
    # person left in OUT is removed, and a stop leaves no half-written skills folder.
    partial = Path(tempfile.mkdtemp(prefix=".skills-", dir=out))
    try:
        tuned.save(partial / "skills")
        os.replace(partial / "skills", target)
    finally:
        shutil.rmtree(partial, ignore_errors=True)
    state["finetuned"] = {"steps": steps, "iterations": args.iterations, "seed": args.seed,
                          "seconds": round(time.monotonic() - t1, 1)}
    write_text(log, json.dumps(state, indent=1) + "\n")
    print(f"wrote {target} ({state['finetuned']['seconds']:.0f} s)")


if __name__ == "__main__":
    main()
