"""Hostile inputs against nsil (issue 16): runs every case of tests/hostile/cases.py in a
subprocess, in a fresh working folder with sentinel files, and prints a table
``class | cases | passed | failed`` and every failure with its reason.

Each case checks: no Python traceback and no Rust panic text; the documented exit status
with an ``nsil: `` line last on stderr (or, for the Python API, an ``nsil.errors``
exception of the right kind); sentinel and pre-existing output files byte-identical, no
temporary files left, nothing created by a failing command, new files following the umask;
time limits within 1 s plus the process start-up (measured here); and Ctrl-C obeyed within
1 s. Cases with a time limit or an interrupt run one at a time after the others, so that
their timings are not disturbed by a parallel case.

    python scripts/hostile_inputs.py --fast            # no robosuite or torch commands
    python scripts/hostile_inputs.py --json out.json   # everything (takes a while)
    python scripts/hostile_inputs.py --only data-loss -k plan
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import threading
import time
from collections import Counter
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

from hostile.case import CLASSES, Case  # noqa: E402
from hostile.cases import all_cases  # noqa: E402
from hostile.fixtures import build_heavy, build_light, names  # noqa: E402
from hostile.runner import Result, Settings, measure_startup, run_case, snapshot  # noqa: E402


def _select(args: argparse.Namespace) -> list[Case]:
    cases = all_cases()
    if args.only:
        wanted = {c for item in args.only for c in item.split(",")}
        unknown = wanted - set(CLASSES)
        if unknown:
            raise SystemExit(f"unknown class {', '.join(sorted(unknown))}; "
                             f"classes: {', '.join(CLASSES)}")
        cases = [c for c in cases if c.cls in wanted]
    if args.fast:
        cases = [c for c in cases if not c.heavy]
    if args.k:
        cases = [c for c in cases if any(k in c.name for k in args.k)]
    return cases


def _run_all(cases: list[Case], settings: Settings, jobs: int) -> list[Result]:
    """Untimed cases ``jobs`` at a time, then the timed ones alone."""
    timed = [c for c in cases if c.limit is not None or c.interrupt is not None]
    untimed = [c for c in cases if c not in timed]
    results: dict[str, Result] = {}
    lock = threading.Lock()
    start = time.monotonic()
    total = len(cases)

    def one(case: Case) -> None:
        r = run_case(case, settings)
        with lock:
            results[case.name] = r
            done = len(results)
            elapsed = time.monotonic() - start
            rate = done / elapsed
            eta = (total - done) / rate if rate else 0.0
            verdict = "ok  " if r.passed else "FAIL"
            print(f"[{done}/{total}] {rate:.2f} cases/s, ETA {eta:.0f} s: {verdict} "
                  f"{case.cls}/{case.name} ({r.seconds:.1f} s)", file=sys.stderr, flush=True)

    with ThreadPoolExecutor(max_workers=jobs) as pool:
        list(pool.map(one, untimed))
    for case in timed:
        one(case)
    return [results[c.name] for c in cases]


def _table(results: list[Result]) -> str:
    rows = ["class               | cases | passed | failed", "-" * 46]
    for cls in CLASSES:
        rs = [r for r in results if r.case.cls == cls]
        if rs:
            ok = sum(r.passed for r in rs)
            rows.append(f"{cls:<19} | {len(rs):>5} | {ok:>6} | {len(rs) - ok:>6}")
    ok = sum(r.passed for r in results)
    rows.append("-" * 46)
    rows.append(f"{'total':<19} | {len(results):>5} | {ok:>6} | {len(results) - ok:>6}")
    kinds = Counter(k for r in results for k in set(r.kinds))
    if kinds:
        rows.append("")
        counts = ", ".join(f"{k} {n}" for k, n in kinds.most_common())
        rows.append(f"failing cases by check: {counts}")
    return "\n".join(rows)


def _failures(results: list[Result]) -> str:
    out = []
    for cls in CLASSES:
        failed = [r for r in results if r.case.cls == cls and not r.passed]
        if not failed:
            continue
        out.append(f"\n== {cls}: {len(failed)} failing")
        for r in failed:
            out.append(f"- {r.case.name}: {r.case.command()[:300]}")
            got = f"exit {r.rc}" if r.case.kind == "cli" else str((r.api or {}).get("outcome"))
            out.append(f"    expected {r.case.expect}; got {got} in {r.seconds:.2f} s")
            for why in r.reasons:
                out.append(f"    * {why}")
            for line in r.head(3):
                out.append(f"      | {line}")
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--only", action="append", metavar="CLASS",
                    help=f"only these classes (repeat or comma-separate): {', '.join(CLASSES)}")
    ap.add_argument("--fast", action="store_true", help="skip the robosuite and torch commands")
    ap.add_argument("-k", action="append", metavar="TEXT", help="only cases whose name has TEXT")
    ap.add_argument("--json", metavar="OUT", help="also write every result as JSON")
    ap.add_argument("--jobs", type=int, default=2, choices=[1, 2],
                    help="untimed cases run in parallel (default 2)")
    ap.add_argument("--fixtures", metavar="DIR",
                    help="build the input files here (reused when complete; default: a new "
                    "temporary folder)")
    ap.add_argument("--keep", action="store_true", help="keep each case's working folder")
    ap.add_argument("--list", action="store_true", help="list the selected cases and stop")
    args = ap.parse_args(argv)

    cases = _select(args)
    if args.list:
        for c in cases:
            print(f"{c.cls:<19} {c.name:<48} {c.command()[:160]}")
        print(f"{len(cases)} cases", file=sys.stderr)
        return 0
    tmp = Path(tempfile.mkdtemp(prefix="nsil-hostile-"))
    fixtures = Path(args.fixtures) if args.fixtures else tmp / "fixtures"
    t0 = time.monotonic()
    print(f"building fixtures in {fixtures}", file=sys.stderr, flush=True)
    build_light(fixtures)
    heavy_failed = None
    if any(c.heavy for c in cases):
        try:
            build_heavy(fixtures, log=lambda m: print(m, file=sys.stderr, flush=True))
        except Exception as e:  # the heavy cases then fail in their setup, each saying why
            heavy_failed = f"{type(e).__name__}: {e}"
            print(f"heavy fixtures failed: {heavy_failed}", file=sys.stderr)
    print(f"fixtures ready in {time.monotonic() - t0:.0f} s", file=sys.stderr, flush=True)
    fixtures_before = snapshot(fixtures)
    startup = measure_startup()
    settings = Settings(fixtures=fixtures, names=names(fixtures), startup=startup, tmp=tmp,
                        keep=args.keep)
    print(f"process start-up (nsil --version): {startup:.2f} s; {len(cases)} cases",
          file=sys.stderr, flush=True)
    t1 = time.monotonic()
    results = _run_all(cases, settings, args.jobs)
    seconds = time.monotonic() - t1
    fixtures_changed = snapshot(fixtures) != fixtures_before

    print(_table(results))
    print(f"\n{len(results)} cases in {seconds:.0f} s; start-up {startup:.2f} s; time limits "
          f"checked as limit + {settings.slack:g} s + start-up; Ctrl-C within "
          f"{settings.interrupt_within:g} s + {settings.interrupt_slack:g} s slack")
    if fixtures_changed:
        print("WARNING: the fixtures folder changed during the run")
    print(_failures(results))
    if args.json:
        Path(args.json).write_text(json.dumps({
            "startup_seconds": startup, "slack_seconds": settings.slack,
            "interrupt_within_seconds": settings.interrupt_within,
            "interrupt_slack_seconds": settings.interrupt_slack, "seconds": seconds,
            "fixtures": str(fixtures), "fixtures_changed": fixtures_changed,
            "heavy_fixtures_error": heavy_failed,
            "table": {cls: {"cases": sum(r.case.cls == cls for r in results),
                            "passed": sum(r.case.cls == cls and r.passed for r in results)}
                      for cls in CLASSES},
            "results": [r.to_json() for r in results],
        }, indent=1) + "\n")
    if not args.keep and not args.fixtures:
        import shutil

        shutil.rmtree(tmp, ignore_errors=True)
    return 0 if all(r.passed for r in results) else 1


if __name__ == "__main__":
    sys.exit(main())
