"""Ships the skills `nsil demo` runs: copies an explored graph and the skills trained on it,
as acting-only checkpoints, with the task to solve, into a folder under
``python/nsil/data/`` (the demo's is ``nsil.main_job.ROBOT_DATA``).

    python benches/skills_end_to_end.py hanoi --demos 5 --episodes 30 --miss 0.015 \\
        --out bench-results/e2e
    python scripts/ship_demo_skills.py bench-results/e2e/hanoi \\
        --to python/nsil/data/hanoi-3x3-robot \\
        --goal "on disk1 disk2" --goal "on disk2 disk3" --goal "on disk3 peg3"

The source folder is what the end-to-end bench writes for one environment (``graph.json``,
``skills/``, ``results.json``), or one training of ``benches/evaluate_skills.py``
(``training-K/`` with ``skills/`` and ``evaluation/results.json``, the graph one folder up:
a held-out evaluation); the results are copied as ``measured.json``, so the shipped skills
carry the success rate they were measured at, and name the environment.

``--grounding`` ships a grounding of the domain learned from that graph too (``nsil demo
--zero-shot`` reads it); the one shipped was made with

    nsil learn python/nsil/data/hanoi-3x3-robot/graph.json -o dom
    nsil ground hanoi --graph python/nsil/data/hanoi-3x3-robot/graph.json --domain dom \
        --set peg_jitter=0.1 --per-node 6 --seed 3 -o grounding.pt --json grounding-check.json

and is checked here against the domain learned from the graph, as the demo learns it.
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("source", help="the bench's output folder for one environment")
    ap.add_argument("--to", required=True, help="the folder to ship into (replaced)")
    ap.add_argument("--goal", action="append", required=True, metavar="ATOM",
                    help='one atom of the goal, as the detector reads it ("on disk1 disk2")')
    ap.add_argument("--grounding", help="a grounding (nsil ground) to ship beside the skills")
    args = ap.parse_args()

    from nsil.graph import Graph
    from nsil.main_job import GROUNDING, goal_node
    from nsil.skills.library import SkillLibrary

    src, dst = Path(args.source), Path(args.to)
    held_out = (src / "evaluation" / "results.json").exists()
    results = src / "evaluation" / "results.json" if held_out else src / "results.json"
    measured = json.loads(results.read_text())
    if held_out:  # an nsil.evaluate file: the share of all tasks solved (its only kind)
        rows = {r["what"]: r for r in measured["summary"]}
        row = rows.get("tasks") or rows.get("random") or rows["tower"]
        measured["success_rate"] = row["solved"] / row["of"]
    goal = [atom.split() for atom in args.goal]
    graph_path = (src.parent if held_out else src) / "graph.json"
    graph = Graph.load(graph_path)
    if goal_node(graph, goal) is None:
        raise SystemExit(f"no explored state of {graph_path} is the goal {args.goal}")
    library = SkillLibrary.load(src / "skills", device="cpu")
    grounding = None
    if args.grounding:
        from nsil.asp import learn_domain
        from nsil.grounding import Grounding

        grounding = Grounding.load(args.grounding)
        grounding.check(learn_domain(graph, timeout=300))  # the domain the demo learns
    if dst.exists():
        shutil.rmtree(dst)
    dst.mkdir(parents=True)
    graph.save(dst / "graph.json")
    library.save(dst / "skills", for_acting=True)
    if grounding is not None:
        grounding.save(dst / GROUNDING)
    (dst / "measured.json").write_text(json.dumps(measured, indent=1) + "\n")
    (dst / "task.json").write_text(json.dumps({"env": measured["env"], "goal": goal}, indent=1))
    size = sum(f.stat().st_size for f in dst.rglob("*") if f.is_file())
    print(f"shipped {graph.num_nodes} states, {sum(len(s.steps) for s in library.skills.values())}"
          f" steps of {measured['env']} ({100 * measured['success_rate']:.0f} % measured) into "
          f"{dst} ({size / 1e6:.1f} MB)")


if __name__ == "__main__":
    main()
