"""Hostile input at the Rust boundary: time limits that hold for the whole call, Ctrl-C that
stops long calls, panics that print nothing, plan text read in full, paths told from text.

Time bounds here are generous on purpose (a limit of 1 s must return "before 10 s"): the
promise that limits hold within a second is measured by a script, not asserted by tests.
"""

from __future__ import annotations

import math
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import nsil
from nsil import _core, errors
from nsil.graph import Graph
from nsil.isomorphism import isomorphic, isomorphism
from test_boundary import needs_hooks


def nasty_task(params: int = 9, objects: int = 30, reject: bool = True) -> tuple[str, str]:
    """A task whose grounding visits ``objects ** (params - 1)`` bindings: one action with
    ``params`` parameters, only the first constrained by a precondition; with ``reject``, an
    equality rejects all but one binding in ``objects`` (nothing is kept, so a deadline
    checked only when bindings are kept never fires)."""
    variables = " ".join(f"?v{i}" for i in range(params))
    eq = f"(= ?v{params - 1} ?v0)" if reject else ""
    domain = (
        "(define (domain nasty) (:requirements :strips :equality) (:predicates (p ?x) (q ?x))"
        f" (:action a :parameters ({variables}) :precondition (and (p ?v0) {eq})"
        " :effect (q ?v0)))"
    )
    names = " ".join(f"o{i}" for i in range(objects))
    problem = (
        f"(define (problem n) (:domain nasty) (:objects {names}) (:init (p o0)) (:goal (q o1)))"
    )
    return domain, problem


def cycle(n: int, shift: int = 0) -> Graph:
    return Graph.from_edges([(f"v{(i + shift) % n}", f"v{(i + shift + 1) % n}", "A")
                             for i in range(n)])


def two_cycles(k: int) -> Graph:
    return Graph.from_edges([(f"v{i}", f"v{i + 1 - k if i % k == k - 1 else i + 1}", "A")
                             for i in range(2 * k)])


def run_python(code: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=timeout)


# Panics


@needs_hooks
@pytest.mark.parametrize("in_worker", [False, True])
def test_a_panic_prints_nothing_and_names_its_place(in_worker: bool) -> None:
    out = run_python(
        "from nsil import _core, errors\n"
        "try:\n"
        f"    _core._panic_for_test({in_worker})\n"
        "except errors.InternalError as e:\n"
        "    print(e)\n"
    )
    assert out.returncode == 0, out.stderr
    assert out.stderr == ""  # the default hook would print the message and a backtrace
    assert "deliberate panic" in out.stdout and "test_hooks.rs:" in out.stdout, out.stdout


# Timeout values


@pytest.mark.parametrize("timeout", [1e300, math.inf, 10**400, 2**64])
def test_huge_timeouts_are_no_limit(timeout: float) -> None:
    d, p = _core.benchmark_task("hanoi", 3)
    assert len(nsil.plan(d, p, timeout=timeout)) == 7
    assert len(nsil.state_graph(d, p, timeout=timeout)) == 27
    assert isomorphic(cycle(5), cycle(5, 2), timeout=timeout)


@pytest.mark.parametrize("timeout", [math.nan, -1.0, -(10**400)])
def test_nan_and_negative_timeouts_are_bad_input(timeout: float) -> None:
    d, p = _core.benchmark_task("hanoi", 2)
    for call in (lambda: nsil.plan(d, p, timeout=timeout),
                 lambda: nsil.state_graph(d, p, timeout=timeout),
                 lambda: isomorphism(cycle(3), cycle(3), timeout=timeout)):
        with pytest.raises(errors.InputError, match="non-negative number of seconds") as info:
            call()
        assert isinstance(info.value, ValueError)


@pytest.mark.parametrize("timeout", ["3", True, [1]])
def test_timeouts_of_the_wrong_type_are_type_errors(timeout: object) -> None:
    d, p = _core.benchmark_task("hanoi", 2)
    with pytest.raises(errors.InputTypeError, match="timeout must be a number") as info:
        nsil.plan(d, p, timeout=timeout)  # type: ignore[arg-type]
    assert isinstance(info.value, TypeError)
    with pytest.raises(errors.InputTypeError):
        isomorphic(cycle(3), "not a graph")  # type: ignore[arg-type]
    with pytest.raises(errors.InputTypeError):
        nsil.state_graph(d, p, max_states=2.5)  # type: ignore[arg-type]


# Time limits that hold


