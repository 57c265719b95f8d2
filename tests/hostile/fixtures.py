"""The input files the hostile cases read: valid PDDL, plans, graphs and learned domains
to damage, nasty planning tasks and big graphs. Built once per run into one folder (the
cases only read it; the runner checks that it stays unchanged)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

LIGHT_STAMP = ".light-complete"
HEAVY_STAMP = ".heavy-complete"
NAMES = "names.json"
"""Placeholders for the cases' arguments (``{START}``: the robot graph's start node)."""

HANOI_PLAN = """\
(move disk1 disk2 peg3)
(move disk2 disk3 peg2)
(move disk1 peg3 disk2)
(move disk3 peg1 peg3)
(move disk1 disk2 peg1)
(move disk2 peg2 disk3)
(move disk1 peg1 disk2)
"""
"""The optimal plan of ``reference.hanoi(3, 3)`` (fallback if the planner is broken)."""


def chain_task(n: int) -> tuple[str, str]:
    """A walk along a chain of ``n`` places: ``n`` objects, ``n - 1`` links, goal the end
    (grounding tries ``n * n`` bindings of ``go``)."""
    domain = """(define (domain chain)
 (:requirements :strips)
 (:predicates (at ?x) (link ?x ?y) (visited ?x))
 (:action go :parameters (?from ?to)
  :precondition (and (at ?from) (link ?from ?to))
  :effect (and (at ?to) (visited ?to) (not (at ?from)))))
"""
    objects = " ".join(f"o{i}" for i in range(n))
    links = " ".join(f"(link o{i} o{i + 1})" for i in range(n - 1))
    problem = (
        f"(define (problem chain-{n}) (:domain chain)\n (:objects {objects})\n"
        f" (:init (at o0) {links})\n (:goal (visited o{n - 1})))\n"
    )
    return domain, problem


def clique_task(n: int) -> tuple[str, str]:
    """Moves between any two of ``n`` places, no static constraint: ``n * n`` ground
    operators, and a goal needing every place visited."""
    domain = """(define (domain clique)
 (:requirements :strips)
 (:predicates (at ?x) (visited ?x))
 (:action go :parameters (?from ?to)
  :precondition (and (at ?from))
  :effect (and (at ?to) (visited ?to) (not (at ?from)))))
"""
    objects = " ".join(f"o{i}" for i in range(n))
    goal = " ".join(f"(visited o{i})" for i in range(n))
    problem = (
        f"(define (problem clique-{n}) (:domain clique)\n (:objects {objects})\n"
        f" (:init (at o0))\n (:goal (and {goal})))\n"
    )
    return domain, problem


def nine_task(n: int) -> tuple[str, str]:
    """An action with 9 free parameters over ``n`` objects whose last precondition never
    holds: ``n ** 9`` bindings, all rejected, so nothing is ever found."""
    params = " ".join(f"?x{i}" for i in range(9))
    pre = " ".join(f"(p ?x{i})" for i in range(9)) + " (q ?x8)"
    domain = f"""(define (domain nine)
 (:requirements :strips)
 (:predicates (p ?x) (q ?x) (done))
 (:action big :parameters ({params})
  :precondition (and {pre})
  :effect (done)))
"""
    objects = " ".join(f"o{i}" for i in range(n))
    init = " ".join(f"(p o{i})" for i in range(n))
    problem = (
        f"(define (problem nine-{n}) (:domain nine)\n (:objects {objects})\n"
        f" (:init {init})\n (:goal (done)))\n"
    )
    return domain, problem


def many_objects_problem(n: int) -> str:
    """A Hanoi 3x3 problem that also declares ``n`` unused objects (a big file to parse)."""
    from nsil import reference

    _, problem = reference.hanoi(3, 3)
    extra = " ".join(f"junk{i}" for i in range(n))
    return problem.replace("(:objects", f"(:objects {extra}", 1)


def cycle(n: int, prefix: str, *, reverse: bool = False, parts: int = 1) -> Any:
    """``parts`` directed cycles of ``n // parts`` nodes each, one label (node ids
    ``prefix0``...; ``reverse`` lists the nodes backwards)."""
    from nsil import Graph

    g = Graph()
    ids = [f"{prefix}{i}" for i in range(n)]
    for i in reversed(range(n)) if reverse else range(n):
        g.add_node(ids[i])
    size = n // parts
    for p in range(parts):
        for k in range(size):
            g.add_edge(ids[p * size + k], ids[p * size + (k + 1) % size], "NEXT")
    return g


def _write(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")


def _save_learned(learned: Any, folder: Path) -> None:
    """What ``nsil learn`` writes, written here without the CLI's output machinery."""
    folder.mkdir(parents=True, exist_ok=True)
    _write(folder / "domain.pddl", learned.domain_pddl)
    for i in range(len(learned.instances)):
        _write(folder / f"problem-{i}.pddl", learned.problem_pddl(i))
    _write(folder / "learned.json", json.dumps(learned.to_json(), indent=1) + "\n")


