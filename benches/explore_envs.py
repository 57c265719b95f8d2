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

import numpy as np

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
    "forklift": ("forklift", {}, lambda: reference.forklift(1, 1)),
    "pallet-storage-2x2": ("pallet-storage", {}, lambda: reference.forklift(2, 2)),
    "pallet-storage-2x3": (
        "pallet-storage", {"locations": 3}, lambda: reference.forklift(2, 3)
    ),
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
    pairs = list(itertools.combinations(snaps, 2))
    # The image matcher as shipped, and calibrated on 10 % of the pairs (at least 20, at
    # most 500) labelled by the detector, as a person's first answers would calibrate it.
    rng = np.random.default_rng(seed)
    k = min(len(pairs), max(20, min(500, len(pairs) // 10)))
    sample = [pairs[i] for i in rng.choice(len(pairs), size=k, replace=False)]
    calibrated = ImageMatcher.calibrated([(a, b, a.config == b.config) for a, b in sample])
    agreement = {}
    graphs = {}
    for key, im in (("default", ImageMatcher()), ("calibrated", calibrated)):
        agree = sum(im.same(a, b) == (a.config == b.config) for a, b in pairs)
        agreement[key] = agree / len(pairs) if pairs else 1.0
        graphs[key] = finish(graph_from_dataset(Dataset(data.path), im).graph)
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
        "pairs": len(pairs),
        "calibration_pairs": k,
        "max_changed_calibrated": calibrated.max_changed,
        **{f"image_agreement_{key}": v for key, v in agreement.items()},
        **{f"image_graph_{key}": [g.num_nodes, g.num_edges] for key, g in graphs.items()},
        **{f"image_graph_isomorphic_{key}": nsil.isomorphic(g, graph) for key, g in graphs.items()},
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
        "| time | steps/s | image matcher as shipped | calibrated |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        retries = r["demos"] - r["transitions"]
        print(
            f"| {r['setup']} | {r['states']} / {r['transitions']} | {r['reference'][0]} / "
            f"{r['reference'][1]} | {r['isomorphic']} | {r['demos']} ({retries}) | "
            f"{r['seconds']:.0f} s | {r['steps_per_second']:.0f} | "
            + " | ".join(
                f"{100 * r[f'image_agreement_{key}']:.2f} % of {r['pairs']} pairs, "
                + ("same graph" if r[f"image_graph_isomorphic_{key}"] else "other graph")
                for key in ("default", "calibrated")
            )
            + " |"
        )
        for f in r["failures"]:
            print(f"    failed every try: {f}")
    (out / "explore_envs.json").write_text(json.dumps(rows, indent=1))
    print(f"wrote {out / 'explore_envs.json'}")


if __name__ == "__main__":
    main()