@pytest.mark.parametrize("reject", [True, False])
def test_grounding_nine_free_parameters_stops_at_the_limit(reject: bool) -> None:
    d, p = nasty_task(reject=reject)
    start = time.monotonic()
    with pytest.raises(errors.PlanningTimeout) as info:
        nsil.plan(d, p, timeout=1)
    assert time.monotonic() - start < 10
    assert info.value.stage == "grounding" and info.value.seconds == 1
    assert isinstance(info.value, errors.TimeLimitExceeded)
    start = time.monotonic()
    with pytest.raises(errors.PlanningTimeout):
        nsil.state_graph(d, p, timeout=1)
    assert time.monotonic() - start < 10


def test_thousands_of_objects_stop_at_the_limit() -> None:
    d, p = _core.benchmark_task("blocksworld", 3000, 1)
    start = time.monotonic()
    with pytest.raises(errors.PlanningTimeout):
        nsil.plan(d, p, timeout=1)
    assert time.monotonic() - start < 10


def test_isomorphism_of_long_cycles_is_fast_and_hopeless_cases_time_out() -> None:
    n = 100_000
    m = isomorphism(cycle(n), cycle(n, 12_345))
    assert m is not None and m["v0"] == "v12345" and m["v1"] == "v12346"
    # A cycle against two cycles of half its length: refinement cannot refute a candidate
    # before individualising it, so every candidate is tried: the limit ends it.
    start = time.monotonic()
    with pytest.raises(errors.TimeLimitExceeded) as info:
        isomorphic(cycle(40_000), two_cycles(20_000), timeout=1)
    assert time.monotonic() - start < 10
    assert info.value.stage == "isomorphism" and info.value.seconds == 1
    assert isomorphism(cycle(8), two_cycles(4)) is None


# Ctrl-C


INTERRUPTED = r'''
import sys, time
from nsil import _core
import nsil
from nsil.graph import Graph
from nsil.isomorphism import isomorphic
d, p = _core.benchmark_task("hanoi", 18)
big = Graph.from_edges([(f"v{i}", f"v{(i + 1) % 40000}", "A") for i in range(40000)])
two = Graph.from_edges([(f"v{i}", f"v{i - 19999 if i % 20000 == 19999 else i + 1}", "A")
                        for i in range(40000)])
calls = [("plan", lambda: nsil.plan(d, p)),
         ("state graph", lambda: nsil.state_graph(d, p, max_states=10**8)),
         ("isomorphism", lambda: isomorphic(big, two))]
for name, call in calls:
    print("ready", name, flush=True)
    start = time.monotonic()
    try:
        call()
        print("finished", name, flush=True)
    except KeyboardInterrupt:
        print("interrupted", name, "%.3f" % (time.monotonic() - start), flush=True)
'''


