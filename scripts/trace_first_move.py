"""Traces the first MOVE of the Hanoi tower transfer with the shipped skills (issue 17's
diagnosis): for each policy-noise seed, whether the move reached its state, each action
step's length, and the hand's offset from the moved disk after each step.

    python scripts/trace_first_move.py --jitter 0 --seeds 8

The layout is fixed (``--layout``): only the policies' sampling noise changes between rows.
``--skills`` traces other skills than the shipped ones (a folder of
``benches/evaluate_skills.py``: ``--skills bench-results/evaluate/hanoi/training-1/skills``,
with ``graph.json`` two folders up).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jitter", type=float, default=0.0, help="peg_jitter (m)")
    ap.add_argument("--seeds", type=int, default=8, help="policy-noise seeds 0..N-1")
    ap.add_argument("--layout", type=int, default=1, help="seed of the layout")
    ap.add_argument("--skills", default=None, help="skills folder (default: the shipped ones)")
    args = ap.parse_args()

    import torch

    torch.set_num_threads(1)
    from nsil.asp import learn_domain
    from nsil.envs import make
    from nsil.execution import Executor
    from nsil.graph import Graph
    from nsil.main_job import goal_node, robot_data_path
    from nsil.planning import plan
    from nsil.skills.library import SkillLibrary

    root = robot_data_path()
    task = json.loads((root / "task.json").read_text())
    skills = Path(args.skills) if args.skills else root / "skills"
    graph = Graph.load(skills.parent.parent / "graph.json" if args.skills else root / "graph.json")
    learned = learn_domain(graph, timeout=300)
    library = SkillLibrary.load(skills, device="cpu")
    start = next(n for n in graph.nodes if graph.node_attrs(n).get("init"))
    goal = goal_node(graph, task["goal"])
    assert goal is not None
    first = plan(learned.domain_pddl, learned.problem_pddl(0, init_node=start, goal_node=goal))[0]
    env = make("hanoi", seed=0, peg_jitter=args.jitter)
    disk = f"{first.args[0]}_pos"

    def offset() -> list[float]:
        obs = env.observation()
        return [round(float(x), 4) for x in obs["eef_pos"] - obs[disk]]

    solved = 0
    for seed in range(args.seeds):
        env.rng = np.random.default_rng(1000 * args.layout)
        env.reset(env.initial_config())
        runner = Executor(env, learned, library, graph, seed=seed, probe=offset)
        t0 = time.monotonic()
        op = runner.run_operator(first.name, tuple(first.args))
        ok = runner.where() == runner.next[(start, first.name.lower(), tuple(first.args))]
        solved += ok
        print(
            f"seed {seed}: {'ok  ' if ok else 'MISS'} steps {op.steps} in "
            f"{time.monotonic() - t0:.1f} s; hand - {first.args[0]} after the across "
            f"{op.probes[0]}, the descent {op.probes[1]}, the grasp {op.probes[2]}",
            flush=True,
        )
    print(f"{first.name}({', '.join(first.args)}) reached its state {solved}/{args.seeds}")


if __name__ == "__main__":
    main()
