"""The main job on its embedded default: from unmatched demonstration sessions of Towers of
Hanoi, rebuild the state graph, learn its PDDL domain, and plan a task with it.

The shipped graph ``data/hanoi-3x3-sessions.json`` holds two demonstration sessions of Hanoi
with 3 disks on 3 pegs whose snapshots were never matched across sessions (54 nodes for 27
states); each edge names the entities its move manipulated. Bisimulation, told only which
pictures are the start and the goal, merges the duplicates (checked node for node against
the exact state graph); clingo learns the domain from the minimal graph (verified by the
planner's induced graph); the planner then solves start -> goal with the learned domain and
the plan is validated.

Then the robot (:func:`run_robot`): the shipped explored graph of the simulated Hanoi scene
(``data/hanoi-3x3-robot/graph.json``, the 27 states found by the explorer) gives the learned
domain the executor plans with, and the shipped skills (``data/hanoi-3x3-robot/skills/``,
diffusion policies and termination conditions trained from five scripted MOVE
demonstrations by ``benches/evaluate_skills.py``, shipped by
``scripts/ship_demo_skills.py``; its held-out evaluation is ``measured.json``) move the
tower of three disks from the first peg to the third in robosuite (``task.json``).

And, asked for (:func:`run_zero_shot`, ``nsil demo --zero-shot``), a bigger tower (4x3 by
default) with the same 3x3 parts and the shipped grounding (``grounding.pt``): no state of
the bigger scene was explored or demonstrated.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Iterable, Sequence
from importlib import resources
from pathlib import Path
from typing import Any

from nsil.asp import learn_domain
from nsil.bisimulation import minimise
from nsil.examples import hanoi_graph
from nsil.graph import Graph
from nsil.isomorphism import isomorphism
from nsil.outputs import Outputs
from nsil.planning import plan, validate

__all__ = ["DEFAULT_GRAPH", "ROBOT_DATA", "run_demo", "run_robot", "run_zero_shot"]

DEFAULT_GRAPH = "hanoi-3x3-sessions.json"
ROBOT_DATA = "hanoi-3x3-robot"
GROUNDING = "grounding.pt"
"""In a shipped robot folder: the grounding of the domain learned from its graph."""
TASK = "task.json"
"""In a shipped robot folder: the environment and the goal, as the detector reads it
(``{"env": "stack", "goal": [["on", "cube1", "cube2"], ...]}``)."""


def default_graph_path() -> Path:
    """Path of the shipped example graph."""
    return Path(str(resources.files("nsil") / "data" / DEFAULT_GRAPH))


def robot_data_path() -> Path:
    """Folder of the shipped explored graph and skills."""
    return Path(str(resources.files("nsil") / "data" / ROBOT_DATA))


def goal_node(graph: Graph, atoms: Iterable[Sequence[str]]) -> str | None:
    """The explored state whose detector reading is exactly ``atoms`` (``[name, *args]``
    each), or None."""
    wanted = {tuple(a) for a in atoms}
    for n in graph.nodes:
        if {tuple(a) for a in graph.node_attrs(n).get("detected", [])} == wanted:
            return n
    return None


def check_folder(out_dir: str | Path) -> Path:
    """``out_dir`` as the demo's output folder: absent, empty, or an earlier demo's
    (``plan.txt`` or ``robot.json`` in it). Raises :class:`nsil.errors.OutputError`
    otherwise, before any work."""
    from nsil import outputs

    return outputs.check_folder(
        out_dir,
        lambda p: (p / "plan.txt").is_file() or (p / "robot.json").is_file(),
        "demo output folder",
    )


def run_robot(
    out_dir: str | Path = "nsil-demo",
    *,
    seed: int = 0,
    data: str | Path | None = None,
    on_operator: Callable[[Any], None] | None = None,
) -> dict[str, object]:
    """Solves the shipped task in the simulator with the shipped skills (``data``: a
    folder with ``graph.json``, ``skills/`` and ``task.json``; default the shipped one):
    learns the domain from the explored graph, plans from the scene's start to the goal,
    and runs each planned operator's learned steps (replanning when one misses). Writes the
    start and end pictures and ``robot.json`` under ``out_dir``."""
    from nsil.envs import make
    from nsil.errors import InputError
    from nsil.execution import Executor
    from nsil.skills.library import SkillLibrary

    root = Path(data) if data is not None else robot_data_path()
    out = check_folder(out_dir)
    task = json.loads((root / TASK).read_text())
    graph = Graph.load(root / "graph.json")
    t0 = time.perf_counter()
    learned = learn_domain(graph, timeout=300)
    learn_seconds = time.perf_counter() - t0
    library = SkillLibrary.load(root / "skills", device="cpu")
    start = next(n for n in graph.nodes if graph.node_attrs(n).get("init"))
    goal = goal_node(graph, task["goal"])
    if goal is None:
        raise InputError("no explored state matches the task's goal", path=str(root / TASK))
    env = make(task["env"], seed=seed)
    files = Outputs()
    try:
        env.reset(env.initial_config())
        files.put(out / "robot-start.png", env.snapshot(256))
        runner = Executor(env, learned, library, graph, seed=seed)
        episode = runner.solve(goal, start=start, on_operator=on_operator)
        files.put(out / "robot-end.png", env.snapshot(256))
    except BaseException:
        files.abort()
        raise
    finally:
        env.close()
    summary: dict[str, object] = {
        "env": task["env"],
        "graph": str(root / "graph.json"),
        "graph_nodes": graph.num_nodes,
        "graph_edges": graph.num_edges,
        "learn_seconds": learn_seconds,
        "start": start,
        "goal": goal,
        "success": episode.success,
        "moves": len(episode.operators),
        "moves_missed": sum(not op.success for op in episode.operators),
        "plans": episode.plans,
        "control_steps": sum(sum(op.steps) for op in episode.operators),
        "seconds": episode.seconds,
        "reason": episode.failed_step or episode.reason,
        "operators": [
            {"move": [op.label, *op.args], "steps": op.steps, "reached": op.reached,
             "expected": op.expected, "success": op.success}
            for op in episode.operators
        ],
    }  # fmt: skip
    with files:
        files.put(out / "robot.json", json.dumps(summary, indent=1) + "\n")
        files.commit()
    return summary


def run_zero_shot(
    out_dir: str | Path,
    disks: int = 4,
    pegs: int = 3,
    seed: int = 0,
    data: str | Path | None = None,
    on_operator: Callable[[Any], None] | None = None,
) -> dict[str, object]:
    """Moves a tower of ``disks`` disks over ``pegs`` pegs from the first peg to the last
    with what was learned on Hanoi 3x3 only: the domain learned from the shipped explored
    graph, the shipped skills and the shipped grounding (``grounding.pt``, fitted on scenes
    of that graph's states by ``nsil ground``). No state of the bigger scene was explored:
    start and goal are grounded from scenes, the plan covers every disk and peg, and each
    operator's effect is checked by grounding again (:func:`nsil.execution.solve`). Writes
    ``robot-DxP.json`` under ``out_dir``."""
    from nsil.execution import solve
    from nsil.grounding import Grounding
    from nsil.skills.library import SkillLibrary

    root = Path(data) if data is not None else robot_data_path()
    out = check_folder(out_dir)
    task = json.loads((root / TASK).read_text())
    graph = Graph.load(root / "graph.json")
    learned = learn_domain(graph, timeout=300)
    library = SkillLibrary.load(root / "skills", device="cpu")
    grounding = Grounding.load(root / GROUNDING)
    options = {"disks": disks, "pegs": pegs}
    result = solve(
        task["env"], learned, library, grounding, goal=f"tower:peg{pegs}", start="initial",
        env_options=options, seed=seed, on_operator=None if on_operator is None else (
            lambda _i, op: on_operator(op)),
    )  # fmt: skip
    solved = result.tasks[0]
    ops = solved.episode.operators
    summary: dict[str, object] = {
        "env": task["env"],
        "options": result.options,
        "seed": seed,
        **solved.to_json(),
        "moves": len(ops),
        "moves_missed": sum(not op.success for op in ops),
        "control_steps": sum(sum(op.steps) for op in ops),
    }
    with Outputs() as files:
        files.put(out / f"robot-{disks}x{pegs}.json", json.dumps(summary, indent=1) + "\n")
        files.commit()
    return summary


def run_demo(out_dir: str | Path = "nsil-demo") -> dict[str, object]:
    """Runs the demo, writes its outputs under ``out_dir`` (all at the end, or none) and
    returns a summary."""
    out = check_folder(out_dir)
    src = default_graph_path()
    graph = Graph.load(src)
    t0 = time.perf_counter()
    m = minimise(graph, initial="role")
    seconds = time.perf_counter() - t0
    reference = hanoi_graph(3, 3)
    mapping = isomorphism(m.graph, reference)
    # Node ids are "session:state": every class must hold the copies of exactly one state.
    pure = all(len({n.split(":", 1)[1] for n in ms}) == 1 for ms in m.members().values())

    # Learn the domain from the minimal graph, then plan from the start to the goal picture.
    # Classes keep their members' role (the initial partition), on the quotient's nodes.
    role = {c: m.graph.node_attrs(c).get("role") for c in m.graph.nodes}
    start = next(c for c, r in role.items() if r == "start")
    goal = next(c for c, r in role.items() if r == "goal")
    t1 = time.perf_counter()
    learned = learn_domain(m.graph, timeout=300)
    learn_seconds = time.perf_counter() - t1
    problem = learned.problem_pddl(0, init_node=start, goal_node=goal)
    p = plan(learned.domain_pddl, problem)
    with Outputs() as files:
        files.put(out / "hanoi-3x3-minimal.json", m.graph.to_json())
        files.put(out / "hanoi-3x3-minimal.dot", m.graph.to_dot())
        files.put(out / "classes.json", json.dumps(m.classes, indent=1) + "\n")
        learned.save(out / "learned", outputs=files)
        files.put(out / "learned" / "task.pddl", problem)
        files.put(out / "plan.txt", p.to_ipc())
        files.commit()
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
