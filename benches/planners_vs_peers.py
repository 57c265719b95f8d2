"""nsil's planner against Fast Downward and pyperplan, in one run, on the same PDDL files.

Planners (each instance under a wall-clock limit, 60 s by default):

- nsil: the ``nsil plan`` command with its default search (the portfolio: FF's strategy,
  enforced hill-climbing then best-first, raced against blind breadth-first search), twice:
  ``nsil-1core`` pinned to one core (``taskset -c 0``: its two searches then share it, and
  the FF half evaluates on one thread, as the peers do) and ``nsil`` with every core; and
  ``nsil-ff-1core``, ``nsil plan --search ff`` pinned to one core (FF's strategy alone).
- Fast Downward (the driver shipped by PyPI's ``up-fast-downward``): ``--alias lama-first``,
  and enforced hill-climbing with h_FF, ``ehc(ff())`` (with preferred-operator pruning it has
  no fallback and gives up on Hanoi from 4 discs).
- pyperplan: ``-H hff -s gbf``.

Every planner runs as a process, timed from start to exit, its interpreter's start-up and
imports included, and all but ``nsil`` pinned to the one core ``nsil-1core`` has (the peers
are single-threaded). Each runs ``--repeats`` times (3 by default) on each instance and the
median counts; any failed repeat fails the instance. Every plan is checked with
``nsil.validate``. A planner stops on a family after its first failure. The script prints one
table of time and plan length per planner and instance, then nsil's speed ratios (both
rows) to each peer.

    python benches/planners_vs_peers.py                     # hanoi 3..16, blocksworld, gripper
    python benches/planners_vs_peers.py --hanoi 10-13 --limit 60 --json out.json
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import nsil
from nsil import _core
from nsil.errors import NsilError
from peers import fast_downward_driver


@dataclass
class Result:
    seconds: float | None  # None: failed or timed out
    length: int | None
    note: str = ""


ONE_CORE = "0"
"""The core the single-threaded runs are pinned to."""


def same_nsil() -> dict[str, str]:
    """The environment for an ``nsil plan`` process that imports the nsil this script
    imported (a relative PYTHONPATH would not hold in the work folder, and another installed
    copy would be timed instead)."""
    here = str(Path(nsil.__file__).resolve().parent.parent)
    path = os.environ.get("PYTHONPATH", "")
    return {**os.environ, "PYTHONPATH": here + (os.pathsep + path if path else "")}


def run_subprocess(
    cmd: list[str], cwd: Path, limit: float, pin: bool = True,
    env: dict[str, str] | None = None,
) -> tuple[float | None, str]:
    """Runs ``cmd`` in its own process group (pinned to :data:`ONE_CORE` unless ``pin`` is
    off) and kills the whole group at the limit (Fast Downward's driver starts the search as
    a child that would otherwise run on and steal the CPU from the next measurement)."""
    if pin:
        taskset = shutil.which("taskset")
        if taskset is None:
            raise SystemExit("taskset (util-linux) is needed to pin the single-core runs")
        cmd = [taskset, "-c", ONE_CORE, *cmd]
    t = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True, env=env)
    try:
        code = proc.wait(timeout=limit)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        return None, "timeout"
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)  # stray children, if any
    dt = time.perf_counter() - t
    if code != 0:
        return None, f"exit {code}"
    return dt, ""


def read_plan(path: Path) -> list[str]:
    if not path.exists():
        return []
    return [ln.strip() for ln in path.read_text().splitlines() if ln.strip().startswith("(")]


def checked(
    domain: Path, problem: Path, seconds: float | None, steps: list[str], note: str
) -> Result:
    if seconds is None:
        return Result(None, None, note)
    try:
        n = nsil.validate(domain, problem, steps)
    except NsilError as e:
        return Result(None, None, f"invalid plan: {e}")
    return Result(seconds, n)


Planner = Callable[[Path, Path, Path, float], Result]


def nsil_planner(pin: bool, search: str = "portfolio") -> Planner:
    def run(domain: Path, problem: Path, work: Path, limit: float) -> Result:
        plan_file = work / "nsil_plan"
        plan_file.unlink(missing_ok=True)
        cmd = [sys.executable, "-m", "nsil", "plan", str(domain), str(problem), "-q",
               "-o", str(plan_file), "--timeout", str(limit), "--search", search]
        dt, note = run_subprocess(cmd, work, limit, pin=pin, env=same_nsil())
        return checked(domain, problem, dt, read_plan(plan_file), note)

    return run


def repeated(planner: Planner, repeats: int) -> Planner:
    """``planner`` run ``repeats`` times: the median time, the first failure if any."""

    def run(domain: Path, problem: Path, work: Path, limit: float) -> Result:
        times, length = [], None
        for _ in range(repeats):
            res = planner(domain, problem, work, limit)
            if res.seconds is None:
                return res
            times.append(res.seconds)
            length = res.length
        return Result(statistics.median(times), length, f"{min(times):.3f}-{max(times):.3f}")

    return run


def fd_planner(search_args: list[str]) -> Planner:
    driver = fast_downward_driver()

    def run(domain: Path, problem: Path, work: Path, limit: float) -> Result:
        if driver is None:
            return Result(None, None, "not installed")
        plan_file = work / "sas_plan"
        plan_file.unlink(missing_ok=True)
        if search_args[0] == "--alias":
            cmd = [sys.executable, str(driver), *search_args, "--plan-file", str(plan_file),
                   str(domain), str(problem)]
        else:
            cmd = [sys.executable, str(driver), "--plan-file", str(plan_file),
                   str(domain), str(problem), *search_args]
        dt, note = run_subprocess(cmd, work, limit)
        return checked(domain, problem, dt, read_plan(plan_file), note)

    return run


def pyperplan_planner(domain: Path, problem: Path, work: Path, limit: float) -> Result:
    exe = shutil.which("pyperplan")
    if exe is None:
        return Result(None, None, "not installed")
    # pyperplan writes PROBLEM.soln beside the problem file.
    soln = Path(str(problem) + ".soln")
    soln.unlink(missing_ok=True)
    cmd = [exe, "-H", "hff", "-s", "gbf", str(domain), str(problem)]
    dt, note = run_subprocess(cmd, work, limit)
    return checked(domain, problem, dt, read_plan(soln), note)


PLANNERS = {
    "nsil-1core": nsil_planner(pin=True),
    "nsil": nsil_planner(pin=False),
    "nsil-ff-1core": nsil_planner(pin=True, search="ff"),
    "fd-lama-first": fd_planner(["--alias", "lama-first"]),
    "fd-ehc-ff": fd_planner(["--evaluator", "h=ff()", "--search", "ehc(h)"]),
    "pyperplan": pyperplan_planner,
}


def parse_range(text: str) -> list[int]:
    if "-" in text:
        lo, hi = text.split("-")
        return list(range(int(lo), int(hi) + 1))
    return [int(x) for x in text.split(",")]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--hanoi", default="3-16", help="disc counts, e.g. 3-16 or 10,12")
    ap.add_argument("--blocksworld", default="10,20,30,40", help="block counts")
    ap.add_argument("--gripper", default="10,20,50", help="ball counts")
    ap.add_argument("--seeds", default="1",
                    help="blocksworld instances per block count, by seed (e.g. 0-9)")
    ap.add_argument("--limit", type=float, default=60.0, help="seconds per planner and task")
    ap.add_argument("--planners", default=",".join(PLANNERS), help="comma-separated subset")
    ap.add_argument("--repeats", type=int, default=3, help="runs per planner and task (median)")
    ap.add_argument("--json", help="also write all results to this JSON file")
    args = ap.parse_args()
    planners = [p for p in args.planners.split(",") if p]
    seeds = parse_range(args.seeds)
    tasks = [("hanoi", n, 1) for n in parse_range(args.hanoi)]
    tasks += [("blocksworld", n, s) for n in parse_range(args.blocksworld) for s in seeds]
    tasks += [("gripper", n, 1) for n in parse_range(args.gripper)]
    failed: set[tuple[str, str]] = set()
    rows: list[dict[str, object]] = []
    header = f"{'task':<16}" + "".join(f"{p:>22}" for p in planners)
    print(header)
    print("-" * len(header))
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        for family, n, seed in tasks:
            domain_text, problem_text = _core.benchmark_task(family, n, seed=seed)
            name = f"{family}-{n}" + (f"-s{seed}" if len(seeds) > 1 and family == "blocksworld"
                                      else "")
            domain, problem = work / f"{family}-domain.pddl", work / f"{name}.pddl"
            domain.write_text(domain_text)
            problem.write_text(problem_text)
            row: dict[str, object] = {"task": name, "seed": seed}
            cells = []
            for p in planners:
                # A failure stops a planner on a family's bigger instances, not on the
                # other seeds of the same size.
                if (p, family) in failed and not (family == "blocksworld" and len(seeds) > 1):
                    res = Result(None, None, "skipped")
                else:
                    res = repeated(PLANNERS[p], args.repeats)(domain, problem, work, args.limit)
                    if res.seconds is None:
                        failed.add((p, family))
                row[p] = {"seconds": res.seconds, "length": res.length, "note": res.note,
                          "repeats": args.repeats}
                cells.append(f"{res.seconds:>12.2f}s/{res.length:<8}" if res.seconds is not None
                             else f"{res.note:>22}")
            rows.append(row)
            print(f"{row['task']:<16}" + "".join(f"{c:>22}" for c in cells), flush=True)
    print(f"\nmedian of {args.repeats} runs each, processes timed start to exit")
    ours = [p for p in planners if p.startswith("nsil")]
    for mine in ours:
        print(f"\n{mine} speed-up (peer time / {mine} time), where both solved:")
        for p in (p for p in planners if p not in ours):
            ratios = []
            for row in rows:
                a, b = row.get(mine), row.get(p)
                if isinstance(a, dict) and isinstance(b, dict) and a["seconds"] and b["seconds"]:
                    ratios.append(f"{row['task']} {b['seconds'] / a['seconds']:.1f}x")
            print(f"  vs {p}: " + (", ".join(ratios) or "no common solved task"))
    if len(seeds) > 1:
        print(f"\nblocksworld over seeds {args.seeds}: median / slowest seconds "
              "(a failure counts as the limit)")
        for n in parse_range(args.blocksworld):
            mine = [r for r in rows if str(r["task"]).startswith(f"blocksworld-{n}-")]
            cells = []
            for p in planners:
                times = [r[p]["seconds"] if isinstance(r.get(p), dict) and r[p]["seconds"]
                         else args.limit for r in mine]
                cells.append(f"{p} {statistics.median(times):.2f} / {max(times):.2f}")
            print(f"  blocksworld-{n}: " + "; ".join(cells))
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
