"""Runs one hostile case in a subprocess, in a fresh working folder with sentinel files,
and checks what a safe nsil must guarantee: no traceback or panic text, the right exit
status (or exception class), no data loss, no partial output, time limits and Ctrl-C."""

from __future__ import annotations

import contextlib
import fnmatch
import hashlib
import json
import os
import re
import shutil
import signal
import stat
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hostile.case import Case, Outcome

SENTINELS = {
    "sentinel.txt": b"do not touch: a file of the user's\n",
    ".hidden-sentinel": b"hidden, also the user's\n",
    "notes/keep.md": b"# the user's notes\n",
    "notes/deep/data.bin": bytes(range(256)) * 4,
}
"""Files every working folder starts with; they must survive every case byte for byte."""

TRACEBACK = "Traceback (most recent call last)"
PANIC = ("panicked at", "RUST_BACKTRACE", "stack backtrace", "has overflowed its stack",
         "memory allocation of", "fatal runtime error", "Fatal Python error")
INTERNAL = "internal error"
"""How nsil reports a bug of its own: never the right answer to a hostile input."""
TEMPORARY = (".*.tmp*", "*.tmp", "*.partial")
"""Names of temporary files nsil must never leave behind (``.partial`` folders are checked
for content: a dataset keeps an empty one)."""
NOISE = re.compile(r"^\[robosuite (WARNING|INFO)\]")
"""Third-party lines on stderr not counted against the one-line error rule."""

FILE_MODE, DIR_MODE, UMASK = 0o644, 0o755, 0o022
LIGHT_MEMORY = 6 << 30
"""Address-space limit of a case that imports neither torch nor robosuite: a grounding
explosion fails instead of taking the shared machine's memory."""

API_RUNNER = r'''
import json, sys, time, traceback
from pathlib import Path

code_path, fixtures, work, out = sys.argv[1:5]


class HarnessCheck(Exception):
    pass


def check(cond, why):
    if not cond:
        raise HarnessCheck(why)


result = {}
t0 = None
try:
    import nsil

    ns = {"nsil": nsil, "F": Path(fixtures), "W": Path(work), "check": check, "Path": Path}
    code = compile(Path(code_path).read_text(), "<case>", "exec")
    t0 = time.perf_counter()
    exec(code, ns)
    result["outcome"] = "ok"
    if "result" in ns:
        result["value"] = repr(ns["result"])[:300]
except HarnessCheck as e:
    result.update(outcome="check", message=str(e))
except BaseException as e:
    frames = traceback.extract_tb(e.__traceback__)
    result.update(
        outcome="raised",
        type=f"{type(e).__module__}.{type(e).__qualname__}",
        mro=[c.__name__ for c in type(e).__mro__],
        message=str(e)[:500],
        where=[f"{f.filename}:{f.lineno} in {f.name}" for f in frames][-3:],
    )
result["seconds"] = time.perf_counter() - t0 if t0 is not None else 0.0
Path(out).write_text(json.dumps(result))
'''


@dataclass
class Settings:
    """How cases are run: where the fixtures are, the measured process start-up, and the
    slack allowed over a time limit (1 s by the issue) and after SIGINT."""

    fixtures: Path
    names: dict[str, str]
    startup: float
    slack: float = 1.0
    interrupt_within: float = 1.0
    interrupt_slack: float = 0.5
    tmp: Path = field(default_factory=lambda: Path(tempfile.gettempdir()))
    keep: bool = False


@dataclass
class Result:
    """A case's verdict: ``reasons`` is empty when it passed; ``kinds`` tags each reason."""

    case: Case
    reasons: list[str]
    kinds: list[str]
    rc: int | None
    seconds: float
    stdout: str
    stderr: str
    api: dict[str, Any] | None
    notes: list[str]

    @property
    def passed(self) -> bool:
        return not self.reasons

    def head(self, lines: int = 4) -> list[str]:
        """The first lines of the case's output (stderr first), for the report."""
        err = [x for x in self.stderr.splitlines() if x.strip() and not NOISE.match(x)]
        out = [f"stderr: {x}" for x in err][:lines]
        out += [f"stdout: {x}" for x in self.stdout.splitlines() if x.strip()][:lines]
        if self.api:
            out.append("api: " + json.dumps(self.api)[:400])
        return [x[:240] for x in out]

    def to_json(self) -> dict[str, Any]:
        c = self.case
        return {
            "class": c.cls, "name": c.name, "kind": c.kind, "command": c.command(),
            "expect": c.expect, "passed": self.passed, "reasons": self.reasons,
            "kinds": self.kinds, "rc": self.rc, "seconds": round(self.seconds, 3),
            "limit": c.limit, "interrupt": c.interrupt, "heavy": c.heavy, "note": c.note,
            "notes": self.notes, "output": self.head(8), "api": self.api,
        }


