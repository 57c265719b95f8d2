"""The nsil console script, run as a user would run it."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from nsil import Graph, isomorphic
from nsil.examples import hanoi_graph, hanoi_sessions

NSIL = shutil.which("nsil")


def run(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    assert NSIL is not None, "the nsil console script is not installed"
    return subprocess.run([NSIL, *args], capture_output=True, text=True, cwd=cwd)


def test_help_and_version() -> None:
    r = run("--help")
    assert r.returncode == 0 and "demo" in r.stdout and "graph" in r.stdout
    r = run("--version")
    assert r.returncode == 0 and r.stdout.startswith("nsil ")
    r = run("graph", "--help")
    assert r.returncode == 0 and "minimise" in r.stdout


def test_graph_minimise(tmp_path: Path) -> None:
    src = tmp_path / "sessions.json"
    hanoi_sessions(3, 3, sessions=2, seed=3).save(src)
    out, dot, classes = tmp_path / "min.json", tmp_path / "min.dot", tmp_path / "classes.json"
    r = run("graph", "minimise", str(src), "-o", str(out), "--initial", "role",
            "--dot", str(dot), "--classes", str(classes))
    assert r.returncode == 0, r.stderr
    assert "54 nodes, 156 edges" in r.stdout
    assert "27 classes, 78 edges (27 nodes merged)" in r.stdout
    assert isomorphic(Graph.load(out), hanoi_graph(3, 3))
    assert dot.read_text().count("->") == 78
    assert len(json.loads(classes.read_text())) == 54


def test_graph_info_dot_and_iso(tmp_path: Path) -> None:
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    hanoi_graph(3, 3).save(a)
    hanoi_graph(2, 3).save(b)
    r = run("graph", "info", str(a))
    assert r.returncode == 0 and "27 nodes, 78 edges" in r.stdout and "MOVE: 78 edges" in r.stdout
    r = run("graph", "dot", str(a))
    assert r.returncode == 0 and r.stdout.count("->") == 78
    assert run("graph", "iso", str(a), str(a)).returncode == 0
    r = run("graph", "iso", str(a), str(b))
    assert r.returncode == 1 and "not isomorphic" in r.stdout


def test_malformed_input_gives_a_clear_error(tmp_path: Path) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "nsil-graph", "version": 1,\n "nodes": [{"id": "a"}, {"id": "a"}]}')
    r = run("graph", "minimise", str(bad), "-o", str(tmp_path / "x.json"))
    assert r.returncode == 2
    expected = f'nsil: error: {bad}:2:32: duplicate node id "a" (first defined at line 2)'
    assert r.stderr.strip() == expected
    assert "Traceback" not in r.stderr
    r = run("graph", "info", str(tmp_path / "missing.json"))
    assert r.returncode == 2 and "missing.json" in r.stderr


@pytest.mark.slow
def test_demo_takes_a_seed_for_its_robot_half(tmp_path: Path) -> None:
    r = run("demo", "--seed", "-1", "-o", str(tmp_path / "out"))
    assert r.returncode == 2 and "argument --seed: must be from 0" in r.stderr
    assert not (tmp_path / "out").exists()  # refused before any work


def test_demo_runs_the_main_job(tmp_path: Path) -> None:
    r = run("demo", "-o", str(tmp_path / "out"))
    assert r.returncode == 0, r.stderr
    assert "27 classes, 78 edges" in r.stdout
    assert "isomorphic to the Hanoi 3x3 state graph: True" in r.stdout
    assert "start -> goal: 7 moves (optimal: 7), valid: True" in r.stdout
    assert isomorphic(Graph.load(tmp_path / "out" / "hanoi-3x3-minimal.json"), hanoi_graph(3, 3))
    assert (tmp_path / "out" / "learned" / "domain.pddl").exists()
    plan_lines = (tmp_path / "out" / "plan.txt").read_text().splitlines()
    assert sum(line.startswith("(move disk") for line in plan_lines) == 7
    # The robot half: the shipped skills build the tower in the simulator, the optimal
    # 7 moves of the one plan, each reaching the state it should.
    robot = json.loads((tmp_path / "out" / "robot.json").read_text())
    assert [op["move"] for op in robot["operators"]] == [
        ["MOVE", "disk1", "disk2", "peg3"],
        ["MOVE", "disk2", "disk3", "peg2"],
        ["MOVE", "disk1", "peg3", "disk2"],
        ["MOVE", "disk3", "peg1", "peg3"],
        ["MOVE", "disk1", "disk2", "peg1"],
        ["MOVE", "disk2", "peg2", "disk3"],
        ["MOVE", "disk1", "peg1", "disk2"],
    ]
    assert all(op["reached"] == op["expected"] and op["success"] for op in robot["operators"])
    assert robot["operators"][-1]["reached"] == robot["goal"] != robot["start"]
    assert (robot["success"], robot["moves"], robot["moves_missed"], robot["plans"]) == (
        True, 7, 0, 1,
    )  # fmt: skip
    assert robot["control_steps"] == sum(sum(op["steps"]) for op in robot["operators"])
    printed = [ln for ln in r.stdout.splitlines() if ln.startswith("  move ")]
    assert [re.findall(r"MOVE\(.*?\)", ln) for ln in printed] == [
        [f"MOVE({', '.join(op['move'][1:])})"] for op in robot["operators"]
    ]
    assert all(ln.endswith(": ok") for ln in printed)
    assert "solved     True: 7 moves (0 missed), 1 plan(s)" in r.stdout
    assert (tmp_path / "out" / "robot-end.png").read_bytes().startswith(b"\x89PNG")
    r = run("demo", "-o", str(tmp_path / "plan-only"), "--no-robot")
    assert r.returncode == 0 and "the robot" not in r.stdout
    assert (tmp_path / "plan-only" / "plan.txt").exists()
    assert not (tmp_path / "plan-only" / "robot.json").exists()


def test_demo_zero_shot_stage_poses_its_tower_from_scenes(tmp_path: Path) -> None:
    from nsil.main_job import run_zero_shot

    for size, why in (("9x3", "disks"), ("4x9", "pegs"), ("four", "DISKSxPEGS")):
        r = run("demo", "-o", str(tmp_path / "bad"), "--zero-shot", size)
        assert r.returncode == 2 and why in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "bad").exists()
    # The stage's own function on a scene the shipped graph never had (2 disks): the
    # shipped grounding fits the domain learned at run time, start and goal are grounded,
    # and the optimal plan of 3 moves is acted.
    r2 = run_zero_shot(tmp_path / "out", disks=2, pegs=3, seed=0)
    saved = json.loads((tmp_path / "out" / "robot-2x3.json").read_text())
    assert saved == json.loads(json.dumps(r2))
    assert saved["options"]["disks"] == 2 and saved["lengths"][0] == 3
    assert saved["success"], saved["reason"]


def test_plan_and_validate_commands(tmp_path: Path) -> None:
    from nsil import _core

    d, p, out = tmp_path / "domain.pddl", tmp_path / "p.pddl", tmp_path / "plan.txt"
    domain, problem = _core.benchmark_task("hanoi", 4)
    d.write_text(domain)
    p.write_text(problem)
    r = run("plan", str(d), str(p), "-o", str(out))
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert len([ln for ln in lines if ln.startswith("(")]) == 15
    assert "15 steps by ehc" in r.stdout
    r = run("plan", str(d), str(p), "--search", "optimal")
    assert r.returncode == 0 and "15 steps by astar" in r.stdout, r.stderr
    r = run("plan", str(d), str(p), "--search", "optimal", "--heuristic", "add")
    assert r.returncode == 2 and "admissible" in r.stderr
    r = run("validate", str(d), str(p), str(out))
    assert r.returncode == 0 and "in 15 steps" in r.stdout
    out.write_text("(move d1 peg1 peg3)\n")
    r = run("validate", str(d), str(p), str(out))
    assert r.returncode == 1 and "invalid plan: step 1" in r.stderr
    p.write_text(problem.replace("(:goal (and", "(:goal (and (on d4 d1)"))
    r = run("plan", str(d), str(p))
    assert r.returncode == 1 and r.stderr.startswith("nsil: error: no plan: unsolvable")
    p.write_text(problem.replace("(:init", "(:init (on d1"))
    r = run("plan", str(d), str(p))
    assert r.returncode == 2 and f"{p}:" in r.stderr
