"""Domain learning times (nsil.asp with clingo) on the paper's domains and two classical ones.

Each reference domain's state graph is made with ``nsil.state_graph``, stripped to anonymous
nodes and labelled edges (with, by default, the entities each transition manipulated, as the
explorer records them), and learned; every learned domain is verified by the learner (its
PDDL, grounded by nsil_plan, induces an isomorphic graph). Hanoi 3x3 is also checked on 4x3
and 3x4 (an instance of the learned domain must induce them), and every learned domain and
problem is run through Fast Downward's translator when ``up-fast-downward`` is installed.

    python benches/learn_domains.py                      # all, with hints, 600 s limit each
    python benches/learn_domains.py --no-hints --limit 120 --only nut-assembly,hanoi-3x3
    python benches/learn_domains.py --only kitchen-64 --modes parts,whole

``--modes``: ``parts`` (the default learner: signatures refuted on parts of the graph
first, nsil.asp.sample) and ``whole`` (every signature solved on the whole graph, as before
issue 22). kitchen-64 and kitchen-200 are the kitchen with more places for the bread and
the pot (``reference.kitchen(1, 2)`` and ``(2, 8)``). Labels-only rows print learner-strips'
(kr21) published times beside, as the issue quotes them.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import nsil
from nsil import reference
from nsil.asp import fit_instance, learn_domain
from nsil.errors import DomainNotFound
from peers import fast_downward_driver

TASKS = {
    "nut-assembly-2x2": lambda: reference.nut_assembly(2, 2),
    "forklift-2x2": lambda: reference.forklift(2, 2),
    "hanoi-3x3": lambda: reference.hanoi(3, 3),
    "kitchen": reference.kitchen,
    "kitchen-64": lambda: reference.kitchen(1, 2),
    "kitchen-200": lambda: reference.kitchen(2, 8),
    "blocksworld-3": lambda: reference.blocksworld(3),
    "gripper-1": lambda: reference.gripper(1),
}
MODES = ("parts", "whole")
LEARNER_STRIPS = {
    "hanoi-3x3": "first correct model 44 s, not proven simplest in 1500 s",
    "blocksworld-3": "189 s",
}
"""learner-strips' (kr21) times on labels-only graphs, as issue 22 quotes them (not rerun
here: not installable from PyPI)."""
HELD_OUT = {
    "hanoi-3x3": [("hanoi-4x3", reference.hanoi(4, 3)), ("hanoi-3x4", reference.hanoi(3, 4))]
}


def anonymous(task: tuple[str, str], hints: bool) -> nsil.Graph:
    return reference.anonymous_graph(task, hints=hints)


def objects(task: tuple[str, str]) -> list[str]:
    g = nsil.state_graph(*task)
    return sorted({a for k in range(g.num_edges) for a in g.edge_attrs(k)["args"]})


def fd_translates(domain: str, problem: str) -> bool | None:
    driver = fast_downward_driver()
    if driver is None:
        return None
    with tempfile.TemporaryDirectory() as tmp:
        (Path(tmp) / "d.pddl").write_text(domain)
        (Path(tmp) / "p.pddl").write_text(problem)
        r = subprocess.run(
            [sys.executable, str(driver), "--translate", "d.pddl", "p.pddl"],
            cwd=tmp,
            capture_output=True,
            timeout=120,
        )
        return r.returncode == 0 and (Path(tmp) / "output.sas").exists()


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--limit", type=float, default=600.0, help="seconds per domain")
    ap.add_argument("--no-hints", action="store_true", help="edges carry labels only")
    ap.add_argument("--only", help="comma-separated task names")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--json", help="also write the rows as JSON")
    ap.add_argument("--modes", default="parts", help="comma-separated: parts, whole")
    args = ap.parse_args()
    names = args.only.split(",") if args.only else list(TASKS)
    modes = args.modes.split(",")
    if bad := [m for m in modes if m not in MODES] + [n for n in names if n not in TASKS]:
        ap.error(f"unknown mode or task {bad[0]!r}")
    rows: list[dict[str, Any]] = []
    print(
        f"{'task':<18} {'mode':<6} {'nodes':>5} {'edges':>5} {'seconds':>8} {'sigs':>5} "
        f"{'optimal':>8} {'preds':>5}  {'FD':>3}  held-out"
    )
    for name in names:
        for mode in modes:
            rows.append(_row(name, mode, args))
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1) + "\n")


def _row(name: str, mode: str, args: argparse.Namespace) -> dict[str, Any]:
    """Learns task ``name`` in ``mode`` and prints its row."""
    task = TASKS[name]()
    g = anonymous(task, hints=not args.no_hints)
    ents = objects(task) if args.no_hints else None
    t = time.perf_counter()
    row: dict[str, Any] = {
        "task": name,
        "nodes": g.num_nodes,
        "edges": g.num_edges,
        "hints": not args.no_hints,
        "mode": mode,
    }
    try:
        learned = learn_domain(
            g, ents, timeout=args.limit, threads=args.threads, sample=mode == "parts"
        )
    except DomainNotFound as e:
        row.update(
            seconds=time.perf_counter() - t,
            result="not found" + ("" if e.proven else " (limit)"),
        )
        head = f"{name:<18} {mode:<6} {g.num_nodes:>5} {g.num_edges:>5}"
        print(f"{head} {row['seconds']:>8.2f}  {row['result']}{_peer(name, args.no_hints)}")
        return row
    secs = time.perf_counter() - t
    st = learned.stats
    fd = fd_translates(learned.domain_pddl, learned.problem_pddl(0))
    held = []
    for hname, htask in HELD_OUT.get(name, []):
        t1 = time.perf_counter()
        try:
            fit_instance(
                learned,
                anonymous(htask, hints=not args.no_hints),
                timeout=args.limit,
                threads=args.threads,
            )
            held.append(f"{hname} yes {time.perf_counter() - t1:.1f}s")
        except DomainNotFound as e:
            held.append(f"{hname} no{'' if e.proven else ' (limit)'}")
    row.update(
        seconds=secs,
        signatures=st.signatures_tried,
        proven_optimal=st.proven_optimal,
        predicates=[p.arity for p in learned.predicates],
        fd_translates=fd,
        held_out=held,
        total_seconds=time.perf_counter() - t,
        domain=learned.domain_pddl,
    )
    preds = ",".join(str(p.arity) for p in learned.predicates)
    fd_s = "-" if fd is None else ("yes" if fd else "NO")
    print(
        f"{name:<18} {mode:<6} {g.num_nodes:>5} {g.num_edges:>5} {secs:>8.2f} "
        f"{st.signatures_tried:>5} "
        f"{'proven' if st.proven_optimal else 'no':>8} {preds:>5}  {fd_s:>3}  "
        f"{'; '.join(held)}{_peer(name, args.no_hints)}",
        flush=True,
    )
    return row


def _peer(name: str, no_hints: bool) -> str:
    published = LEARNER_STRIPS.get(name) if no_hints else None
    return f"  (learner-strips: {published})" if published else ""


if __name__ == "__main__":
    main()
