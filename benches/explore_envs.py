"""Exploring the simulated environments (the paper's Build_Graph) and checking the graphs.

For each setup: breadth-first exploration with the scripted skills and the detector as the
matcher, every demonstration recorded in a zarr dataset; the explored graph is compared with
the state graph of the environment's reference PDDL (labelled isomorphism). Then the graph
is rebuilt from the dataset by the image matcher alone, and its agreement with the detector
is measured over all pairs of recorded snapshots.

    python benches/explore_envs.py                 # stack, hanoi-3x3, nut-assembly, kitchen
    python benches/explore_envs.py --only hanoi-2x3
"""

from __future__ import annotations

import argparse
import itertools
import json
import tempfile
import time
from pathlib import Path
from typing import Any

import nsil
from nsil import reference
from nsil.datasets import Dataset
from nsil.envs import make
from nsil.envs.base import Config
from nsil.explore import (
    DetectorMatcher,
    ImageMatcher,
    Snapshot,
    explore,
    finish,
    graph_from_dataset,
)

SETUPS: dict[str, tuple[str, dict[str, Any], Any]] = {
    "stack": ("stack", {}, lambda: reference.stack(3)),
    "hanoi-2x3": ("hanoi", {"disks": 2, "pegs": 3}, lambda: reference.hanoi(2, 3)),
    "hanoi-3x3": ("hanoi", {"disks": 3, "pegs": 3}, lambda: reference.hanoi(3, 3)),
    "nut-assembly-2x2": ("nut-assembly", {}, lambda: reference.nut_stacks(2, 2)),
    "kitchen": ("kitchen", {}, reference.kitchen),
}
DEFAULT = ["stack", "hanoi-3x3", "nut-assembly-2x2", "kitchen"]


def run(name: str, folder: Path, seed: int) -> dict[str, Any]:
    kind, cfg, ref = SETUPS[name]
    env = make(kind, seed=seed, **cfg)
    data = Dataset(folder / f"{name}.zarr", env=env.name, env_config=cfg, mode="a")
    t0 = time.monotonic()
    ex = explore(env, DetectorMatcher(), seed=seed, dataset=data)
    seconds = time.monotonic() - t0
    graph = finish(ex.graph)
    expected = reference.anonymous_graph(ref())
    snaps = [
        Snapshot(ep[f"{w}_png"], Config.of(ep[w]))
        for ep in Dataset(data.path)
        for w in ("start", "end")
    ]
    im = ImageMatcher()
    agree = total = 0
    for a, b in itertools.combinations(snaps, 2):
        total += 1
        agree += im.same(a, b) == (a.config == b.config)
    by_image = finish(graph_from_dataset(Dataset(data.path), ImageMatcher()).graph)
    row = {
        "setup": name,
        "states": graph.num_nodes,
        "transitions": graph.num_edges,
        "reference": [expected.num_nodes, expected.num_edges],
        "isomorphic": nsil.isomorphic(graph, expected),
        "demos": ex.demos,
        "failures": ex.failures,
        "seconds": seconds,
        "steps": ex.steps,
        "steps_per_second": env.steps_per_second(),
        "image_agreement": agree / total if total else 1.0,
        "pairs": total,
        "image_graph": [by_image.num_nodes, by_image.num_edges],
        "image_graph_isomorphic": nsil.isomorphic(by_image, graph),
    }
    graph.save(folder / f"{name}.json")
    env.close()
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", help="comma-separated setups: " + ", ".join(SETUPS))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="bench-results")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.only.split(",") if args.only else DEFAULT:
            rows.append(run(name, Path(tmp), args.seed))
            r = rows[-1]
            print(
                f"{name}: {r['states']}/{r['transitions']} (reference "
                f"{r['reference'][0]}/{r['reference'][1]}), isomorphic {r['isomorphic']}, "
                f"{r['demos']} demos in {r['seconds']:.0f} s",
                flush=True,
            )
    print(
        "\n| setup | states / transitions | reference | isomorphic | demos (retries) "
        "| time | steps/s | image matcher: agreement, graph |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        retries = r["demos"] - r["transitions"]
        print(
            f"| {r['setup']} | {r['states']} / {r['transitions']} | {r['reference'][0]} / "
            f"{r['reference'][1]} | {r['isomorphic']} | {r['demos']} ({retries}) | "
            f"{r['seconds']:.0f} s | {r['steps_per_second']:.0f} | "
            f"{100 * r['image_agreement']:.2f} % of {r['pairs']} pairs, "
            f"{'same graph' if r['image_graph_isomorphic'] else 'different graph'} |"
        )
        for f in r["failures"]:
            print(f"    failed every try: {f}")
    (out / "explore_envs.json").write_text(json.dumps(rows, indent=1))
    print(f"wrote {out / 'explore_envs.json'}")


if __name__ == "__main__":
    main()
