"""The command line on bad input: one line of error, the right exit status, outputs checked
before the work, nothing deleted or replaced that nsil did not write, and Ctrl-C obeyed."""

from __future__ import annotations

import json
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from nsil import Graph, reference
from nsil.examples import hanoi_graph

NSIL = shutil.which("nsil")


def run(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    assert NSIL is not None, "the nsil console script is not installed"
    return subprocess.run([NSIL, *args], capture_output=True, text=True, cwd=cwd, timeout=300)


def one_line_error(r: subprocess.CompletedProcess[str], status: int) -> str:
    """The single error line, after checking the status and that nothing else was said."""
    assert r.returncode == status, (r.returncode, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("nsil: error: "), r.stderr
    assert "Traceback" not in r.stdout + r.stderr
    return lines[0]


def snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


@pytest.fixture
def nuts(tmp_path: Path) -> Path:
    """A small graph that learns in well under a second (nut assembly, 2 nuts, 2 pegs)."""
    path = tmp_path / "nuts.json"
    reference.anonymous_graph(reference.nut_assembly(2, 2)).save(path)
    return path


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["learn", "g.json", "-o", "x", "--threads", "65"], "--threads: must be from 1 to 64"),
        (["learn", "g.json", "-o", "x", "--threads", "0"], "--threads: must be from 1 to 64"),
        (["learn", "g.json", "-o", "x", "--timeout", "nan"], "--timeout"),
        (["learn", "g.json", "-o", "x", "--max-merged", "-1"], "--max-merged: must be at least 0"),
        (["learn", "g.json", "-o", "x", "--max-predicates", "100000"], "--max-predicates"),
        (["plan", "d", "p", "--timeout", "-1"], "non-negative"),
        (["demos", "hanoi", "-n", "-3", "-o", "x.zarr"], "-n: must be at least 1"),
        (["demos", "hanoi", "-o", "x.zarr", "--seed", "junk"], "--seed: expected a whole number"),
        (["demos", "hanoi", "-o", "x.zarr", "--prelude", "1.5"], "--prelude: must be a share"),
        (["demos", "hanoi", "-o", "x.zarr", "--prelude", "-0.1"], "--prelude: must be a finite"),
        (["train", "x.zarr", "--domain", "d", "-o", "s", "--iterations", "-5"], "--iterations"),
        (["train", "x.zarr", "--domain", "d", "-o", "s", "--threads", "-1"], "--threads"),
        (["run", "hanoi", "--domain", "d", "--graph", "g", "--skills", "s", "--task", "t",
          "--episodes", "-1"], "--episodes"),
        (["graph", "minimise"], "required"),
        (["nonsense"], "invalid choice"),
    ],
)
def test_bad_arguments_are_one_line(args: list[str], needle: str, tmp_path: Path) -> None:
    line = one_line_error(run(*args, cwd=tmp_path), 2)
    assert needle in line
    assert list(tmp_path.iterdir()) == []


def test_a_failing_minimise_leaves_the_existing_output(tmp_path: Path) -> None:
    src = tmp_path / "g.json"
    hanoi_graph(3, 3).save(src)
    (tmp_path / "out.json").write_text("the user's old quotient")
    (tmp_path / "bad").write_text("a file, so bad/x.dot cannot be written")
    r = run("graph", "minimise", str(src), "-o", "out.json", "--dot", "bad/x.dot", cwd=tmp_path)
    assert "bad" in one_line_error(r, 2)
    assert (tmp_path / "out.json").read_text() == "the user's old quotient"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad", "g.json", "out.json"]


def test_minimise_by_an_attribute_no_node_has(tmp_path: Path) -> None:
    src = tmp_path / "g.json"
    hanoi_graph(3, 3).save(src)
    line = one_line_error(run("graph", "minimise", str(src), "-o", "m.json", "--initial", "nope",
                              cwd=tmp_path), 2)
    assert "'nope'" in line and not (tmp_path / "m.json").exists()