# --- the working folder -----------------------------------------------------------------


def _entry(path: Path) -> tuple[Any, ...]:
    st = path.lstat()
    if stat.S_ISLNK(st.st_mode):
        return ("link", os.readlink(path))
    if stat.S_ISREG(st.st_mode):
        return ("file", hashlib.sha256(path.read_bytes()).hexdigest(), st.st_size)
    if stat.S_ISDIR(st.st_mode):
        return ("dir",)
    if stat.S_ISFIFO(st.st_mode):
        return ("fifo",)
    if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode):
        return ("device", st.st_rdev)
    return ("other", stat.S_IFMT(st.st_mode))


def snapshot(root: Path) -> dict[str, tuple[Any, ...]]:
    """Every path under ``root`` (symbolic links not followed) and what it is: a file's
    content hash, a link's target, a device's number."""
    out: dict[str, tuple[Any, ...]] = {}

    def walk(d: Path) -> None:
        for child in sorted(d.iterdir()):
            rel = str(child.relative_to(root))
            out[rel] = _entry(child)
            if out[rel][0] == "dir":
                walk(child)

    walk(root)
    return out


def stat_snapshot(root: Path) -> dict[str, tuple[int, int, int]]:
    """A cheap fingerprint of a read-only folder: type, size and modification time."""
    out = {}
    for dirpath, dirnames, filenames in os.walk(root):
        for name in dirnames + filenames:
            p = Path(dirpath) / name
            st = p.lstat()
            out[str(p.relative_to(root))] = (stat.S_IFMT(st.st_mode), st.st_size, st.st_mtime_ns)
    return out


def _matches(rel: str, patterns: tuple[str, ...]) -> bool:
    return any(rel == p or fnmatch.fnmatch(rel, p) or rel.startswith(p.rstrip("/") + "/")
               for p in patterns)


def _prepare(case: Case, base: Path, settings: Settings) -> Path:
    work = base / "work"
    work.mkdir()
    for rel, data in SENTINELS.items():
        p = work / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(data)
    if case.setup is not None:
        case.setup(work, settings.fixtures)
    return work


def _expand(text: str, names: dict[str, str]) -> str:
    for key, value in names.items():
        text = text.replace("{" + key + "}", value)
    return text


# --- running --------------------------------------------------------------------------


def _limits(heavy: bool) -> Any:
    def apply() -> None:
        os.umask(UMASK)
        if not heavy:
            import resource

            resource.setrlimit(resource.RLIMIT_AS, (LIGHT_MEMORY, LIGHT_MEMORY))

    return apply


def child_env() -> dict[str, str]:
    """The environment of a case: the user's, without a backtrace request, one thread per
    numeric library (the machine is shared), no colours."""
    env = dict(os.environ)
    env.pop("RUST_BACKTRACE", None)
    env.update(
        OMP_NUM_THREADS="1", MKL_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", NO_COLOR="1",
        TERM="dumb", COLUMNS="120", PYTHONUNBUFFERED="1", PYTHONDONTWRITEBYTECODE="1",
    )
    return env


def _kill_group(pid: int, sig: int) -> None:
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(pid, sig)


def run_case(case: Case, settings: Settings) -> Result:
    """Runs ``case`` once and checks it (see the module docstring)."""
    base = Path(tempfile.mkdtemp(prefix="hostile-", dir=settings.tmp))
    try:
        return _run(case, settings, base)
    finally:
        if not settings.keep:
            shutil.rmtree(base, ignore_errors=True)


