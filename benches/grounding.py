"""Grounding accuracy on held-out scenes (issue 18): a grounding learned from scenes of the
explored Hanoi 3x3 states, read on fresh 3x3 scenes and on every state of bigger instances
it never saw (their true valuations from ``fit_instance``), pegs displaced up to 10 cm.

    python benches/grounding.py --eval-seed 7001 --train-seed 11
    python benches/grounding.py --eval-seed 7001 --train-seed 11 --sizes 4x3 \\
        --per-node 1 --iterations 50          # a smoke run (minutes)

The training scenes come from ``--train-seed``, the held-out ones from ``--eval-seed``
(refused if equal). Writes ``--out``/``results.json`` (per instance: states grounded exactly,
with a 95 % Wilson interval, and each predicate's accuracy over all its tuples, with the
atoms it got wrong most often) and ``results.png``.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--eval-seed", type=int, required=True)
    ap.add_argument("--train-seed", type=int, default=0)
    ap.add_argument("--graph", default=None,
                    help="explored 3x3 graph (default: the shipped one)")
    ap.add_argument("--sizes", default="4x3,3x4,5x3",
                    help="held-out instances, disks x pegs, comma-separated")
    ap.add_argument("--per-node", type=int, default=6, help="training scenes per state")
    ap.add_argument("--iterations", type=int, default=1500, help="per classifier")
    ap.add_argument("--jitter", type=float, default=0.1, help="peg displacement (m)")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--out", default="bench-results/grounding")
    args = ap.parse_args()
    if args.eval_seed == args.train_seed:
        ap.error("--eval-seed must differ from --train-seed")
    sizes = [tuple(int(x) for x in s.split("x")) for s in args.sizes.split(",") if s]

    import torch

    torch.set_num_threads(args.threads)
    import nsil
    from nsil._atomic import write_text
    from nsil.envs import make
    from nsil.evaluate import wilson
    from nsil.explore.symbolic import model_graph
    from nsil.grounding import Grounding, arranged_scenes, truth
    from nsil.grounding.classifier import ClassifierConfig
    from nsil.main_job import robot_data_path

    out = Path(args.out)
    graph_path = Path(args.graph) if args.graph else robot_data_path() / "graph.json"
    graph = nsil.Graph.load(graph_path)
    t0 = time.monotonic()
    learned = nsil.learn_domain(graph, timeout=600)
    print(f"domain from {graph_path} in {time.monotonic() - t0:.0f} s", flush=True)

    def scenes_of(env: Any, g: Any, per_node: int, seed: int) -> list[Any]:
        t = time.monotonic()
        found = list(arranged_scenes(env, g, per_node, seed=seed))
        rate = len(found) / max(1e-9, time.monotonic() - t)
        print(f"  {len(found)} scenes ({rate:.1f} scenes/s)", flush=True)
        return found

    env = make("hanoi", disks=3, pegs=3, peg_jitter=args.jitter, seed=args.train_seed)
    try:
        print(f"training scenes: {args.per_node} per state of {graph.num_nodes}", flush=True)
        train = scenes_of(env, graph, args.per_node, args.train_seed)
        t0 = time.monotonic()
        grounding = Grounding.fit(learned, train, config=ClassifierConfig(
            iterations=args.iterations), seed=args.train_seed, progress=print)
        fit_s = time.monotonic() - t0
        print("held out: 3x3", flush=True)
        labelled = [(truth(learned, 0, n), s)
                    for n, s in scenes_of(env, graph, 1, args.eval_seed)]
    finally:
        env.close()
    rows = {"3x3": grounding.report(labelled, learned.instances[0].objects)}
    print(f"  3x3: {rows['3x3'].summary()}", flush=True)
    for disks, pegs in sizes:
        name = f"{disks}x{pegs}"
        print(f"held out: {name}", flush=True)
        env = make("hanoi", disks=disks, pegs=pegs, peg_jitter=args.jitter, seed=args.eval_seed)
        try:
            big, _ = model_graph(env)
            fitted = nsil.fit_instance(learned, big, timeout=600)
            labelled = [(truth(fitted, 0, n), s)
                        for n, s in scenes_of(env, big, 1, args.eval_seed)]
        finally:
            env.close()
        rows[name] = grounding.report(labelled, fitted.instances[0].objects)
        print(f"  {name}: {rows[name].summary()}", flush=True)

    result: dict[str, Any] = {
        "format": "nsil-grounding-bench",
        "version": 1,
        "graph": str(graph_path),
        "seeds": {"train": args.train_seed, "eval": args.eval_seed},
        "per_node": args.per_node,
        "iterations": args.iterations,
        "peg_jitter": args.jitter,
        "fit_seconds": round(fit_s, 1),
        "instances": {},
    }
    for name, rep in rows.items():
        lo, hi = wilson(rep.exact, rep.scenes)
        worst = {p.name: sorted({**p.false_true, **p.false_false}.items(),
                                key=lambda kv: -kv[1])[:5] for p in rep.predicates}
        result["instances"][name] = {
            "states": rep.scenes,
            "exact": rep.exact,
            "exact_interval": [round(lo, 4), round(hi, 4)],
            "accuracy": {p.name: round(p.accuracy, 5) for p in rep.predicates},
            "tuples": {p.name: p.total for p in rep.predicates},
            "most_wrong": worst,
        }
    out.mkdir(parents=True, exist_ok=True)
    write_text(out / "results.json", json.dumps(result, indent=1) + "\n")
    _plot(result, out / "results.png")
    print(f"wrote {out / 'results.json'} and {out / 'results.png'}")


def _plot(result: dict[str, Any], path: Path) -> None:
    from nsil._atomic import write_bytes
    from nsil.plots import png

    names = list(result["instances"])
    rows = [result["instances"][n] for n in names]
    share = [r["exact"] / r["states"] for r in rows]
    err = [[s - r["exact_interval"][0] for s, r in zip(share, rows, strict=True)],
           [r["exact_interval"][1] - s for s, r in zip(share, rows, strict=True)]]

    def draw(ax: Any) -> None:
        ax.bar(names, share, yerr=err, capsize=4, color="#4c72b0")
        for i, r in enumerate(rows):
            ax.text(i, 0.02, f"{r['exact']}/{r['states']}", ha="center", color="white")
        ax.set_ylim(0, 1.05)
        ax.set_ylabel("states grounded exactly")
        ax.set_title(f"grounding learned on Hanoi 3x3 (train seed {result['seeds']['train']}, "
                     f"eval seed {result['seeds']['eval']})", fontsize=9)

    write_bytes(path, png(draw, figsize=(1.4 * len(names) + 2, 3.2), dpi=120))


if __name__ == "__main__":
    main()