@pytest.mark.parametrize("target", ["link", "fifo", "/dev/null"])
def test_outputs_never_go_through_links_fifos_or_devices(tmp_path: Path, target: str) -> None:
    import os

    src = tmp_path / "g.json"
    hanoi_graph(2, 3).save(src)
    real = tmp_path / "real.txt"
    real.write_text("keep")
    if target == "link":
        (tmp_path / "link").symlink_to(real)
    elif target == "fifo":
        os.mkfifo(tmp_path / "fifo")
    for args in (["graph", "dot", str(src), "-o", target],
                 ["graph", "minimise", str(src), "-o", target]):
        assert "refusing" in one_line_error(run(*args, cwd=tmp_path), 2)
    assert real.read_text() == "keep"
    assert (tmp_path / "link").is_symlink() if target == "link" else True


def test_learn_refuses_folders_it_did_not_make(tmp_path: Path, nuts: Path) -> None:
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "domain.pddl").write_text("(define (domain mine))")
    (mine / "notes.txt").write_text("the user's notes")
    before = snapshot(mine)
    assert "not a learned-domain folder" in one_line_error(run("learn", str(nuts), "-o", "mine",
                                                               cwd=tmp_path), 2)
    assert snapshot(mine) == before
    (tmp_path / "file").write_text("x")
    assert "not a folder" in one_line_error(run("learn", str(nuts), "-o", "file", cwd=tmp_path), 2)
    assert "not a learned-domain folder" in one_line_error(run("learn", str(nuts), "-o", ".",
                                                               cwd=tmp_path), 2)