def _run(case: Case, settings: Settings, base: Path) -> Result:
    reasons: list[str] = []
    kinds: list[str] = []
    notes: list[str] = []

    def fail(kind: str, why: str) -> None:
        kinds.append(kind)
        reasons.append(why)

    try:
        work = _prepare(case, base, settings)
    except Exception as e:  # a fixture this case needs is missing: not nsil's failure
        return Result(case, [f"setup failed: {type(e).__name__}: {e}"], ["setup"], None, 0.0,
                      "", "", None, [])
    before = snapshot(work)
    fixtures_before = stat_snapshot(settings.fixtures)
    names = {**settings.names, "W": str(work)}
    result_file = base / "result.json"
    if case.argv is not None:
        cmd = [sys.executable, "-m", "nsil", *(_expand(a, names) for a in case.argv)]
    else:
        runner = base / "api_runner.py"
        runner.write_text(API_RUNNER)
        code = base / "case.py"
        code.write_text(_expand(case.code or "", names))
        cmd = [sys.executable, str(runner), str(code), str(settings.fixtures), str(work),
               str(result_file)]
    kill_after = case.kill
    if case.limit is not None:
        kill_after = min(kill_after, case.limit + 15)
    if case.interrupt is not None:
        kill_after = min(kill_after, case.interrupt + 10)
    out_path, err_path = base / "stdout", base / "stderr"
    signalled: float | None = None
    hung = early = False
    with out_path.open("wb") as out, err_path.open("wb") as err:
        t0 = time.monotonic()
        p = subprocess.Popen(
            cmd, cwd=work, stdout=out, stderr=err, stdin=subprocess.DEVNULL,
            env=child_env(), start_new_session=True, preexec_fn=_limits(case.heavy),
        )
        try:
            if case.interrupt is not None:
                try:
                    p.wait(timeout=case.interrupt)
                    early = True
                except subprocess.TimeoutExpired:
                    _kill_group(p.pid, signal.SIGINT)
                    signalled = time.monotonic()
            p.wait(timeout=max(0.1, kill_after - (time.monotonic() - t0)))
        except subprocess.TimeoutExpired:
            hung = True
            _kill_group(p.pid, signal.SIGKILL)
            p.wait()
        t1 = time.monotonic()
        _kill_group(p.pid, signal.SIGKILL)  # anything it left running
    rc = p.returncode
    seconds = t1 - t0
    stdout = out_path.read_text(errors="replace")
    stderr = err_path.read_text(errors="replace")
    api: dict[str, Any] | None = None
    if case.kind == "api" and result_file.exists():
        api = json.loads(result_file.read_text())

    text = stdout + stderr
    if TRACEBACK in text:
        fail("traceback", "printed a Python traceback")
    panics = [m for m in PANIC if m in text]
    if panics:
        fail("panic", f"printed panic/abort text ({', '.join(repr(m) for m in panics)})")
    if INTERNAL in text:
        fail("internal", "reported an internal error (a bug in nsil, not an answer)")
    if hung:
        fail("hung", f"still running after {kill_after:.0f} s: killed")
    elif rc is not None and rc < 0 and not (signalled and rc == -signal.SIGINT):
        fail("died", f"killed by signal {-rc} ({signal.Signals(-rc).name})")

    ok = False
    if not hung:
        ok = _check_result(case, rc, stdout, stderr, api, signalled, fail, notes)
    if case.interrupt is not None:
        if early:
            fail("interrupt", f"finished before the interrupt at {case.interrupt} s (exit {rc}): "
                 "the case is not long enough")
        elif signalled is not None and not hung:
            after = t1 - signalled
            bound = settings.interrupt_within + settings.interrupt_slack
            if after > bound:
                fail("interrupt", f"exited {after:.2f} s after SIGINT (bound {bound:.2f} s)")
            notes.append(f"exited {after:.2f} s after SIGINT")
    if case.limit is not None and not hung:
        if case.kind == "cli":
            took, bound = seconds, case.limit + settings.slack + settings.startup
        else:
            took = float(api.get("seconds", seconds)) if api else seconds
            bound = case.limit + settings.slack
        if took > bound:
            fail("time", f"took {took:.2f} s with a limit of {case.limit:g} s "
                 f"(bound {bound:.2f} s)")
        notes.append(f"took {took:.2f} s (limit {case.limit:g} s, bound {bound:.2f} s)")

    after_snap = snapshot(work)
    _check_files(case, before, after_snap, work, ok, fail)
    if stat_snapshot(settings.fixtures) != fixtures_before:
        fail("data-loss", "changed the read-only fixtures folder")
    if case.check is not None and not hung:
        why = case.check(Outcome(work, rc, stdout, stderr, seconds, api))
        if why:
            fail("check", why)
    return Result(case, reasons, kinds, rc, seconds, stdout, stderr, api, notes)