def build_light(root: Path) -> None:
    """Inputs that need neither robosuite nor torch (clingo for two small domains)."""
    if (root / LIGHT_STAMP).exists():
        return
    import nsil
    from nsil import reference
    from nsil.examples import hanoi_sessions

    root.mkdir(parents=True, exist_ok=True)
    domain, problem = reference.hanoi(3, 3)
    _write(root / "hanoi.d.pddl", domain)
    _write(root / "hanoi.p.pddl", problem)
    try:
        text = "".join(f"{a}\n" for a in nsil.plan(domain, problem))
    except Exception:
        text = HANOI_PLAN
    _write(root / "hanoi.plan", text)
    unsolvable = problem.replace("(:goal (and", "(:goal (and (on peg1 disk1)", 1)
    _write(root / "unsolvable.p.pddl", unsolvable)
    big_d, big_p = reference.hanoi(20, 3)
    _write(root / "hanoi20.d.pddl", big_d)
    _write(root / "hanoi20.p.pddl", big_p)
    for name, (d, p) in {
        "chain3000": chain_task(3000),
        "clique1000": clique_task(1000),
        "nine12": nine_task(12),
        "nine20": nine_task(20),
    }.items():
        _write(root / f"{name}.d.pddl", d)
        _write(root / f"{name}.p.pddl", p)
    _write(root / "objects200k.p.pddl", many_objects_problem(200_000))

    graphs = {
        "hanoi23": reference.anonymous_graph(reference.hanoi(2, 3)),
        "hanoi33-nohints": reference.anonymous_graph(reference.hanoi(3, 3), hints=False),
        "gripper1": reference.anonymous_graph(reference.gripper(1)),
        "sessions23": hanoi_sessions(2, 3, sessions=2, seed=1),
    }
    for name, g in graphs.items():
        g.save(root / f"{name}.json")
    noedges = nsil.Graph()
    noedges.add_node("a")
    noedges.add_node("b")
    noedges.save(root / "noedges.json")
    push = nsil.Graph.from_json(
        (root / "hanoi23.json").read_text(encoding="utf-8").replace('"MOVE"', '"PUSH"')
    )
    push.save(root / "push23.json")
    cycle(100_000, "a").save(root / "cycle-a.json")
    cycle(100_000, "b", reverse=True).save(root / "cycle-b.json")
    cycle(100_000, "c", parts=2).save(root / "twocycles.json")

    from nsil.asp import learn_domain

    h23 = graphs["hanoi23"]
    _save_learned(learn_domain(h23, timeout=120), root / "learned-hanoi23")
    _save_learned(learn_domain([h23, h23], timeout=120), root / "learned-twice")

    from nsil.datasets import Dataset

    Dataset(root / "empty.zarr", env="hanoi", mode="a")
    _write(root / NAMES, json.dumps({}) + "\n")
    (root / LIGHT_STAMP).write_text("")


def robot_data() -> Path:
    """The shipped robot example (graph.json, skills/, task.json)."""
    import nsil

    return Path(nsil.__file__).parent / "data" / "hanoi-3x3-robot"


def build_heavy(root: Path, log: Any = print) -> None:
    """Inputs for the robosuite and torch commands: one recorded Hanoi demonstration, the
    domain learned from the shipped robot graph and one lacking its skill."""
    build_light(root)
    if (root / HEAVY_STAMP).exists():
        return
    from nsil import Graph
    from nsil.asp import learn_domain

    data = robot_data()
    graph = Graph.load(data / "graph.json")
    shutil.copy(data / "graph.json", root / "robot-graph.json")
    _save_learned(learn_domain(graph, timeout=300), root / "learned-robot")
    push = learn_domain(Graph.load(root / "push23.json"), timeout=120)
    _save_learned(push, root / "learned-push")
    start = next(n for n in graph.nodes if graph.node_attrs(n).get("init"))
    task = json.loads((data / "task.json").read_text())
    wanted = {tuple(a) for a in task["goal"]}
    goal = next(n for n in graph.nodes
                if {tuple(a) for a in graph.node_attrs(n).get("detected", [])} == wanted)
    names = json.loads((root / NAMES).read_text())
    names.update({"START": start, "GOAL": goal, "SKILLS": str(data / "skills")})
    _write(root / NAMES, json.dumps(names) + "\n")
    ds = root / "ds.zarr"
    if not ds.exists():
        log("fixtures: recording one Hanoi demonstration (about a minute)")
        env = dict(os.environ, OMP_NUM_THREADS="1")
        r = subprocess.run(
            [sys.executable, "-m", "nsil", "demos", "hanoi", "-n", "1", "-o", str(ds)],
            capture_output=True, text=True, env=env, cwd=root, timeout=600,
        )
        if r.returncode != 0:
            shutil.rmtree(ds, ignore_errors=True)
            raise RuntimeError(f"nsil demos failed: {r.stderr.strip()[-2000:]}")
    (root / HEAVY_STAMP).write_text("")


def names(root: Path) -> dict[str, str]:
    """The placeholders the fixtures define, plus ``F`` (the fixtures folder)."""
    path = root / NAMES
    out: dict[str, str] = json.loads(path.read_text()) if path.exists() else {}
    out["F"] = str(root)
    return out
