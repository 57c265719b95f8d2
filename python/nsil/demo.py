"""The main job on its embedded default: from unmatched demonstration sessions of Towers of
Hanoi, rebuild the state graph, learn its PDDL domain, and plan a task with it.

The shipped graph ``data/hanoi-3x3-sessions.json`` holds two demonstration sessions of Hanoi
with 3 disks on 3 pegs whose snapshots were never matched across sessions (54 nodes for 27
states); each edge names the entities its move manipulated. Bisimulation, told only which
pictures are the start and the goal, merges the duplicates (checked node for node against
the exact state graph); clingo learns the domain from the minimal graph (verified by the
planner's induced graph); the planner then solves start -> goal with the learned domain and
the plan is validated. Policies and the robot join in later releases.
"""

from __future__ import annotations

import json
import time
from importlib import resources
from pathlib import Path

from nsil._atomic import write_text
from nsil.asp import learn_domain
from nsil.bisimulation import minimise
from nsil.examples import hanoi
from nsil.graph import Graph
from nsil.isomorphism import isomorphism
from nsil.planning import plan, validate

__all__ = ["DEFAULT_GRAPH", "run_demo"]

DEFAULT_GRAPH = "hanoi-3x3-sessions.json"


def default_graph_path() -> Path:
    """Path of the shipped example graph."""
    return Path(str(resources.files("nsil") / "data" / DEFAULT_GRAPH))


def run_demo(out_dir: str | Path = "nsil-demo") -> dict[str, object]:
    """Runs the demo, writes its outputs under ``out_dir`` and returns a summary."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    src = default_graph_path()
    graph = Graph.load(src)
    t0 = time.perf_counter()
    m = minimise(graph, initial="role")
    seconds = time.perf_counter() - t0
    reference = hanoi(3, 3)
    mapping = isomorphism(m.graph, reference)
    # Node ids are "session:state": every class must hold the copies of exactly one state.
    pure = all(len({n.split(":", 1)[1] for n in ms}) == 1 for ms in m.members().values())
    m.graph.save(out / "hanoi-3x3-minimal.json")
    m.graph.save_dot(out / "hanoi-3x3-minimal.dot")
    write_text(out / "classes.json", json.dumps(m.classes, indent=1) + "\n")

    # Learn the domain from the minimal graph, then plan from the start to the goal picture.
    # Classes keep their members' role (the initial partition), on the quotient's nodes.
    role = {c: m.graph.node_attrs(c).get("role") for c in m.graph.nodes}
    start = next(c for c, r in role.items() if r == "start")
    goal = next(c for c, r in role.items() if r == "goal")
    t1 = time.perf_counter()
    learned = learn_domain(m.graph, timeout=300)
    learn_seconds = time.perf_counter() - t1
    learned.save(out / "learned")
    problem = learned.problem_pddl(0, init_node=start, goal_node=goal)
    write_text(out / "learned" / "task.pddl", problem)
    p = plan(learned.domain_pddl, problem)
    p.save(out / "plan.txt")
    valid = validate(learned.domain_pddl, problem, p) == len(p)
    return {
        "input": str(src),
        "input_nodes": graph.num_nodes,
        "input_edges": graph.num_edges,
        "classes": m.num_classes,
        "quotient_edges": m.graph.num_edges,
        "seconds": seconds,
        "isomorphic_to_hanoi_3x3": mapping is not None,
        "classes_are_states": pure,
        "learn_seconds": learn_seconds,
        "predicates": len(learned.predicates),
        "actions": ", ".join(f"{a.label}/{a.arity}" for a in learned.actions),
        "proven_optimal": learned.stats.proven_optimal,
        "plan_length": len(p),
        "plan_valid": valid,
        "out_dir": str(out),
    }
