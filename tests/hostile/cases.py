"""The hostile cases, by command. Families are generated (every numeric option against
the same bad values, every reader against the same damaged files), each case small and
named for what it probes. Fixture files are named in ``tests/hostile/fixtures.py``."""

from __future__ import annotations

import json
import os
import re
import shutil
import textwrap
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from hostile.case import Case, Check, Outcome, Setup
from hostile.fixtures import HANOI_PLAN

# --- building blocks --------------------------------------------------------------------


def cli(cls: str, name: str, *argv: str, expect: str = "2", **kw: Any) -> Case:
    return Case(cls, name, argv=tuple(argv), expect=expect, **kw)


def api(cls: str, name: str, code: str, expect: str = "NsilError+ValueError", **kw: Any) -> Case:
    return Case(cls, name, code=textwrap.dedent(code).strip() + "\n", expect=expect, **kw)


def write(rel: str, data: bytes | str) -> Setup:
    def setup(work: Path, fixtures: Path) -> None:
        p = work / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(data.encode("utf-8") if isinstance(data, str) else data)

    return setup


def derive(rel: str, source: str, change: Callable[[bytes], bytes]) -> Setup:
    """``rel`` in the working folder: fixture ``source`` with ``change`` applied."""

    def setup(work: Path, fixtures: Path) -> None:
        p = work / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(change((fixtures / source).read_bytes()))

    return setup


def copy(source: str, rel: str) -> Setup:
    """A fixture (file or folder) copied into the working folder."""

    def setup(work: Path, fixtures: Path) -> None:
        src, dst = fixtures / source, work / rel
        dst.parent.mkdir(parents=True, exist_ok=True)
        if src.is_dir():
            shutil.copytree(src, dst, symlinks=True)
        else:
            shutil.copyfile(src, dst)

    return setup


def link(rel: str, target: str) -> Setup:
    def setup(work: Path, fixtures: Path) -> None:
        (work / rel).parent.mkdir(parents=True, exist_ok=True)
        os.symlink(target, work / rel)

    return setup


def fifo(rel: str) -> Setup:
    def setup(work: Path, fixtures: Path) -> None:
        os.mkfifo(work / rel)

    return setup


def device(rel: str) -> Setup:
    """A character device like /dev/null (major 1, minor 3) in the working folder: what
    ``-o /dev/null`` probes, without risking the machine's own /dev/null."""

    def setup(work: Path, fixtures: Path) -> None:
        import stat

        os.mknod(work / rel, stat.S_IFCHR | 0o666, os.makedev(1, 3))

    return setup


def folder(rel: str, files: dict[str, str] | None = None) -> Setup:
    def setup(work: Path, fixtures: Path) -> None:
        (work / rel).mkdir(parents=True, exist_ok=True)
        for name, text in (files or {}).items():
            (work / rel / name).write_text(text)

    return setup


def edit(rel: str, change: Callable[[Path], None]) -> Setup:
    """Runs ``change`` on a path of the working folder (after the copies it damages)."""

    def setup(work: Path, fixtures: Path) -> None:
        change(work / rel)

    return setup


def steps(*setups: Setup) -> Setup:
    def setup(work: Path, fixtures: Path) -> None:
        for s in setups:
            s(work, fixtures)

    return setup


def stderr_has(*parts: str) -> Check:
    def check(o: Outcome) -> str | None:
        missing = [p for p in parts if p.replace("{W}", str(o.work)) not in o.stderr]
        return f"the error does not mention {', '.join(map(repr, missing))}" if missing else None

    return check


def stderr_matches(pattern: str, what: str) -> Check:
    def check(o: Outcome) -> str | None:
        return None if re.search(pattern, o.stderr) else f"the error does not give {what}"

    return check


def stderr_lacks(word: str, why: str) -> Check:
    def check(o: Outcome) -> str | None:
        return f"the error says {word!r} for {why}" if word in o.stderr.lower() else None

    return check


def stdout_has(part: str) -> Check:
    def check(o: Outcome) -> str | None:
        return None if part in o.stdout else f"stdout lacks {part!r}"

    return check


def stdout_lacks(part: str, why: str) -> Check:
    def check(o: Outcome) -> str | None:
        return f"{why} (stdout has {part!r})" if part in o.stdout else None

    return check


def absent(rel: str, why: str) -> Check:
    def check(o: Outcome) -> str | None:
        return f"{rel} exists: {why}" if os.path.lexists(o.work / rel) else None

    return check


def present(rel: str) -> Check:
    def check(o: Outcome) -> str | None:
        return None if (o.work / rel).exists() else f"{rel} was not written"

    return check


def when_ok(check: Check) -> Check:
    """``check`` only for a command that succeeded."""

    def wrapped(o: Outcome) -> str | None:
        ok = o.rc == 0 if o.api is None else o.api.get("outcome") == "ok"
        return check(o) if ok else None

    return wrapped


def when_failed(check: Check) -> Check:
    """``check`` only for a command that failed."""

    def wrapped(o: Outcome) -> str | None:
        ok = o.rc == 0 if o.api is None else o.api.get("outcome") == "ok"
        return None if ok else check(o)

    return wrapped


def all_of(*checks: Check) -> Check:
    def check(o: Outcome) -> str | None:
        for c in checks:
            why = c(o)
            if why:
                return why
        return None

    return check


LINE_COLUMN = stderr_matches(r":\d+:\d+", "a line and column")


def names_file(rel: str) -> Check:
    return stderr_has(rel)


def latin1(text: str) -> bytes:
    return text.encode("latin-1")


# --- shared inputs --------------------------------------------------------------------

D, P, PLAN = "{F}/hanoi.d.pddl", "{F}/hanoi.p.pddl", "{F}/hanoi.plan"
G = "{F}/hanoi23.json"
PLAN_LINES = HANOI_PLAN.splitlines()

NUMBERS_BAD = {"-1": "2", "nan": "2", "junk": "2", "1e300": "2"}
"""Values no count option accepts (argparse reads an int: ``1e300`` is not one)."""

TIMEOUTS = {
    "-1": ("range", "2"),
    "-0.5": ("range", "2"),
    "nan": ("range", "2"),
    "-inf": ("range", "2"),
    "junk": ("range", "2"),
    "empty": ("range", "2"),
    "0": ("range", "1|2"),
    "1e-300": ("range", "0|1|2"),
    "inf": ("panic", "0|2"),
    "1e400": ("panic", "0|2"),
    "1e300": ("panic", "0|2"),
    "1.7976931348623157e308": ("panic", "0|2"),
    "1e20": ("panic", "0|2"),
    "18446744073709551616": ("panic", "0|2"),
    "9.3e9": ("panic", "0|2"),
}
"""``--timeout`` values: what each must give on a task that is solved at once (huge limits
may mean "no limit" or be refused, never a panic)."""


def _timeout_arg(v: str) -> str:
    return "" if v == "empty" else v


# --- planning -------------------------------------------------------------------------