def test_learn_replaces_its_own_folder_whole(tmp_path: Path, nuts: Path) -> None:
    r = run("learn", str(nuts), str(nuts), "-o", "out", "-q", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    out = tmp_path / "out"
    assert sorted(p.name for p in out.iterdir()) == [
        "domain.pddl", "learned.json", "problem-0.pddl", "problem-1.pddl"]
    r = run("learn", str(nuts), "-o", "out", "-q", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    # The stale problem of the earlier, two-graph domain is gone; nothing else is left over.
    assert sorted(p.name for p in out.iterdir()) == ["domain.pddl", "learned.json",
                                                    "problem-0.pddl"]
    assert len(json.loads((out / "learned.json").read_text())["instances"]) == 1


def _wait_until_loaded(p: subprocess.Popen[str], library: str, limit: float = 120) -> None:
    """Wait until the child has ``library`` mapped (Linux's /proc; elsewhere a fixed 2 s),
    so that a loaded machine's slow start-up does not decide what the test sees."""
    maps = Path(f"/proc/{p.pid}/maps")
    if not maps.exists():
        time.sleep(2)
        return
    end = time.monotonic() + limit
    while True:
        try:
            if library in maps.read_text(errors="replace"):
                break
        except OSError:
            pass
        assert p.poll() is None, "the command ended before it began its work"
        assert time.monotonic() < end, f"{library} was not loaded within {limit} s"
        time.sleep(0.1)
    time.sleep(0.5)


def test_learn_time_limit_and_interrupt(tmp_path: Path) -> None:
    """The kitchen graph takes about 50 s to learn: a 2 s limit ends it with "no domain",
    and Ctrl-C during the search ends it at once, with no output folder."""
    assert NSIL is not None
    reference.anonymous_graph(reference.kitchen()).save(tmp_path / "kitchen.json")
    t0 = time.monotonic()
    r = run("learn", "kitchen.json", "-o", "k", "--timeout", "2", cwd=tmp_path)
    assert time.monotonic() - t0 < 30  # generous: the limit is measured by scripts/
    assert "no domain" in one_line_error(r, 1) and not (tmp_path / "k").exists()
    p = subprocess.Popen([NSIL, "learn", "kitchen.json", "-o", "k"], cwd=tmp_path,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    _wait_until_loaded(p, "clingo")  # the search runs: not a signal during start-up
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=30)
    assert p.returncode == 130, err
    assert err.strip().splitlines() == ["nsil: error: interrupted; no output was written "
                                        "beyond what is complete"]
    assert not (tmp_path / "k").exists()


def test_commands_check_outputs_before_any_work(tmp_path: Path, nuts: Path) -> None:
    """Each refusal comes before robosuite or torch is even imported (fast, one line)."""
    user = tmp_path / "g-snapshots"
    user.mkdir()
    (user / "holiday.jpg").write_bytes(b"\xff\xd8")
    one_line_error(run("explore", "hanoi", "-o", "g.json", cwd=tmp_path), 2)
    assert (user / "holiday.jpg").read_bytes() == b"\xff\xd8"
    assert not (tmp_path / "g.json").exists()
    (tmp_path / "dir").mkdir()
    line = one_line_error(run("run", "hanoi", "--domain", "d", "--graph", str(nuts), "--skills",
                              "s", "--task", "s0", "--json", "dir", cwd=tmp_path), 2)
    assert "dir" in line
    (tmp_path / "notes").mkdir()
    (tmp_path / "notes" / "todo.txt").write_text("keep")
    line = one_line_error(run("train", "x.zarr", "--domain", "d", "-o", "notes", cwd=tmp_path), 2)
    assert "not a skills folder" in line
    line = one_line_error(run("demo", "-o", ".", "--no-robot", cwd=tmp_path / "notes"), 2)
    assert "not a demo output folder" in line
    assert (tmp_path / "notes" / "todo.txt").read_text() == "keep"


def test_an_internal_bug_is_not_bad_input(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    from nsil import cli
    from nsil.cli import graph  # noqa: F401  (cli.graph, patched below)

    def broken(args: object) -> int:
        raise ValueError("an internal slip")

    monkeypatch.setattr(cli.graph, "_cmd_graph_info", broken)
    hanoi_graph(2, 2).save(tmp_path / "g.json")
    assert cli.main(["graph", "info", str(tmp_path / "g.json")]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("nsil: error: internal error: ValueError")


def test_learn_api_type_errors() -> None:
    import nsil
    from nsil.errors import GraphError, InputError, InputTypeError

    g = reference.anonymous_graph(reference.nut_assembly(2, 2))
    with pytest.raises(InputTypeError, match="'lamp'") as info:
        nsil.learn_domain(g, entities="lamp")  # type: ignore[arg-type]
    assert isinstance(info.value, TypeError)
    with pytest.raises(InputTypeError):
        nsil.learn_domain("graph.json")  # type: ignore[arg-type]
    with pytest.raises(InputError, match="timeout"):
        nsil.learn_domain(g, timeout=float("nan"))
    with pytest.raises(InputError, match="threads"):
        nsil.learn_domain(g, threads=65)
    bad = Graph()
    bad.add_node("a", init=True)
    bad.add_node("b")
    bad.add_edge("a", "b", "MOVE", entities="cube1")
    with pytest.raises(GraphError, match=r"edge 0 .* list of entity names"):
        nsil.learn_domain(bad)


def test_the_cli_is_importable_without_heavy_modules() -> None:
    code = (
        "import sys, nsil.cli\n"
        "nsil.cli._parser()\n"
        "print(','.join(m for m in ('torch', 'robosuite', 'clingo', 'zarr', 'fastapi', 'uvicorn')"
        " if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


def test_ctrl_c_wrapped_by_compiled_code_is_still_an_interrupt(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """numba (robosuite's controller) hands a Ctrl-C back as the cause of a SystemError."""
    from nsil import cli
    from nsil.cli import graph  # noqa: F401  (cli.graph, patched below)

    def interrupted_in_numba(args: object) -> int:
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as e:
            raise SystemError("CPUDispatcher(...) returned a result with an exception set") from e

    monkeypatch.setattr(cli.graph, "_cmd_graph_info", interrupted_in_numba)
    hanoi_graph(2, 2).save(tmp_path / "g.json")
    assert cli.main(["graph", "info", str(tmp_path / "g.json")]) == 130
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["nsil: error: interrupted; no output was written beyond what is complete"]
