"""The whole pipeline in the simulator: explore, learn the domain, record demonstrations,
train every action step, then plan and act on random tasks (the issue's results table).

    python benches/skills_end_to_end.py stack --demos 5 --episodes 30
    python benches/skills_end_to_end.py hanoi --demos 5 --episodes 30 --iterations 5000
    python benches/skills_end_to_end.py stack --miss 0.015      # demonstrations that correct

Writes the explored graph, the learned domain, the dataset, the trained skills and
``results.json`` (per episode: success, operators, which step failed) into ``--out``, and
``results.png``: how the tasks ended (solved, each failure cause) and the training losses.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from nsil.demos.recording import PRELUDE


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("env", choices=["stack", "hanoi", "nut-assembly", "kitchen"])
    ap.add_argument("--demos", type=int, default=5, help="demonstrations per label")
    ap.add_argument("--episodes", type=int, default=30)
    ap.add_argument("--iterations", type=int, default=5000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="bench-results/e2e")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--prelude", type=float, default=PRELUDE,
                    help="share of demonstrations recorded after an unrecorded scripted skill "
                         "(the arm where a skill leaves it, not at home)")
    ap.add_argument("--rotations", type=int, default=16, help="turned copies per demonstration")
    ap.add_argument("--miss", type=float, default=None,
                    help="the demonstrator's lining-up error in metres (default: Noise's)")
    ap.add_argument("--policy", action="append", default=[], metavar="KEY=VALUE",
                    help="a PolicyConfig setting (repeatable)")
    ap.add_argument("--termination", action="append", default=[], metavar="KEY=VALUE",
                    help="a TerminationConfig setting (repeatable; delete the saved "
                         "termination.pt files to refit them)")
    args = ap.parse_args()

    import torch

    torch.set_num_threads(args.threads)
    import nsil
    from nsil.datasets import Dataset
    from nsil.demos import Noise
    from nsil.envs import make
    from nsil.execution import Executor
    from nsil.explore import DetectorMatcher, explore, finish
    from nsil.skills.library import SkillLibrary

    out = Path(args.out) / args.env
    out.mkdir(parents=True, exist_ok=True)
    env = make(args.env, seed=args.seed)
    t0 = time.monotonic()
    graph_path = out / "graph.json"
    if graph_path.exists():
        graph = nsil.Graph.load(graph_path)
    else:
        graph = finish(explore(env, DetectorMatcher(), seed=args.seed).graph)
        graph.save(graph_path)
    explore_s = time.monotonic() - t0
    t0 = time.monotonic()
    learned = nsil.learn_domain(graph, timeout=600)
    learned.save(out / "learned")
    learn_s = time.monotonic() - t0
    print(f"graph {graph.num_nodes}/{graph.num_edges} ({explore_s:.0f} s), domain learned "
          f"in {learn_s:.1f} s", flush=True)

    noise = Noise() if args.miss is None else Noise(miss=args.miss)
    data = Dataset(out / "demos.zarr", env=env.name, mode="a")
    record_demonstrations(env, data, args.demos, np.random.default_rng(args.seed),
                          prelude=args.prelude, noise=noise)
    episodes = [ep for ep in Dataset(data.path)]
    t0 = time.monotonic()
    lib = train(episodes, learned, out / "skills", iterations=args.iterations, seed=args.seed,
                policy=args.policy, termination=args.termination, rotations=args.rotations)
    train_s = time.monotonic() - t0
    lib = SkillLibrary.load(out / "skills")
    per_step = {f"{lab}/step{st.index + 1}": {"seconds": st.seconds, "free": st.free,
                                             "focus": st.focus, "anchor": st.anchor,
                                             "goal_dims": st.stop.dims,
                                             "termination_accuracy": st.stop.accuracy}
                for lab, sk in lib.skills.items() for st in sk.steps}
    print(f"trained {len(per_step)} steps in {train_s:.0f} s", flush=True)

    runner = Executor(env, learned, lib, graph, seed=args.seed, probe=env.detect)
    patterns = {lab: sk.info.get("patterns", []) for lab, sk in lib.skills.items()}
    results = []
    erng = np.random.default_rng(args.seed + 1)
    start = graph.nodes[0]
    for i in range(args.episodes):
        goal = graph.nodes[int(erng.integers(1, graph.num_nodes))]
        env.rng = np.random.default_rng(args.seed * 1000 + i)
        env.reset(env.initial_config())
        ep = runner.solve(goal, start=start)
        missed = next((op for op in ep.operators if not op.success), None)
        results.append({"goal": goal, "success": ep.success, "plans": ep.plans,
                        "failed": ep.failed_step, "reason": ep.reason,
                        "cause": cause(missed, patterns.get(missed.label, []))
                        if missed is not None else ("" if ep.success else ep.reason),
                        "operators": [{"op": [op.label, *op.args], "steps": op.steps,
                                       "limited": op.limited, "success": op.success,
                                       "detected": [str(c) for c in op.probes]}
                                      for op in ep.operators], "seconds": ep.seconds})
        rate = np.mean([r["success"] for r in results])
        print(f"episode {i + 1}/{args.episodes}: {'ok' if ep.success else 'FAIL'} "
              f"({ep.failed_step or ep.reason or ''}) running success {100 * rate:.0f} %",
              flush=True)
    causes: dict[str, int] = {}
    for r in results:
        if not r["success"]:
            causes[r["cause"]] = causes.get(r["cause"], 0) + 1
    for what, count in sorted(causes.items(), key=lambda kv: -kv[1]):
        print(f"failed {count}x: {what}")
    summary = {"env": args.env, "failure_causes": causes, "explore_seconds": explore_s,
               "learn_seconds": learn_s,
               "train_seconds": train_s, "steps": per_step,
               "success_rate": float(np.mean([r["success"] for r in results])),
               "episodes": results}
    (out / "results.json").write_text(json.dumps(summary, indent=1))
    plot(summary, lib, out / "results.png")
    print(f"wrote {out / 'results.json'} and {out / 'results.png'}")
    print(json.dumps({k: v for k, v in summary.items() if k != "episodes"}, indent=1))


def record_demonstrations(env: Any, data: Any, demos: int, rng: np.random.Generator, *,
                          prelude: float, noise: Any) -> None:
    """Tops ``data`` up to ``demos`` successful demonstrations per label of ``env``
    (:func:`nsil.demos.recording.top_up`); exits with its reason when a label keeps failing."""
    from nsil.demos.recording import top_up

    try:
        top_up(env, data, demos, rng, noise=noise, prelude=prelude)
    except ValueError as e:
        raise SystemExit(str(e)) from None


def train(episodes: list[dict[str, Any]], learned: Any, folder: Path, *, iterations: int,
          seed: int, policy: list[str], termination: list[str], rotations: int,
          termination_seed: int | None = None) -> Any:
    """Trains every action step into ``folder`` (resumed if there), printing progress;
    ``policy`` and ``termination``: KEY=VALUE settings (``seed`` the policies' seed and
    ``termination_seed``, when given, the terminations' unless ``termination`` sets it)."""
    from nsil.options import key_values
    from nsil.policy import PolicyConfig, TerminationConfig
    from nsil.skills.library import train_skills

    def progress(ev: dict[str, Any]) -> None:
        if ev["event"] == "step":
            print(f"training {ev['label']} step {ev['step']}/{ev['of']} (outputs "
                  f"{ev['free']})", flush=True)
        elif ev["event"] == "train" and ev["iteration"] % 500 == 0:
            print(f"  {ev['label']} step {ev['step']}: iteration {ev['iteration']}/{ev['of']}, "
                  f"loss {ev['loss']:.4f}, {ev['seconds']:.0f} s", flush=True)

    settings = key_values(policy, "--policy")
    pcfg = PolicyConfig(**{"iterations": iterations, "seed": seed, **settings})
    tsettings = key_values(termination, "--termination")
    if termination_seed is not None:
        tsettings.setdefault("seed", termination_seed)
    tcfg = TerminationConfig(**tsettings)
    return train_skills(episodes, learned, policy_config=pcfg, termination_config=tcfg,
                        folder=folder, progress=progress, rotations=rotations)


def plot(summary: dict[str, Any], lib: Any, path: Path) -> None:
    """Two panels: how the tasks ended (successes and each kind of failure), and every
    action step's training loss (a running mean over 100 iterations)."""
    from nsil._atomic import write_bytes
    from nsil.plots import png

    kinds: dict[str, int] = {"solved": 0}
    for r in summary["episodes"]:
        kind = "solved" if r["success"] else (r["cause"].split(":")[0] or "other")
        kinds[kind] = kinds.get(kind, 0) + 1

    def draw(axes: Any) -> None:
        left, right = axes
        colours = ["#55a868"] + ["#c44e52"] * (len(kinds) - 1)
        left.bar(list(kinds), list(kinds.values()), color=colours)
        left.set_ylabel("tasks")
        left.set_title(f"{summary['env']}: {len(summary['episodes'])} tasks, "
                       f"{100 * summary['success_rate']:.0f} % solved")
        left.tick_params(axis="x", labelrotation=20)
        for label, skill in lib.skills.items():
            for st in skill.steps:
                if st.policy is None or not st.policy.losses:
                    continue
                loss = np.asarray(st.policy.losses)
                k = min(100, len(loss))
                right.plot(np.convolve(loss, np.ones(k) / k, mode="valid"),
                           label=f"{label} step {st.index + 1}", linewidth=1)
        right.set_yscale("log")
        right.set_xlabel("iteration")
        right.set_ylabel("denoising loss")
        right.set_title("policy training")
        right.legend(fontsize=7)

    write_bytes(path, png(draw, 1, 2, figsize=(11, 3.6), dpi=120))


def cause(op: Any, patterns: list[dict[str, Any]]) -> str:
    """Which part of a missed pick-and-place went wrong, from the detector's reading after
    each action step (evaluation only): the grasp (the object not lifted after the step
    that follows the first still step), the carry (no longer lifted before the release),
    the placing (not on its target at the end), or something else moved."""
    still = [k for k, p in enumerate(patterns) if not p.get("driving")]
    obj, target = op.args[0], op.args[-1]
    probes = op.probes
    limited = [k + 1 for k, lim in enumerate(op.limited) if lim]
    note = f" (steps at their limit: {limited})" if limited else ""
    if len(still) < 2 or len(probes) != len(patterns):
        return f"{op.label} missed its effect{note}"
    lift, release = still[0] + 1, still[1]
    if not probes[lift].holds("lifted", obj):
        return f"grasp missed: {obj} not lifted after step {lift + 1}{note}"
    if not probes[release - 1].holds("lifted", obj):
        return f"dropped while carrying: {obj} not held before step {release + 1}{note}"
    if not probes[-1].holds("on", obj, target):
        return f"placed wrong: {obj} not on {target} at the end{note}"
    return f"another object moved{note}"


if __name__ == "__main__":
    main()