def _check_result(
    case: Case,
    rc: int | None,
    stdout: str,
    stderr: str,
    api: dict[str, Any] | None,
    signalled: float | None,
    fail: Any,
    notes: list[str],
) -> bool:
    """Checks the exit status or exception against ``case.expect``; returns whether the
    command succeeded (exit 0, or an API call that returned)."""
    options = case.expect.split("|")
    if case.kind == "cli":
        lines = [x for x in stderr.splitlines() if x.strip()]
        if signalled is not None and rc in (130, -signal.SIGINT):
            return False
        if str(rc) not in options:
            last = lines[-1][:200] if lines else "(nothing on stderr)"
            fail("exit", f"exit {rc}, expected {case.expect}: {last}")
        if rc not in (0, None) and not (case.answer and rc == 1 and not lines):
            if not lines or not lines[-1].startswith("nsil: "):
                last = lines[-1][:200] if lines else "(nothing on stderr)"
                fail("message", f"failed without an `nsil: ` line last on stderr: {last}")
            extra = [x for x in lines[:-1] if not NOISE.match(x)]
            if extra:
                notes.append(f"{len(extra)} more stderr line(s): {extra[0][:120]}")
        return rc == 0
    if api is None:
        fail("died", f"the Python process ended (exit {rc}) without a result")
        return False
    outcome = api.get("outcome")
    if outcome == "check":
        fail("check", f"wrong answer: {api.get('message')}")
        return False
    if outcome == "ok":
        if "ok" not in options:
            fail("exit", f"returned ({api.get('value', 'no value')}), expected {case.expect}")
        return True
    mro = set(api.get("mro", []))
    wanted = [o.split("+") for o in options if o != "ok"]
    if not any(all(n in mro for n in names) for names in wanted):
        ours = "NsilError" in mro or "KeyboardInterrupt" in mro
        tag = "" if ours else " (not an nsil.errors exception)"
        fail("exception", f"raised {api.get('type')}{tag}: {api.get('message', '')[:160]}; "
             f"expected {case.expect}")
    return False


def _check_files(
    case: Case,
    before: dict[str, tuple[Any, ...]],
    after: dict[str, tuple[Any, ...]],
    work: Path,
    ok: bool,
    fail: Any,
) -> None:
    for rel, entry in before.items():
        replaceable = ok and _matches(rel, case.outputs)
        if rel not in after:
            if not replaceable:
                fail("data-loss", f"deleted {rel} ({entry[0]})")
        elif after[rel] != entry and not replaceable:
            was, now = entry[0], after[rel][0]
            what = "content changed" if was == now == "file" else f"{was} became {now}"
            fail("data-loss", f"{rel}: {what}")
    new = [rel for rel in after if rel not in before]
    for rel in new:
        name = rel.rsplit("/", 1)[-1]
        if name != ".partial" and any(fnmatch.fnmatch(name, p) for p in TEMPORARY):
            fail("temp-file", f"left a temporary file {rel}")
    for rel, entry in after.items():
        if rel.rsplit("/", 1)[-1] == ".partial" and entry[0] == "dir":
            left = [r for r in after if r.startswith(rel + "/")]
            if left:
                fail("temp-file", f"left partial output in {rel}: {left[0]}")
    if not ok:
        created = [rel for rel in new if not _matches(rel, case.allow_new)]
        tops = sorted({rel for rel in created if not any(rel.startswith(o + "/") for o in created)})
        if tops:
            fail("partial-output", f"failed but created {', '.join(tops[:4])}")
        return
    for rel in new:
        st = (work / rel).lstat()
        want = {stat.S_IFREG: FILE_MODE, stat.S_IFDIR: DIR_MODE}.get(stat.S_IFMT(st.st_mode))
        if want is not None and stat.S_IMODE(st.st_mode) != want:
            fail("mode", f"wrote {rel} with mode {stat.S_IMODE(st.st_mode):o}, not {want:o} "
                 f"(umask {UMASK:03o})")
            break


def measure_startup(repeat: int = 3) -> float:
    """Seconds to start ``nsil --version`` (the best of ``repeat``): the process start-up
    added to every CLI time limit."""
    best = float("inf")
    for _ in range(repeat):
        t = time.monotonic()
        subprocess.run([sys.executable, "-m", "nsil", "--version"], capture_output=True,
                       env=child_env(), check=False)
        best = min(best, time.monotonic() - t)
    return best
