"""Ships the skills `nsil demo` runs: copies an explored stack (3 cubes) graph and the
skills trained on it, as acting-only checkpoints, into ``python/nsil/data/stack-3-robot/``.

    python benches/skills_end_to_end.py stack --demos 5 --episodes 30 --miss 0.015 \
        --out bench-results/e2e
    python scripts/ship_demo_skills.py bench-results/e2e/stack

The source folder is what the end-to-end bench writes for one environment (``graph.json``,
``skills/``); its ``results.json``, when present, is copied too, so the shipped skills
carry the success rate they were measured at.
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("source", help="the bench's output folder for stack (graph.json, skills/)")
    ap.add_argument(
        "--to",
        default=str(Path(__file__).resolve().parents[1] / "python/nsil/data/stack-3-robot"),
    )
    args = ap.parse_args()

    from nsil.graph import Graph
    from nsil.skills.library import SkillLibrary

    src, dst = Path(args.source), Path(args.to)
    graph = Graph.load(src / "graph.json")
    library = SkillLibrary.load(src / "skills", device="cpu")
    if dst.exists():
        shutil.rmtree(dst)
    dst.mkdir(parents=True)
    graph.save(dst / "graph.json")
    library.save(dst / "skills", for_acting=True)
    if (src / "results.json").exists():
        shutil.copy(src / "results.json", dst / "measured.json")
    size = sum(f.stat().st_size for f in dst.rglob("*") if f.is_file())
    print(f"shipped {graph.num_nodes} states, {sum(len(s.steps) for s in library.skills.values())}"
          f" steps into {dst} ({size / 1e6:.1f} MB)")


if __name__ == "__main__":
    main()