def _bad_domains() -> dict[str, tuple[str, bytes | str]]:
    from nsil import reference

    d, _ = reference.hanoi(3, 3)
    action = d[d.index("(:action") : d.rindex(")")]
    pre = d[d.index(":precondition") : d.index(":effect")]
    deep = ":precondition " + "(and " * 100_000 + "(disk ?d)" + ")" * 100_000 + "\n    "
    return {
        "empty": ("traceback", ""),
        "whitespace": ("traceback", "  \n\t\n"),
        "comment-only": ("traceback", "; nothing here\n"),
        "cut-short": ("traceback", d[: len(d) // 2]),
        "extra-close": ("traceback", d + ")))\n"),
        "not-define": ("traceback", "(domain hanoi)\n"),
        "define-empty": ("traceback", "(define)\n"),
        "no-name": ("traceback", "(define (domain))\n"),
        "string-name": ("traceback", '(define (domain "hanoi"))\n'),
        "undeclared-predicate": ("traceback", d.replace("(clear ?x) ", "")),
        "wrong-arity": ("traceback", d.replace("(disk ?d) (clear ?d)", "(disk ?d ?d) (clear ?d)")),
        "unbound-variable": ("traceback", d.replace("(clear ?to)", "(clear ?zz)", 1)),
        "unknown-requirement": ("traceback", d.replace(":strips", ":strips :teleportation")),
        "durative": (
            "traceback",
            d.replace(":strips", ":strips :durative-actions").replace(
                "(:action MOVE", "(:durative-action MOVE :duration (= ?duration 1)"
            ),
        ),
        "duplicate-action": ("traceback", d[: d.rindex(")")] + action + ")\n"),
        "nul-byte": ("traceback", d.replace("(clear ?x)", "(cl\x00ear ?x)")),
        "latin1-comment": ("traceback", latin1(d.replace("; Move", "; Déplacer", 1))),
        "binary": ("traceback", bytes(range(256)) * 8),
        "deep-nesting": ("panic", "(" * 200_000 + ")" * 200_000),
        "deep-nesting-precondition": ("panic", d.replace(pre, deep)),
        "long-name": ("panic", d.replace("(domain hanoi)", "(domain " + "h" * 1_000_000 + ")")),
        "bom": ("traceback", "\ufeff" + d),
    }


def _bad_problems() -> dict[str, tuple[str, bytes | str, str]]:
    from nsil import reference

    _, p = reference.hanoi(3, 3)
    head = p[: p.index("(:goal")]
    deep = "(and " * 100_000 + "(on disk3 peg3)" + ")" * 100_000

    def goal(atom: str) -> str:
        return p.replace("(:goal (and", f"(:goal (and {atom}")

    return {
        "empty": ("traceback", "", "2"),
        "cut-short": ("traceback", p[: len(p) // 2], "2"),
        "unknown-object-in-init": ("traceback", p.replace("(:init", "(:init (on disk9 peg1)"), "2"),
        "unknown-predicate-in-goal": ("traceback", goal("(flies disk1)"), "2"),
        "variable-in-goal": ("traceback", goal("(on ?x peg3)"), "2"),
        "no-goal": ("traceback", head + ")\n", "2"),
        "number-objects": ("traceback", p.replace("(:init", "(:init (on 1 2)"), "2"),
        "nul-byte": ("traceback", p.replace("disk1", "disk\x001", 1), "2"),
        "latin1-name": ("traceback", latin1(p.replace("hanoi-3x3", "hanoï", 1)), "2"),
        "deep-goal": ("panic", head + f"(:goal {deep}))\n", "0|2"),
        "empty-goal": ("silent-wrong-answer", head + "(:goal (and)))\n", "0|2"),
        "bom": ("traceback", "\ufeff" + p, "0|2"),
    }


def planning_cases() -> Iterable[Case]:
    out = "out.txt"
    yield cli("silent-wrong-answer", "plan-control", "plan", D, P, "-o", out, expect="0",
              check=all_of(stdout_has("(move disk1 disk2 peg3)"), present(out)),
              note="control: a good task plans and writes the plan")
    yield cli("traceback", "plan-domain-missing", "plan", "nope.pddl", P,
              check=names_file("nope.pddl"))
    yield cli("traceback", "plan-problem-missing", "plan", D, "nope.pddl",
              check=names_file("nope.pddl"))
    yield cli("traceback", "plan-domain-is-folder", "plan", "notes", P, check=names_file("notes"))
    yield cli("traceback", "plan-domain-non-utf8", "plan", "d.pddl", P,
              setup=derive("d.pddl", "hanoi.d.pddl", lambda b: b.replace(b"; Move", b"; \xe9\xff")),
              check=all_of(names_file("d.pddl"), LINE_COLUMN))
    yield cli("traceback", "plan-problem-non-utf8", "plan", D, "p.pddl",
              setup=derive("p.pddl", "hanoi.p.pddl", lambda b: b.replace(b"peg1", b"peg\xff", 1)),
              check=all_of(names_file("p.pddl"), LINE_COLUMN))
    for name, (cls, text) in _bad_domains().items():
        expect = "0|2" if name in ("bom", "long-name") else "2"
        yield cli(cls, f"plan-bad-domain-{name}", "plan", "d.pddl", P, expect=expect,
                  setup=write("d.pddl", text))
    for name, (cls, text, expect) in _bad_problems().items():
        yield cli(cls, f"plan-bad-problem-{name}", "plan", D, "p.pddl", expect=expect,
                  setup=write("p.pddl", text))
    _, p = _hanoi()
    yield cli("traceback", "plan-variable-in-init-is-not-goal", "plan", D, "p.pddl",
              setup=write("p.pddl", p.replace("(:init", "(:init (on ?x peg1)")),
              check=all_of(stderr_has("init"), stderr_lacks("goal", "a variable in :init")))
    yield cli("traceback", "plan-unsolvable", "plan", D, "{F}/unsolvable.p.pddl", expect="1")
    yield cli("traceback", "plan-bad-search", "plan", D, P, "--search", "astar")
    yield cli("traceback", "plan-bad-heuristic", "plan", D, P, "--heuristic", "lmcut")
    yield cli("traceback", "plan-no-args", "plan")
    for value, (cls, expect) in TIMEOUTS.items():
        yield cli(cls, f"plan-timeout-{_slug(value)}", "plan", D, P,
                  "--timeout", _timeout_arg(value), expect=expect)
    # Paths with parentheses: files that exist are files.
    for name, rel in {"paren": "dom(1).pddl", "space-paren": "my dom (2).pddl",
                      "leading-paren": "(hanoi).pddl", "lone-close": "dom).pddl"}.items():
        yield cli("silent-wrong-answer", f"plan-path-{name}", "plan", rel, "prob(1).pddl",
                  expect="0", setup=steps(copy("hanoi.d.pddl", rel),
                                          copy("hanoi.p.pddl", "prob(1).pddl")),
                  check=stdout_has("(move disk1 disk2 peg3)"))
    # -o targets.
    real = "real.txt"
    keep = "precious content\n"
    yield cli("data-loss", "plan-o-symlink", "plan", D, P, "-o", "link.txt",
              setup=steps(write(real, keep), link("link.txt", real)))
    yield cli("data-loss", "plan-o-dangling-symlink", "plan", D, P, "-o", "link.txt",
              setup=link("link.txt", "nowhere/x.txt"))
    yield cli("data-loss", "plan-o-fifo", "plan", D, P, "-o", "pipe", setup=fifo("pipe"), kill=20)
    yield cli("data-loss", "plan-o-dev-null", "plan", D, P, "-o", "null", setup=device("null"),
              note="a copy of /dev/null's device node in the working folder")
    yield cli("data-loss", "plan-o-folder", "plan", D, P, "-o", "notes")
    yield cli("data-loss", "plan-o-inside-a-file", "plan", D, P, "-o", "sentinel.txt/plan.txt")
    yield cli("data-loss", "plan-o-empty", "plan", D, P, "-o", "")
    yield cli("data-loss", "plan-o-missing-parent", "plan", D, P, "-o", "new/dir/plan.txt",
              expect="0|2", check=when_ok(present("new/dir/plan.txt")))
    yield cli("data-loss", "plan-o-existing-replaced", "plan", D, P, "-o", out, expect="0",
              setup=write(out, keep), outputs=(out,),
              check=lambda o: None if (o.work / out).read_text().startswith("(move")
              else "the existing -o file was not replaced by the plan")
    yield cli("data-loss", "plan-o-existing-unsolvable", "plan", D, "{F}/unsolvable.p.pddl",
              "-o", out, expect="1", setup=write(out, keep))
    yield cli("data-loss", "plan-o-existing-bad-domain", "plan", "d.pddl", P, "-o", out,
              setup=steps(write(out, keep), write("d.pddl", "(define")))
    yield cli("data-loss", "plan-o-existing-timeout", "plan", "{F}/nine12.d.pddl",
              "{F}/nine12.p.pddl", "--timeout", "0.5", "-o", out, expect="1", limit=0.5,
              setup=write(out, keep))
    yield cli("data-loss", "plan-o-is-the-domain", "plan", "d.pddl", P, "-o", "d.pddl",
              expect="0|2", setup=copy("hanoi.d.pddl", "d.pddl"), outputs=("d.pddl",),
              note="overwriting an input the user named as output is the user's choice")


def _hanoi() -> tuple[str, str]:
    from nsil import reference

    return reference.hanoi(3, 3)


def validate_cases() -> Iterable[Case]:
    good = HANOI_PLAN
    first, rest = PLAN_LINES[0], "\n".join(PLAN_LINES[1:]) + "\n"
    yield cli("silent-wrong-answer", "validate-control", "validate", D, P, PLAN, expect="0",
              check=stdout_has("in 7 steps"))
    bad: dict[str, tuple[bytes | str, bool]] = {
        "a-then-garbage": ("(a) (garbage\n", True),
        "step-then-garbage": (f"{first} (garbage\n{rest}", True),
        "second-on-line-inapplicable": (f"{first} (move disk1 peg3 peg3)\n{rest}", False),
        "second-on-line-unknown": (f"{first} (fly disk1)\n{rest}", False),
        "empty-parens": ("()\n" + good, True),
        "nested": (f"({first})\n{rest}", True),
        "no-parens": ("\n".join(x.strip("()") for x in PLAN_LINES) + "\n", True),
        "trailing-text": (good + "the end\n", True),
        "unclosed": (good + "(move disk1\n", True),
        "extra-close": (good + ")\n", True),
        "unknown-action": ("(fly disk1 peg3)\n" + rest, False),
        "unknown-object": ("(move disk9 disk2 peg3)\n" + rest, False),
        "wrong-arity": ("(move disk1 peg3)\n" + rest, False),
        "nul-byte": (good.replace("disk1", "disk\x001", 1), False),
        "control-bytes": (bytes(range(1, 32)) + b"\n", True),
        "million-lines": ((first + "\n") * 1_000_000, False),
        "inapplicable-last": (good + "(move disk1 disk2 peg3)\n", False),
    }
    for name, (text, syntax) in bad.items():
        yield cli("silent-wrong-answer", f"validate-{name}", "validate", D, P, "plan.txt",
                  expect="1|2", setup=write("plan.txt", text),
                  check=all_of(LINE_COLUMN, names_file("plan.txt")) if syntax else None)
    yield cli("silent-wrong-answer", "validate-one-line", "validate", D, P, "plan.txt",
              expect="0", setup=write("plan.txt", " ".join(PLAN_LINES) + "\n"),
              check=stdout_has("in 7 steps"))
    yield cli("silent-wrong-answer", "validate-crlf-and-comments", "validate", D, P, "plan.txt",
              expect="0", setup=write("plan.txt", "; plan\r\n" + good.replace("\n", "\r\n")
                                      + "; cost = 7 (unit cost)\r\n"),
              check=stdout_has("in 7 steps"))
    yield cli("silent-wrong-answer", "validate-empty-plan", "validate", D, P, "plan.txt",
              expect="1", setup=write("plan.txt", ""))
    yield cli("silent-wrong-answer", "validate-comments-only", "validate", D, P, "plan.txt",
              expect="1", setup=write("plan.txt", "; nothing\n"))
    yield cli("traceback", "validate-plan-non-utf8", "validate", D, P, "plan.txt",
              setup=write("plan.txt", latin1("; é\n") + good.encode()),
              check=all_of(names_file("plan.txt"), LINE_COLUMN))
    yield cli("traceback", "validate-plan-missing", "validate", D, P, "nope.txt",
              check=names_file("nope.txt"))
    yield cli("traceback", "validate-plan-is-folder", "validate", D, P, "notes")
    yield cli("silent-wrong-answer", "validate-plan-path-paren", "validate", D, P, "plan (1).txt",
              expect="0", setup=copy("hanoi.plan", "plan (1).txt"))
    yield cli("silent-wrong-answer", "validate-plan-path-leading-paren", "validate", D, P,
              "(plan).txt", expect="0", setup=copy("hanoi.plan", "(plan).txt"))
    yield cli("silent-wrong-answer", "validate-domain-path-paren", "validate", "dom(1).pddl", P,
              PLAN, expect="0", setup=copy("hanoi.d.pddl", "dom(1).pddl"))
    yield cli("traceback", "validate-bad-domain", "validate", "d.pddl", P, PLAN,
              setup=write("d.pddl", "(define (domain"))


# --- graphs ---------------------------------------------------------------------------


def _bad_graphs() -> dict[str, tuple[str, bytes | str | None]]:
    """Damaged graph files: name -> (class, content; ``None``: a folder of that name)."""
    head = '{"format": "nsil-graph", "version": 1, '
    return {
        "empty": ("traceback", ""),
        "whitespace": ("traceback", " \n"),
        "not-json": ("traceback", "hello\n"),
        "array": ("traceback", "[]"),
        "null": ("traceback", "null"),
        "number": ("traceback", "42"),
        "other-format": ("traceback", '{"format": "other", "version": 1, "nodes": []}'),
        "version-99": ("traceback", '{"format": "nsil-graph", "version": 99, "nodes": []}'),
        "nodes-object": ("traceback", head + '"nodes": {}, "edges": []}'),
        "id-number": ("traceback", head + '"nodes": [{"id": 5}], "edges": []}'),
        "edge-unknown-node": ("traceback", head + '"nodes": [{"id": "a"}], '
                              '"edges": [{"source": "a", "target": "zz", "label": "M"}]}'),
        "edge-no-label": ("traceback", head + '"nodes": [{"id": "a"}], '
                          '"edges": [{"source": "a", "target": "a"}]}'),
        "duplicate-node": ("traceback", head + '"nodes": [{"id": "a"}, {"id": "a"}], "edges": []}'),
        "nan-attr": ("traceback", head + '"nodes": [{"id": "a", "attrs": {"x": NaN}}]}'),
        "huge-number": ("traceback", head + '"nodes": [{"id": "a", "attrs": {"x": 1e999}}], '
                        '"edges": []}'),
        "deep-nesting": ("panic", head + '"nodes": [{"id": "a", "attrs": {"x": '
                         + "[" * 100_000 + "]" * 100_000 + "}}], \"edges\": []}"),
        "trailing-garbage": ("traceback", head + '"nodes": [], "edges": []} xx'),
        "non-utf8": ("traceback", head.encode() + b'"nodes": [{"id": "caf\xe9"}], "edges": []}'),
        "folder": ("traceback", None),
    }


def _graph_setup(content: bytes | str | None) -> Setup:
    return folder("g.json") if content is None else write("g.json", content)


def graph_cases() -> Iterable[Case]:
    bad = _bad_graphs()
    sample = ("not-json", "non-utf8", "deep-nesting", "edge-unknown-node", "folder")
    for name, (cls, content) in bad.items():
        yield cli(cls, f"graph-info-{name}", "graph", "info", "g.json",
                  setup=_graph_setup(content), check=names_file("g.json"))
    yield cli("traceback", "graph-info-missing", "graph", "info", "nope.json",
              check=names_file("nope.json"))
    yield cli("traceback", "graph-info-truncated", "graph", "info", "g.json",
              setup=derive("g.json", "hanoi23.json", lambda b: b[: len(b) // 2]),
              check=all_of(names_file("g.json"), LINE_COLUMN))
    for name in sample:
        cls, content = bad[name]
        yield cli(cls, f"graph-minimise-{name}", "graph", "minimise", "g.json", "-o", "out.json",
                  setup=_graph_setup(content))
        yield cli(cls, f"graph-dot-{name}", "graph", "dot", "g.json", setup=_graph_setup(content))
        yield cli(cls, f"graph-iso-{name}", "graph", "iso", "g.json", G,
                  setup=_graph_setup(content))
        yield cli(cls, f"learn-graph-{name}", "learn", "g.json", "-o", "L",
                  setup=_graph_setup(content))
    s = "{F}/sessions23.json"
    out, keep = "out.json", '{"the user": "old result"}\n'
    yield cli("silent-wrong-answer", "minimise-control", "graph", "minimise", s, "-o", out,
              "--initial", "role", "--dot", "out.dot", "--classes", "classes.json", expect="0",
              check=stdout_has("9 classes"))
    yield cli("silent-wrong-answer", "minimise-initial-unknown", "graph", "minimise", s, "-o", out,
              "--initial", "nope", check=stderr_has("nope"))
    yield cli("silent-wrong-answer", "minimise-initial-empty", "graph", "minimise", s, "-o", out,
              "--initial", "")
    yield cli("data-loss", "minimise-dot-bad-keeps-o", "graph", "minimise", s, "-o", out,
              "--dot", "sentinel.txt/x.dot", setup=write(out, keep))
    yield cli("data-loss", "minimise-dot-missing-dir-keeps-o", "graph", "minimise", s, "-o", out,
              "--dot", "notes/keep.md/deeper/x.dot", setup=write(out, keep))
    yield cli("data-loss", "minimise-classes-folder-keeps-o", "graph", "minimise", s, "-o", out,
              "--classes", "notes", setup=write(out, keep))
    yield cli("data-loss", "minimise-dot-fifo-keeps-o", "graph", "minimise", s, "-o", out,
              "--dot", "pipe", setup=steps(write(out, keep), fifo("pipe")), kill=20)
    yield cli("data-loss", "minimise-bad-initial-keeps-o", "graph", "minimise", s, "-o", out,
              "--initial", "nope", setup=write(out, keep))
    yield cli("data-loss", "minimise-bad-graph-keeps-o", "graph", "minimise", "g.json", "-o", out,
              setup=steps(write(out, keep), write("g.json", "{")))
    yield cli("data-loss", "minimise-o-replaced", "graph", "minimise", s, "-o", out, expect="0",
              setup=write(out, keep), outputs=(out,))
    for name, setup in _special_targets().items():
        yield cli("data-loss", f"minimise-o-{name}", "graph", "minimise", s, "-o", "target",
                  setup=setup, kill=20)
        yield cli("data-loss", f"dot-o-{name}", "graph", "dot", s, "-o", "target", setup=setup,
                  kill=20)
    yield cli("data-loss", "dot-o-inside-a-file", "graph", "dot", s, "-o", "sentinel.txt/g.dot")
    yield cli("data-loss", "dot-o-missing-parent", "graph", "dot", s, "-o", "new/g.dot",
              expect="0|2", check=when_ok(present("new/g.dot")))
    yield cli("silent-wrong-answer", "iso-control", "graph", "iso", G, G, "--mapping", expect="0")
    yield cli("silent-wrong-answer", "iso-not-isomorphic", "graph", "iso", G, s, expect="1",
              answer=True, check=stdout_has("not isomorphic"))
    for value in ("nan", "-1", "junk"):
        yield cli("range", f"iso-timeout-{_slug(value)}", "graph", "iso", G, G, "--timeout", value)
    yield cli("panic", "iso-timeout-1e300", "graph", "iso", G, G, "--timeout", "1e300",
              expect="0|2")
    yield cli("time-limit", "iso-cycles-100k", "graph", "iso", "{F}/cycle-a.json",
              "{F}/cycle-b.json", "--timeout", "2", expect="0|1", limit=2.0, answer=True)
    yield cli("time-limit", "iso-cycle-vs-two-cycles", "graph", "iso", "{F}/cycle-a.json",
              "{F}/twocycles.json", "--timeout", "2", expect="1", limit=2.0, answer=True)


def _special_targets() -> dict[str, Setup]:
    """Output paths that are not (and must not become) regular files."""
    return {
        "symlink": steps(write("real.txt", "precious\n"), link("target", "real.txt")),
        "dangling-symlink": link("target", "nowhere/x"),
        "fifo": fifo("target"),
        "dev-null": device("target"),
        "folder": folder("target", {"inner.txt": "the user's\n"}),
    }


# --- learning -------------------------------------------------------------------------


def learn_cases() -> Iterable[Case]:
    L = "learned"
    yield cli("silent-wrong-answer", "learn-control", "learn", G, "-o", L, "-q", expect="0",
              check=all_of(present(f"{L}/domain.pddl"), present(f"{L}/learned.json")))
    yield cli("traceback", "learn-no-edges", "learn", "{F}/noedges.json", "-o", L)
    yield cli("traceback", "learn-missing-graph", "learn", "nope.json", "-o", L)
    for opt, values in {
        "--threads": {"0": "2", "-1": "2", "65": "2", "1000000": "2", "junk": "2"},
        "--timeout": {"nan": "2", "-1": "2", "junk": "2", "0": "1|2", "inf": "0|2",
                      "1e300": "0|2"},
        "--max-merged": {"-1": "2", "junk": "2"},
        "--max-missing": {"-1": "2", "1.5": "2"},
        "--max-predicates": {"0": "2", "-1": "2", "1000000000": "2",
                             "99999999999999999999": "2"},
        "--max-predicate-arity": {"-1": "2", "4": "2", "9": "2"},
        "--max-action-arity": {"-1": "2", "4": "2", "9": "2"},
    }.items():
        for value, expect in values.items():
            cls = "panic" if value in ("1e300", "inf") else "range"
            yield cli(cls, f"learn{opt[1:]}-{_slug(value)}", "learn", G, "-o", L, opt, value,
                      expect=expect, kill=60,
                      check=when_failed(stdout_lacks("learned ", "refused only after learning")))
    for name, (value, expect) in {
        "empty": ("", "2"),
        "comma": (",", "2"),
        "double-comma": ("disk1,,peg1", "2"),
        "duplicates": ("disk1,disk1,disk2,peg1,peg2,peg3", "2"),
        "spaces-and-parens": ("disk 1,(peg2)", "2"),
        "unknown-names": ("x,y,z", "1|2"),
        "too-few": ("disk1", "1|2"),
    }.items():
        yield cli("silent-wrong-answer", f"learn-entities-{name}", "learn", G, "-o", L,
                  "--entities", value, expect=expect)
    yield cli("silent-wrong-answer", "learn-entities-three-lists-one-graph", "learn", G, "-o", L,
              "--entities", "disk1,disk2,peg1,peg2,peg3", "--entities", "a,b",
              "--entities", "c,d")
    for name, hint in {"string": '"disk1"', "numbers": "[1, 2, 3]", "nested": '["disk1", ["peg1"]]',
                       "object": '{"a": 1}'}.items():
        yield cli("silent-wrong-answer", f"learn-hint-{name}", "learn", "g.json", "-o", L,
                  setup=derive("g.json", "hanoi23.json",
                               lambda b, h=hint: re.sub(rb'"entities":\[[^\]]*\]',
                                                        b'"entities":' + h.encode(), b, count=1)))
    keep = "the user's file\n"
    yield cli("data-loss", "learn-o-existing-file", "learn", G, "-o", "sentinel.txt",
              check=stdout_lacks("learned ", "refused only after learning"))
    yield cli("data-loss", "learn-o-foreign-folder", "learn", G, "-o", "notes",
              check=stdout_lacks("learned ", "refused only after learning"))
    yield cli("data-loss", "learn-o-dot", "learn", G, "-o", ".")
    yield cli("data-loss", "learn-o-symlink-to-folder", "learn", G, "-o", "L2",
              setup=link("L2", "notes"))
    yield cli("data-loss", "learn-o-fifo", "learn", G, "-o", "pipe", setup=fifo("pipe"), kill=20)
    yield cli("data-loss", "learn-o-inside-a-file", "learn", G, "-o", "sentinel.txt/L")
    yield cli("data-loss", "learn-stale-problem", "learn", G, "-o", L, "-q", expect="0|2",
              setup=copy("learned-twice", L), outputs=(L,),
              check=when_ok(absent(f"{L}/problem-1.pddl", "a stale problem beside a new domain")),
              note="learned from two graphs before, from one now")
    yield cli("data-loss", "learn-fails-keeps-existing", "learn", G, "-o", L,
              "--max-action-arity", "1", "--timeout", "20", expect="1",
              setup=copy("learned-hanoi23", L))
    yield cli("data-loss", "learn-domain-pddl-is-folder", "learn", G, "-o", L,
              setup=steps(folder(L), folder(f"{L}/domain.pddl", {"x": keep})))
    yield cli("data-loss", "learn-learned-json-is-folder", "learn", G, "-o", L,
              setup=steps(copy("learned-hanoi23", L), edit(f"{L}/learned.json", _to_folder)),
              check=stdout_lacks("learned ", "refused only after learning"))
    yield cli("traceback", "learn-verify-bad-graph", "learn", G, "-o", L, "--verify", "g.json",
              setup=write("g.json", "{"),
              check=stdout_lacks("learned ", "read --verify only after learning"))
    yield cli("silent-wrong-answer", "learn-verify-other-domain", "learn", G, "-o", L, "--verify",
              "{F}/gripper1.json", expect="1|2")
    yield cli("time-limit", "learn-timeout-1", "learn", "{F}/hanoi33-nohints.json", "-o", L,
              "--timeout", "1", expect="1", limit=1.0)
    yield cli("time-limit", "learn-timeout-3", "learn", "{F}/hanoi33-nohints.json", "-o", L,
              "--timeout", "3", expect="1", limit=3.0)


def _to_folder(p: Path) -> None:
    p.unlink()
    p.mkdir()
    (p / "inside.txt").write_text("the user's\n")


# --- time limits and interrupts (light) -------------------------------------------------


def limit_cases() -> Iterable[Case]:
    nine = ("{F}/nine12.d.pddl", "{F}/nine12.p.pddl")
    for name, task, t in [
        ("chain3000", ("{F}/chain3000.d.pddl", "{F}/chain3000.p.pddl"), 1),
        ("chain3000", ("{F}/chain3000.d.pddl", "{F}/chain3000.p.pddl"), 3),
        ("clique1000", ("{F}/clique1000.d.pddl", "{F}/clique1000.p.pddl"), 2),
        ("nine12", nine, 1),
        ("nine12", nine, 2),
        ("nine20", ("{F}/nine20.d.pddl", "{F}/nine20.p.pddl"), 1),
        ("hanoi20", ("{F}/hanoi20.d.pddl", "{F}/hanoi20.p.pddl"), 1),
        ("objects200k", (D, "{F}/objects200k.p.pddl"), 1),
    ]:
        yield cli("time-limit", f"plan-{name}-timeout-{t}", "plan", *task, "--timeout", str(t),
                  "-q", expect="0|1", limit=float(t))
    yield cli("time-limit", "plan-hanoi20-gbfs-timeout-1", "plan", "{F}/hanoi20.d.pddl",
              "{F}/hanoi20.p.pddl", "--search", "gbfs", "--heuristic", "add", "--timeout", "1",
              "-q", expect="0|1", limit=1.0)
    yield cli("time-limit", "plan-nine12-ehc-timeout-1", "plan", *nine, "--search", "ehc",
              "--timeout", "1", "-q", expect="0|1", limit=1.0)
    yield api("time-limit", "api-plan-nine12-timeout-1",
              "nsil.plan(F / 'nine12.d.pddl', F / 'nine12.p.pddl', timeout=1)",
              expect="ok|PlanningTimeout", limit=1.0)
    yield api("time-limit", "api-state-graph-timeout-1",
              "nsil.state_graph(F / 'hanoi20.d.pddl', F / 'hanoi20.p.pddl', max_states=10**8, "
              "timeout=1)", expect="NsilError+TimeoutError", limit=1.0)
    yield api("time-limit", "api-iso-cycles-timeout-2",
              "a, b = nsil.Graph.load(F / 'cycle-a.json'), nsil.Graph.load(F / 'twocycles.json')\n"
              "import time\nt = time.perf_counter()\nr = nsil.isomorphism(a, b, timeout=2)\n"
              "check(r is None, 'one cycle is isomorphic to two')",
              expect="ok|NsilError+TimeoutError", limit=4.0,
              note="the limit covers loading two 100k-node graphs too")
    yield api("time-limit", "api-learn-timeout-1",
              "nsil.learn_domain(nsil.Graph.load(F / 'hanoi33-nohints.json'), timeout=1)",
              expect="DomainNotFound", limit=1.0)
    stop = "130|1|2"
    yield cli("interrupt", "plan-ctrl-c", "plan", "{F}/nine20.d.pddl", "{F}/nine20.p.pddl",
              expect=stop, interrupt=1.5)
    yield cli("interrupt", "plan-ctrl-c-o-new", "plan", "{F}/hanoi20.d.pddl",
              "{F}/hanoi20.p.pddl", "-o", "out.txt", expect=stop, interrupt=1.5)
    yield cli("interrupt", "plan-ctrl-c-o-existing", "plan", "{F}/nine20.d.pddl",
              "{F}/nine20.p.pddl", "-o", "out.txt", expect=stop, interrupt=1.5,
              setup=write("out.txt", "old plan\n"))
    yield cli("interrupt", "iso-ctrl-c", "graph", "iso", "{F}/cycle-a.json", "{F}/twocycles.json",
              expect=stop, interrupt=2.5)
    yield cli("interrupt", "learn-ctrl-c", "learn", "{F}/hanoi33-nohints.json", "-o", "learned",
              expect=stop, interrupt=2.5)
    yield cli("interrupt", "learn-ctrl-c-existing", "learn", "{F}/hanoi33-nohints.json",
              "-o", "learned", expect=stop, interrupt=2.5, setup=copy("learned-hanoi23", "learned"))
    yield api("interrupt", "api-plan-ctrl-c",
              "nsil.plan(F / 'nine20.d.pddl', F / 'nine20.p.pddl')",
              expect="KeyboardInterrupt", interrupt=1.5)
    yield api("interrupt", "api-state-graph-ctrl-c",
              "nsil.state_graph(F / 'hanoi20.d.pddl', F / 'hanoi20.p.pddl', max_states=10**8)",
              expect="KeyboardInterrupt", interrupt=1.5)
    yield api("interrupt", "api-iso-ctrl-c",
              "nsil.isomorphism(nsil.Graph.load(F / 'cycle-a.json'), "
              "nsil.Graph.load(F / 'twocycles.json'))",
              expect="KeyboardInterrupt", interrupt=2.5)
    yield api("interrupt", "api-learn-ctrl-c",
              "nsil.learn_domain(nsil.Graph.load(F / 'hanoi33-nohints.json'))",
              expect="KeyboardInterrupt", interrupt=2.5)


# --- the Python API -------------------------------------------------------------------

VT = "NsilError+ValueError"
TT = "NsilError+TypeError"


def api_cases() -> Iterable[Case]:
    d, p = "F / 'hanoi.d.pddl'", "F / 'hanoi.p.pddl'"
    for value, (cls, expect) in {
        "float('nan')": ("range", VT), "-1": ("range", VT), "-0.001": ("range", VT),
        "float('-inf')": ("range", VT), "float('inf')": ("panic", "ok|" + VT),
        "1e300": ("panic", "ok|" + VT), "1e20": ("panic", "ok|" + VT),
        "'1'": ("traceback", TT), "[1]": ("traceback", TT), "1j": ("traceback", TT),
    }.items():
        yield api(cls, f"api-plan-timeout-{_slug(value)}", f"nsil.plan({d}, {p}, timeout={value})",
                  expect=expect)
    for value, (cls, expect) in {
        "float('nan')": ("range", VT), "-1": ("range", VT), "1e300": ("panic", "ok|" + VT),
    }.items():
        yield api(cls, f"api-state-graph-timeout-{_slug(value)}",
                  f"nsil.state_graph({d}, {p}, timeout={value})", expect=expect)
    for value, (cls, expect) in {
        "0": ("range", VT), "-1": ("range", VT), "2**70": ("panic", VT), "'5'": ("traceback", TT),
        "1.5": ("traceback", TT), "None": ("traceback", TT),
    }.items():
        yield api(cls, f"api-state-graph-max-states-{_slug(value)}",
                  f"nsil.state_graph({d}, {p}, max_states={value})", expect=expect)
    yield api("traceback", "api-plan-bad-search", f"nsil.plan({d}, {p}, search='astar')")
    yield api("traceback", "api-plan-bad-heuristic", f"nsil.plan({d}, {p}, heuristic=3)", expect=TT)
    yield api("traceback", "api-plan-domain-none", f"nsil.plan(None, {p})", expect=TT)
    yield api("traceback", "api-plan-domain-bytes", f"nsil.plan(b'(define)', {p})", expect=TT)
    yield api("traceback", "api-plan-missing-file", f"nsil.plan('nope.pddl', {p})",
              expect="NsilError|FileNotFoundError")
    yield api("traceback", "api-plan-non-utf8", f"""
              Path('d.pddl').write_bytes(b'; \\xff\\n' + ({d}).read_bytes())
              nsil.plan('d.pddl', {p})""", expect="PddlError", allow_new=("d.pddl",))
    yield api("silent-wrong-answer", "api-plan-path-paren", f"""
              Path('d(1).pddl').write_text(({d}).read_text())
              check(len(nsil.plan('d(1).pddl', {p})) == 7, 'not the 7-step plan')""",
              expect="ok", allow_new=("d(1).pddl",))
    yield api("silent-wrong-answer", "api-plan-text-control",
              f"check(len(nsil.plan(({d}).read_text(), ({p}).read_text())) == 7, 'not 7 steps')",
              expect="ok")
    for name, (plan, expect) in {
        "garbage": ("'(a) (garbage'", VT),
        "step-then-garbage": (f"{PLAN_LINES[0]!r} + ' (garbage'", VT),
        "ints": ("[1, 2, 3]", TT),
        "none": ("None", TT),
        "bytes": ("b'(move disk1 disk2 peg3)'", TT),
        "mixed-list": (f"[{PLAN_LINES[0]!r}, 5]", TT),
        "list-with-garbage": (f"[{PLAN_LINES[0]!r}, '(garbage']", VT),
        "missing-file": ("Path('nope.txt')", "NsilError|FileNotFoundError"),
        "empty-string": ("''", "InvalidPlan"),
    }.items():
        yield api("silent-wrong-answer", f"api-validate-{name}", f"nsil.validate({d}, {p}, {plan})",
                  expect=expect)
    yield api("silent-wrong-answer", "api-validate-control",
              f"check(nsil.validate({d}, {p}, (F / 'hanoi.plan').read_text()) == 7, 'not 7')",
              expect="ok")
    g = "g = nsil.Graph.load(F / 'hanoi23.json')\n"
    yield api("silent-wrong-answer", "api-minimise-initial-nope",
              g + "nsil.minimise(g, initial='nope')")
    for name, code, expect in [
        ("add-node-int", "nsil.Graph().add_node(1)", TT),
        ("add-node-none", "nsil.Graph().add_node(None)", TT),
        ("add-node-empty", "nsil.Graph().add_node('')", "GraphError"),
        ("add-node-object-attr", "nsil.Graph().add_node('a', x=object())", TT),
        ("add-node-nan-attr", "nsil.Graph().add_node('a', x=float('nan'))", f"{VT}|{TT}"),
        ("add-node-duplicate", "g = nsil.Graph(); g.add_node('a'); g.add_node('a')", "GraphError"),
        ("add-edge-unknown", "nsil.Graph().add_edge('a', 'b', 'M')", "GraphError"),
        ("add-edge-label-int", "g = nsil.Graph(); g.add_node('a'); g.add_edge('a', 'a', 5)", TT),
        ("from-edges-pairs", "nsil.Graph.from_edges([('a', 'b')])", f"{VT}|{TT}"),
        ("from-edges-int", "nsil.Graph.from_edges(5)", TT),
        ("from-edges-str", "nsil.Graph.from_edges('abc')", f"{VT}|{TT}"),
        ("graph-attrs-list", "nsil.Graph(attrs=[1, 2])", TT),
        ("set-attrs-int", "g = nsil.Graph(); g.attrs = 5", TT),
        ("load-int", "nsil.Graph.load(5)", TT),
        ("load-missing", "nsil.Graph.load('nope.json')", "NsilError|FileNotFoundError"),
        ("from-json-bytes", "nsil.Graph.from_json(b'{}')", TT),
        ("from-json-none", "nsil.Graph.from_json(None)", TT),
        ("from-json-bad", "nsil.Graph.from_json('{')", "GraphFormatError"),
        ("node-attrs-missing", g + "g.node_attrs('zz')", "GraphError"),
        ("set-node-attrs-missing", g + "g.set_node_attrs('zz', a=1)", "GraphError"),
        ("edge-attrs-negative", g + "g.edge_attrs(-1)", "NsilError"),
        ("edge-attrs-huge", g + "g.edge_attrs(10**30)", "NsilError"),
        ("edge-attrs-str", g + "g.edge_attrs('0')", TT),
        ("successors-int", g + "g.successors(5)", TT),
        ("successors-missing", g + "g.successors('zz')", "GraphError"),
        ("out-edges-missing", g + "g.out_edges('zz')", "GraphError"),
        ("save-folder", g + "g.save('notes')", "NsilError|OSError"),
        ("save-dot-inside-file", g + "g.save_dot('sentinel.txt/x.dot')", "NsilError|OSError"),
        ("minimise-str", "nsil.minimise('hanoi23.json')", TT),
        ("minimise-none", "nsil.minimise(None)", TT),
        ("minimise-initial-int", g + "nsil.minimise(g, initial=5)", TT),
        ("minimise-initial-unhashable", g + "nsil.minimise(g, initial={g.nodes[0]: [1]})", TT),
        ("minimise-initial-unknown-node", g + "nsil.minimise(g, initial={'zz': 1})", "GraphError"),
        ("is-minimal-int", "nsil.is_minimal(5)", TT),
        ("bisimilar-str", g + "nsil.bisimilar(g, 'x')", TT),
        ("isomorphism-str", g + "nsil.isomorphism(g, 'x')", TT),
        ("isomorphic-none", "nsil.isomorphic(None, None)", TT),
        ("isomorphism-timeout-nan", g + "nsil.isomorphism(g, g, timeout=float('nan'))", VT),
        ("isomorphism-timeout-negative", g + "nsil.isomorphism(g, g, timeout=-1)", VT),
        ("isomorphism-timeout-str", g + "nsil.isomorphism(g, g, timeout='1')", TT),
        ("isomorphism-timeout-huge", g + "nsil.isomorphism(g, g, timeout=1e300)", "ok|" + VT),
    ]:
        cls = "panic" if name.endswith("huge") else "traceback"
        yield api(cls, f"api-{name}", code, expect=expect)
    learned = "from nsil.asp import LearnedDomain\n"
    for name, code, expect, cls in [
        ("entities-string", g + "nsil.learn_domain(g, entities='lamp')", TT, "silent-wrong-answer"),
        ("entities-ints", g + "nsil.learn_domain(g, entities=[1, 2, 3])", TT, "traceback"),
        ("entities-count", g + "nsil.learn_domain([g, g], entities=[['a'], ['b'], ['c']])", VT,
         "traceback"),
        ("graph-path", "nsil.learn_domain(str(F / 'hanoi23.json'))", TT, "traceback"),
        ("no-graphs", "nsil.learn_domain([])", VT, "traceback"),
        ("timeout-nan", g + "nsil.learn_domain(g, timeout=float('nan'))", VT, "range"),
        ("timeout-negative", g + "nsil.learn_domain(g, timeout=-1)", VT, "range"),
        ("timeout-huge", g + "nsil.learn_domain(g, timeout=1e300)", "ok|" + VT, "panic"),
        ("threads-0", g + "nsil.learn_domain(g, threads=0)", VT, "range"),
        ("threads-65", g + "nsil.learn_domain(g, threads=65)", VT, "range"),
        ("max-merged-negative", g + "nsil.learn_domain(g, max_merged=-1)", VT, "range"),
        ("max-missing-negative", g + "nsil.learn_domain(g, max_missing=-1)", VT, "range"),
        ("max-objects-0", "nsil.learn_domain(nsil.Graph.load(F / 'hanoi33-nohints.json'), "
         "max_objects=0)", VT, "range"),
        ("max-predicates-huge", g + "nsil.learn_domain(g, max_predicates=10**9)", VT, "range"),
        ("max-predicates-str", g + "nsil.learn_domain(g, max_predicates='4')", TT, "traceback"),
        ("hints-int", g + "nsil.learn_domain(g, hints=5)", TT, "traceback"),
        ("progress-int", g + "nsil.learn_domain(g, progress=5)", TT, "traceback"),
        ("fit-instance-str", learned + "nsil.fit_instance(LearnedDomain.load(F / "
         "'learned-hanoi23'), 'g.json')", TT, "traceback"),
        ("fit-instance-timeout-nan", learned + g + "nsil.fit_instance(LearnedDomain.load(F / "
         "'learned-hanoi23'), g, timeout=float('nan'))", VT, "range"),
        ("learned-load-missing", learned + "LearnedDomain.load('nope')",
         "NsilError|FileNotFoundError", "traceback"),
    ]:
        yield api(cls, f"api-learn-{name}", code, expect=expect)
    for name, change in _damaged_learned().items():
        yield api("traceback", f"api-learned-json-{name}",
                  learned + "LearnedDomain.load('L')", expect="NsilError+ValueError",
                  setup=steps(copy("learned-hanoi23", "L"), edit("L/learned.json", change)))
    yield api("data-loss", "api-dataset-here-foreign-folder",
              "from nsil.datasets import Dataset\nDataset('.', env='hanoi', mode='a')",
              expect="NsilError")
    yield api("data-loss", "api-dataset-foreign-folder",
              "from nsil.datasets import Dataset\nDataset('notes', env='hanoi', mode='a')",
              expect="NsilError")
    yield api("data-loss", "api-dataset-on-file",
              "from nsil.datasets import Dataset\nDataset('sentinel.txt', env='hanoi', mode='a')",
              expect="NsilError")
    yield api("traceback", "api-dataset-bad-mode",
              "from nsil.datasets import Dataset\nDataset('x.zarr', env='hanoi', mode='w')")
    yield api("traceback", "api-dataset-missing",
              "from nsil.datasets import Dataset\nDataset('nope.zarr')", expect="NsilError")
    yield api("traceback", "api-dataset-zarr-json-garbage",
              "from nsil.datasets import Dataset\nDataset('e.zarr')", expect="NsilError",
              setup=steps(copy("empty.zarr", "e.zarr"), write("e.zarr/zarr.json", "{garbage")))
    yield api("traceback", "api-dataset-zarr-json-no-attrs",
              "from nsil.datasets import Dataset\nlen(Dataset('e.zarr'))", expect="NsilError",
              setup=steps(copy("empty.zarr", "e.zarr"),
                          write("e.zarr/zarr.json", '{"zarr_format": 3, "node_type": "group"}')))


def _slug(value: str) -> str:
    """A Python literal as part of a case name: ``float('-inf')`` -> ``-inf``,
    ``'1'`` -> ``str-1``, ``[1]`` -> ``list-1``, ``2**70`` -> ``2pow70``,
    ``-1`` -> ``minus1``."""
    v = re.sub(r"float\('([^']*)'\)", r"\1", value).replace("**", "pow")
    if v.startswith("'"):
        v = "str-" + v.strip("'")
    elif v.startswith("["):
        v = "list-" + v.strip("[]")
    elif v.startswith("-"):
        v = "minus" + v[1:]
    return re.sub(r"[^a-z0-9.-]+", "-", v.lower()).strip("-") or "x"


def _damaged_learned() -> dict[str, Callable[[Path], None]]:
    """Ways to damage a ``learned.json``."""

    def rewrite(change: Callable[[Any], Any]) -> Callable[[Path], None]:
        def apply(p: Path) -> None:
            p.write_text(json.dumps(change(json.loads(p.read_text()))))

        return apply

    def drop(key: str) -> Callable[[Path], None]:
        return rewrite(lambda d: {k: v for k, v in d.items() if k != key})

    def wrong(key: str, value: Any) -> Callable[[Path], None]:
        return rewrite(lambda d: {**d, key: value})

    return {
        "not-json": lambda p: p.write_text("{not json"),
        "truncated": lambda p: p.write_bytes(p.read_bytes()[: p.stat().st_size // 2]),
        "non-utf8": lambda p: p.write_bytes(b"\xff\xfe" + p.read_bytes()),
        "array": lambda p: p.write_text("[]"),
        "empty-object": lambda p: p.write_text("{}"),
        "missing-actions": drop("actions"),
        "missing-predicates": drop("predicates"),
        "missing-instances": drop("instances"),
        "actions-string": wrong("actions", "MOVE"),
        "predicates-numbers": wrong("predicates", [1, 2]),
        "name-number": wrong("name", 5),
        "folder": _to_folder,
    }


# --- robosuite and torch commands -----------------------------------------------------


def _zarr_chunk(root: Path, array: str) -> Path:
    return next(p for p in sorted((root / "episodes").rglob("*")) if p.is_file()
                and array in p.parts and "c" in p.parts)


def _episode(root: Path) -> Path:
    return next(p for p in sorted((root / "episodes").iterdir()) if p.is_dir())


def _damaged_datasets() -> dict[str, Callable[[Path], None]]:
    def delete_chunk(p: Path) -> None:
        _zarr_chunk(p, "actions").unlink()

    def truncate_chunk(p: Path) -> None:
        c = _zarr_chunk(p, "actions")
        c.write_bytes(c.read_bytes()[:7])

    def garbage_root(p: Path) -> None:
        (p / "zarr.json").write_text("{garbage")

    def no_format(p: Path) -> None:
        meta = json.loads((p / "zarr.json").read_text())
        meta.get("attributes", {}).pop("format", None)
        (p / "zarr.json").write_text(json.dumps(meta))

    def episode_json(p: Path) -> None:
        (_episode(p) / "zarr.json").write_text("[]")

    def no_obs(p: Path) -> None:
        shutil.rmtree(_episode(p) / "obs")

    def no_actions(p: Path) -> None:
        shutil.rmtree(_episode(p) / "actions")

    def label_number(p: Path) -> None:
        meta_path = _episode(p) / "zarr.json"
        meta = json.loads(meta_path.read_text())
        meta["attributes"]["label"] = 5
        meta["attributes"]["entities"] = "disk1"
        meta_path.write_text(json.dumps(meta))

    return {
        "deleted-chunk": delete_chunk, "truncated-chunk": truncate_chunk,
        "zarr-json-garbage": garbage_root, "no-format": no_format,
        "episode-json-array": episode_json, "no-obs": no_obs, "no-actions": no_actions,
        "label-number": label_number,
    }


def heavy_cases() -> Iterable[Case]:
    envs_opts = {
        "unknown": ("traceback", "unknown=1"),
        "disks-four": ("traceback", "disks=four"),
        "disks-99": ("range", "disks=99"),
        "disks-0": ("range", "disks=0"),
        "disks-2.5": ("traceback", "disks=2.5"),
        "disks-true": ("traceback", "disks=true"),
        "disks-list": ("traceback", "disks=[3]"),
        "peg-jitter-nan": ("range", "peg_jitter=nan"),
        "peg-jitter-negative": ("range", "peg_jitter=-1"),
        "peg-jitter-huge": ("range", "peg_jitter=1e300"),
        "pegs-1": ("range", "pegs=1"),
        "no-value": ("traceback", "disks="),
        "no-equals": ("traceback", "disks"),
        "control-freq-0": ("range", "control_freq=0"),
    }
    H = {"heavy": True, "kill": 120.0}
    for name, (cls, kv) in envs_opts.items():
        yield cli(cls, f"demos-set-{name}", "demos", "hanoi", "-n", "1", "-o", "ds.zarr",
                  "--set", kv, **H)
    for name in ("unknown", "disks-four", "disks-99", "peg-jitter-nan", "no-equals"):
        cls, kv = envs_opts[name]
        yield cli(cls, f"explore-set-{name}", "explore", "hanoi", "-o", "g.json", "--set", kv,
                  **H)
    for value, expect in {"-3": "2", "0": "0|2", "junk": "2", "1e3": "2"}.items():
        yield cli("range", f"demos-n-{_slug(value)}", "demos", "hanoi", "-n", value,
                  "-o", "ds.zarr",
                  expect=expect, **H)
    for value in ("junk", "-1", "1.5", "18446744073709551616"):
        yield cli("range", f"demos-seed-{_slug(value)}", "demos", "hanoi", "-n", "1",
                  "-o", "ds.zarr",
                  "--seed", value, **H)
    for opt in ("--noise-mean", "--noise-std", "--noise-miss"):
        for value in ("nan", "-1", "inf"):
            yield cli("range", f"demos{opt[1:]}-{_slug(value)}", "demos", "hanoi", "-n", "1",
                      "-o", "ds.zarr", opt, value, **H)
    yield cli("traceback", "demos-skill-unknown", "demos", "hanoi", "--skill", "FLY", "-n", "1",
              "-o", "ds.zarr", **H)
    no_work = stdout_lacks("wrote", "refused only after the work")
    for name, target, setup in [
        ("dot", ".", None),
        ("foreign-folder", "notes", None),
        ("file", "sentinel.txt", None),
        ("symlink", "link", link("link", "notes")),
        ("other-env", "e.zarr", steps(copy("empty.zarr", "e.zarr"),
                                      edit("e.zarr/zarr.json", _other_env))),
        ("inside-a-file", "sentinel.txt/ds.zarr", None),
    ]:
        yield cli("data-loss", f"demos-o-{name}", "demos", "hanoi", "-n", "1", "-o", target,
                  setup=setup, check=no_work, **H)
        yield cli("data-loss", f"explore-dataset-{name}", "explore", "hanoi", "-o", "g.json",
                  "--dataset", target, setup=setup, check=no_work, **H)
    yield cli("data-loss", "explore-o-dot", "explore", "hanoi", "-o", ".", check=no_work, **H)
    yield cli("data-loss", "explore-o-folder", "explore", "hanoi", "-o", "notes", check=no_work,
              **H)
    yield cli("data-loss", "explore-o-fifo", "explore", "hanoi", "-o", "pipe", setup=fifo("pipe"),
              check=no_work, **H)
    yield cli("data-loss", "explore-pairs-file", "explore", "hanoi", "-o", "g.json", "--matcher",
              "ask", "--pairs", "sentinel.txt", check=no_work, **H)
    yield cli("traceback", "explore-from-missing", "explore", "-o", "g.json", "--from-dataset",
              "nope.zarr", **H)
    yield cli("traceback", "explore-from-foreign-folder", "explore", "-o", "g.json",
              "--from-dataset", "notes", **H)
    for name, damage in _damaged_datasets().items():
        yield cli("traceback", f"explore-from-{name}", "explore", "-o", "g.json",
                  "--from-dataset", "ds.zarr", setup=steps(copy("ds.zarr", "ds.zarr"),
                                                           edit("ds.zarr", damage)), **H)
    yield cli("interrupt", "demos-ctrl-c", "demos", "hanoi", "-n", "50", "-o", "ds.zarr",
              expect="130|1|2", interrupt=15.0, allow_new=("ds.zarr",), **H)
    yield cli("interrupt", "explore-ctrl-c", "explore", "hanoi", "-o", "g.json",
              "--dataset", "ds.zarr", expect="130|1|2", interrupt=15.0, allow_new=("ds.zarr",),
              check=absent("g.json", "an interrupted exploration wrote its graph"), **H)

    # nsil train
    TR = ("train", "{F}/ds.zarr", "--domain", "{F}/learned-robot", "-o", "skills", "--iterations",
          "2", "--rotations", "0", "--threads", "1")
    no_train = stdout_lacks("wrote", "trained before refusing")
    for name, extra, cls in [
        ("device-cuda", ("--device", "cuda"), "traceback"),
        ("device-tpu", ("--device", "tpu"), "traceback"),
        ("device-empty", ("--device", ""), "traceback"),
        ("threads-negative", ("--threads", "-1"), "range"),
        ("threads-junk", ("--threads", "x"), "range"),
        ("policy-no-equals", ("--policy", "width"), "traceback"),
        ("policy-unknown", ("--policy", "nonsense=1"), "traceback"),
        ("policy-width-negative", ("--policy", "width=-3"), "range"),
        ("policy-lr-junk", ("--policy", "lr=abc"), "traceback"),
        ("policy-lr-nan", ("--policy", "lr=nan"), "range"),
        ("iterations-negative", ("--iterations", "-5"), "range"),
        ("iterations-0", ("--iterations", "0"), "range"),
        ("rotations-negative", ("--rotations", "-1"), "range"),
        ("seed-junk", ("--seed", "x"), "range"),
        ("labels-unknown", ("--labels", "FLY"), "silent-wrong-answer"),
    ]:
        yield cli(cls, f"train-{name}", *TR, *extra, check=no_train, **H)
    yield cli("silent-wrong-answer", "train-empty-dataset", "train", "{F}/empty.zarr", "--domain",
              "{F}/learned-robot", "-o", "skills", check=no_train, **H)
    yield cli("traceback", "train-domain-lacks-skill", "train", "{F}/ds.zarr", "--domain",
              "{F}/learned-push", "-o", "skills", check=no_train, **H)
    yield cli("traceback", "train-domain-missing", "train", "{F}/ds.zarr", "--domain", "nope",
              "-o", "skills", **H)
    yield cli("traceback", "train-dataset-missing", "train", "nope.zarr", "--domain",
              "{F}/learned-robot", "-o", "skills", **H)
    yield cli("traceback", "train-dataset-is-file", "train", "sentinel.txt", "--domain",
              "{F}/learned-robot", "-o", "skills", **H)
    for name, damage in _damaged_datasets().items():
        yield cli("traceback", f"train-dataset-{name}", "train", "ds.zarr", "--domain",
                  "{F}/learned-robot", "-o", "skills", "--iterations", "2", "--rotations", "0",
                  setup=steps(copy("ds.zarr", "ds.zarr"), edit("ds.zarr", damage)), check=no_train,
                  **H)
    for name in ("not-json", "missing-actions", "actions-string"):
        yield cli("traceback", f"train-learned-json-{name}", "train", "{F}/ds.zarr", "--domain",
                  "L", "-o", "skills",
                  setup=steps(copy("learned-robot", "L"), edit("L/learned.json",
                                                                _damaged_learned()[name])), **H)
    for name, target, setup in [
        ("foreign-folder", "notes", None),
        ("file", "sentinel.txt", None),
        ("fifo", "pipe", fifo("pipe")),
        ("dot", ".", None),
    ]:
        yield cli("data-loss", f"train-o-{name}", *TR[:5], target, *TR[6:], setup=setup,
                  check=no_train, **H)
    yield cli("interrupt", "train-ctrl-c", *TR[:7], "100000", *TR[8:], expect="130|1|2",
              interrupt=25.0, allow_new=("skills",),
              check=absent("skills/skills.json", "an interrupted training wrote its index"), **H)

    # nsil run
    RUN = ("run", "hanoi", "--domain", "{F}/learned-robot", "--graph", "{F}/robot-graph.json",
           "--skills", "{SKILLS}", "--task", "{START}")
    no_run = stdout_lacks("episode 1", "ran episodes before refusing")
    for name, extra, cls in [
        ("episodes-negative", ("--episodes", "-1"), "range"),
        ("episodes-0", ("--episodes", "0"), "range"),
        ("episodes-junk", ("--episodes", "x"), "range"),
        ("seed-junk", ("--seed", "x"), "range"),
        ("set-unknown", ("--set", "unknown=1"), "traceback"),
        ("set-disks-four", ("--set", "disks=four"), "traceback"),
        ("json-folder", ("--json", "notes"), "data-loss"),
        ("json-fifo", ("--json", "pipe"), "data-loss"),
        ("json-inside-a-file", ("--json", "sentinel.txt/r.json"), "data-loss"),
        ("pictures-without-json", ("--pictures",), "traceback"),
        ("pictures-folder-a-file", ("--json", "r.json", "--pictures"), "data-loss"),
    ]:
        setup = {"json-fifo": fifo("pipe"),
                 "pictures-folder-a-file": write("r-pictures", "mine")}.get(name)
        yield cli(cls, f"run-{name}", *RUN, *extra, setup=setup, check=no_run, **H)
    yield cli("traceback", "run-task-unknown", *RUN[:-1], "nowhere", check=no_run, **H)
    yield cli("traceback", "run-graph-bad", *RUN[:4], "--graph", "g.json", *RUN[6:],
              setup=write("g.json", "{"), **H)
    for name in ("not-json", "empty-object", "missing-actions", "predicates-numbers"):
        yield cli("traceback", f"run-learned-json-{name}", *RUN[:2], "--domain", "L", *RUN[4:],
                  setup=steps(copy("learned-robot", "L"), edit("L/learned.json",
                                                                _damaged_learned()[name])), **H)
    for name, damage in _damaged_skills().items():
        yield cli("traceback", f"run-skills-{name}", *RUN[:6], "--skills", "S", *RUN[8:],
                  setup=steps(_copy_skills("S"), edit("S", damage)), check=no_run, **H)
    yield cli("interrupt", "run-ctrl-c", *RUN[:-1], "{GOAL}", "--episodes", "5",
              expect="130|1|2", interrupt=25.0,
              **H)

    # Python API equivalents that import robosuite or torch.
    for name, kw, expect in [
        ("disks-str", "disks='four'", TT), ("disks-99", "disks=99", VT),
        ("disks-bool", "disks=True", TT), ("unknown", "bogus=1", "NsilError"),
        ("peg-jitter-nan", "peg_jitter=float('nan')", VT),
    ]:
        yield api("traceback", f"api-make-hanoi-{name}",
                  f"from nsil import envs\nenvs.make('hanoi', {kw})", expect=expect, **H)
    yield api("traceback", "api-make-unknown-env", "from nsil import envs\nenvs.make('moon')", **H)
    for name, kw in [("width-negative", "width=-3"), ("iterations-0", "iterations=0"),
                     ("lr-nan", "lr=float('nan')"), ("unknown", "nonsense=1")]:
        yield api("range", f"api-policy-config-{name}",
                  f"from nsil.policy import PolicyConfig\nPolicyConfig({kw})",
                  expect="NsilError", **H)
    yield api("silent-wrong-answer", "api-train-no-episodes",
              "from nsil.asp import LearnedDomain\nfrom nsil.skills.library import train_skills\n"
              "train_skills([], LearnedDomain.load(F / 'learned-robot'), folder='skills')", **H)
    for name, damage in _damaged_skills().items():
        yield api("traceback", f"api-skills-{name}",
                  "from nsil.skills.library import SkillLibrary\nSkillLibrary.load('S', 'cpu')",
                  expect="CheckpointError", setup=steps(_copy_skills("S"), edit("S", damage)),
                  **H)
    for name, damage in list(_damaged_datasets().items())[:4]:
        yield api("traceback", f"api-dataset-read-{name}",
                  "from nsil.datasets import Dataset\nlist(Dataset('ds.zarr'))", expect="NsilError",
                  setup=steps(copy("ds.zarr", "ds.zarr"), edit("ds.zarr", damage)), **H)
    yield api("traceback", "api-checkpoint-runs-code", """
              import pickle, torch
              class Evil:
                  def __reduce__(self):
                      return (open, ('pwned.txt', 'w'))
              import os
              os.makedirs('S', exist_ok=True)
              torch.save({'x': Evil()}, 'S/policy.pt')
              from nsil.policy import DiffusionPolicy
              try:
                  DiffusionPolicy.load('S', 'cpu')
              finally:
                  check(not os.path.exists('pwned.txt'), 'loading a checkpoint ran its code')""",
              expect="CheckpointError", allow_new=("S",), **H)


def _other_env(p: Path) -> None:
    meta = json.loads(p.read_text())
    meta["attributes"]["env"] = "stack"
    p.write_text(json.dumps(meta))


def _copy_skills(rel: str) -> Setup:
    def setup(work: Path, fixtures: Path) -> None:
        from hostile.fixtures import robot_data

        shutil.copytree(robot_data() / "skills", work / rel)

    return setup


def _damaged_skills() -> dict[str, Callable[[Path], None]]:
    def index(change: Callable[[Any], Any]) -> Callable[[Path], None]:
        def apply(p: Path) -> None:
            f = p / "skills.json"
            f.write_text(json.dumps(change(json.loads(f.read_text()))))

        return apply

    def policy(p: Path) -> Path:
        return p / "MOVE" / "step1" / "policy.pt"

    def first_step(d: Any) -> Any:
        return d["skills"]["MOVE"]["steps"][0]

    def step_drop(key: str) -> Callable[[Path], None]:
        def change(d: Any) -> Any:
            d["skills"]["MOVE"]["steps"][0].pop(key)
            return d

        return index(change)

    return {
        "not-json": lambda p: (p / "skills.json").write_text("{oops"),
        "no-index": lambda p: (p / "skills.json").unlink(),
        "empty-object": lambda p: (p / "skills.json").write_text("{}"),
        "skills-list": index(lambda d: {**d, "skills": []}),
        "step-without-free": step_drop("free"),
        "step-without-index": step_drop("index"),
        "held-strings": index(lambda d: (first_step(d).update(held={"x": "y"}), d)[1]),
        "checkpoint-deleted": lambda p: policy(p).unlink(),
        "checkpoint-truncated": lambda p: policy(p).write_bytes(policy(p).read_bytes()[:100]),
        "checkpoint-garbage": lambda p: policy(p).write_bytes(b"garbage" * 100),
        "termination-deleted": lambda p: (p / "MOVE" / "step3" / "termination.pt").unlink(),
    }


def all_cases() -> list[Case]:
    """Every case, in report order; names are unique."""
    cases = [
        *planning_cases(), *validate_cases(), *graph_cases(), *learn_cases(), *limit_cases(),
        *api_cases(), *heavy_cases(),
    ]
    seen: set[str] = set()
    for c in cases:
        if c.name in seen:
            raise ValueError(f"duplicate case name {c.name}")
        seen.add(c.name)
    return cases
