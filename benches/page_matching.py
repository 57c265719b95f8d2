"""Building a graph through the matching page (issue 23), where pixel counting fails.

Records the environment's exploration (the detector deciding, every demonstration kept),
then runs the real command ``nsil explore --from-dataset X.zarr --matcher page`` on it and
answers the page over HTTP with a stand-in person (:class:`nsil.web.person.Person`, who
knows what the detector read in each picture). Reports the questions asked, where the
page's ranking put the right state (first; among the four shown), the time, and whether
the graph equals the detector's; the image matcher's graph of the same recording beside it.

    python benches/page_matching.py kitchen --out bench-results/page-matching
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import time
from pathlib import Path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("env", nargs="?", default="kitchen")
    ap.add_argument("--out", default="bench-results/page-matching")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()

    from nsil._atomic import write_text
    from nsil.datasets import Dataset
    from nsil.envs import make
    from nsil.explore import DetectorMatcher, ImageMatcher, explore, graph_from_dataset
    from nsil.web.person import Person, detector_truth, transitions

    out = Path(args.out) / args.env
    out.mkdir(parents=True, exist_ok=True)
    data_path = out / "demos.zarr"
    if not data_path.exists():
        env = make(args.env, seed=args.seed)
        try:
            t0 = time.monotonic()
            ex = explore(env, DetectorMatcher(), seed=args.seed,
                         dataset=Dataset(data_path, env=env.name, mode="a"))
            print(f"explored {args.env}: {ex.graph.num_nodes} states, {ex.demos} "
                  f"demonstrations in {time.monotonic() - t0:.0f} s", flush=True)
        finally:
            env.close()
    data = Dataset(data_path)
    truth = detector_truth(data)

    detector = graph_from_dataset(data, DetectorMatcher()).graph
    image = graph_from_dataset(data, ImageMatcher()).graph
    graph = out / "graph.json"
    for stale in (graph, out / "graph-matching.json"):
        stale.unlink(missing_ok=True)  # this bench's own outputs: measured afresh
    cmd = [sys.executable, "-m", "nsil", "explore", "--from-dataset", str(data_path),
           "--matcher", "page", "--port", "0", "-o", str(graph)]
    t0 = time.monotonic()
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        assert p.stdout is not None
        line = p.stdout.readline()
        found = re.search(r"http://\S+/", line)
        if not found:
            raise SystemExit(f"the command printed no address: {line}{p.communicate()[0]}")
        person = Person(found.group(0), truth)
        person.answer_until()
        rest = p.communicate(timeout=120)[0]
    finally:
        if p.poll() is None:  # this bench failed: its command would wait for answers
            p.kill()
            p.wait()
    seconds = time.monotonic() - t0
    if p.returncode != 0:
        raise SystemExit(f"nsil explore failed: {line}{rest}")
    from nsil.graph import Graph

    built = Graph.load(graph)
    known = [r for r in person.ranks if r is not None]
    result = {
        "env": args.env, "seed": args.seed, "episodes": len(data),
        "questions": person.answered, "new_states": person.ranks.count(None),
        "right_state_first": sum(r == 0 for r in known),
        "right_state_shown": sum(r < 4 for r in known), "of_known": len(known),
        "seconds": round(seconds, 1),
        "page_graph": [built.num_nodes, built.num_edges],
        "page_equals_detector": transitions(built) == transitions(detector),
        "detector_graph": [detector.num_nodes, detector.num_edges],
        "image_graph": [image.num_nodes, image.num_edges],
        "image_equals_detector": transitions(image) == transitions(detector),
    }
    write_text(out / "results.json", json.dumps(result, indent=1) + "\n")
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