def test_ctrl_c_stops_long_calls_and_prints_no_panic() -> None:
    proc = subprocess.Popen([sys.executable, "-c", INTERRUPTED], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    assert proc.stdout is not None
    try:
        for name in ("plan", "state graph", "isomorphism"):
            assert proc.stdout.readline().split() == ["ready", *name.split()]
            time.sleep(1.0)
            sent = time.monotonic()
            proc.send_signal(signal.SIGINT)
            words = proc.stdout.readline().split()
            assert words[:-1] == ["interrupted", *name.split()], words
            assert time.monotonic() - sent < 10
        _, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 0, err
    assert "panic" not in err.lower() and "rust" not in err.lower(), err


# Plan text


def test_validate_reads_every_step_of_every_line(tmp_path: Path) -> None:
    d, p = _core.benchmark_task("hanoi", 1)
    assert nsil.validate(d, p, "(move d1 peg1 peg3)") == 1
    with pytest.raises(errors.InputError, match="never closed") as info:
        nsil.validate(d, p, "(move d1 peg1 peg3) (garbage")
    assert (info.value.path, info.value.line, info.value.column) == ("<plan>", 1, 21)
    # The second step on the line is checked (it undoes the first: the goal fails).
    with pytest.raises(errors.InvalidPlan) as bad:
        nsil.validate(d, p, "(move d1 peg1 peg3) (move d1 peg3 peg1)")
    assert bad.value.step is None
    plan_file = tmp_path / "plan.txt"
    for text, (line, column), reason in [
        ("(move d1 peg1 peg3)\n()", (2, 1), "empty step"),
        ("(move d1 (peg1) peg3)", (1, 10), "a list inside a step"),
        ("(move d1 peg1 peg3))", (1, 20), "unexpected ')'"),
        ("move d1 peg1 peg3", (1, 1), "expected a step"),
        ("(move d1 peg1 peg3) ; done\nextra", (2, 1), "found \"extra\""),
    ]:
        plan_file.write_text(text)
        with pytest.raises(errors.InputError, match=re.escape(reason)) as info:
            nsil.validate(d, p, plan_file)
        assert (info.value.path, info.value.line, info.value.column) == (
            str(plan_file), line, column)


def test_plans_and_limits_of_the_wrong_type_or_range_are_refused() -> None:
    d, p = _core.benchmark_task("hanoi", 1)
    for plan in (None, b"(move d1 peg1 peg3)", [1], ["(move d1 peg1 peg3)", 5]):
        with pytest.raises(errors.InputTypeError):
            nsil.validate(d, p, plan)  # type: ignore[arg-type]
    assert nsil.validate(d, p, [nsil.Action("move", ("d1", "peg1", "peg3"))]) == 1
    for bad in (0, 2**70):
        with pytest.raises(errors.InputError, match="max_states must be between"):
            nsil.state_graph(d, p, max_states=bad)


# Paths or text


def test_a_path_with_parentheses_is_read_as_a_path(tmp_path: Path) -> None:
    d, p = _core.benchmark_task("hanoi", 2)
    domain = tmp_path / "hanoi (copy).pddl"
    problem = tmp_path / "(problem).pddl"
    domain.write_text(d)
    problem.write_text(p)
    assert len(nsil.plan(str(domain), str(problem))) == 3
    # Text: starts with "(" or ";" after whitespace, and names no file.
    assert len(nsil.plan("\n  " + d, "; a comment\n" + p)) == 3
    # A path that does not exist is named in the error.
    with pytest.raises(FileNotFoundError, match=re.escape("missing.pddl")):
        nsil.plan(str(tmp_path / "missing.pddl"), p)
    with pytest.raises(errors.InputTypeError):
        nsil.plan(42, p)  # type: ignore[arg-type]


def test_files_that_are_not_utf8_name_file_line_and_column(tmp_path: Path) -> None:
    d, p = _core.benchmark_task("hanoi", 1)
    bad = tmp_path / "domain.pddl"
    bad.write_bytes(d.encode().replace(b"(clear ?x)", b"(cl\xe9ar ?x)", 1))
    with pytest.raises(errors.PddlError, match=re.escape("not UTF-8 text (byte 0xe9)")) as info:
        nsil.plan(bad, p)
    line = d[: d.index("(clear ?x)")].count("\n") + 1
    column = len(d[: d.index("(clear ?x)")].rsplit("\n", 1)[-1]) + 4
    assert (info.value.path, info.value.line, info.value.column) == (str(bad), line, column)
    # A byte-order mark is fine.
    bom = tmp_path / "bom.pddl"
    bom.write_bytes(b"\xef\xbb\xbf" + d.encode())
    assert len(nsil.plan(bom, p)) == 1
    plan_file = tmp_path / "plan.txt"
    plan_file.write_bytes(b"(move d1 peg1 peg3)\n(\xff)")
    with pytest.raises(errors.InputError, match="not UTF-8") as info:
        nsil.validate(d, p, plan_file)
    assert (info.value.path, info.value.line, info.value.column) == (str(plan_file), 2, 2)
    with pytest.raises(errors.PddlError, match="cannot encode"):
        nsil.plan(d.replace("(clear ?x)", "(clear ?x\udcff)"), p)


def test_graph_files_that_are_not_utf8_are_format_errors(tmp_path: Path) -> None:
    path = tmp_path / "g.json"
    path.write_bytes(b'{"format": "nsil-graph",\n "version": 1, "nodes": [{"id": "\xff"}]}')
    with pytest.raises(errors.GraphFormatError, match="not UTF-8") as info:
        Graph.load(path)
    assert (info.value.path, info.value.line, info.value.column) == (str(path), 2, 34)


@pytest.mark.skipif(os.name != "posix", reason="symlinks and FIFOs")
def test_the_rust_writer_replaces_only_regular_files(tmp_path: Path) -> None:
    g = _core.Graph()
    target = tmp_path / "target.json"
    target.write_text("keep")
    link = tmp_path / "link.json"
    link.symlink_to(target)
    fifo = tmp_path / "fifo.json"
    os.mkfifo(fifo)
    for path, what in ((link, "a symlink"), (fifo, "a FIFO"), (tmp_path, "a folder")):
        with pytest.raises(errors.OutputError, match=f"refusing to replace .*: it is {what}"):
            g.save(str(path))
    assert target.read_text() == "keep" and link.is_symlink()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fifo.json", "link.json", "target.json"]
