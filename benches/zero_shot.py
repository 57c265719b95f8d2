"""Zero-shot (and fine-tuned) Hanoi on scenes bigger than any trained on (issue 18): a
domain, skills and grounding learned on Hanoi 3x3 pose and solve tasks on 4x3 .. 7x5 with
``nsil.execution.solve``, pegs displaced up to 10 cm, no exploration of the big instances.

    python benches/zero_shot.py --domain D --skills S --eval-seed 2718 \\
        --sizes 4x3,5x3,4x4,7x5 --episodes 15 --out bench-results/zero-shot/training-1
    python benches/zero_shot.py --combine bench-results/zero-shot/training-* \\
        --out bench-results/zero-shot/combined
    python benches/zero_shot.py --domain D --skills S --eval-seed 3 --sizes 4x3 \\
        --episodes 1                 # a smoke run (minutes)

Per size, ``--episodes`` tower transfers (the initial tower to the last peg) and as many
random tasks (a random configuration to another), each task's layout and the policies'
noise drawn from ``--eval-seed`` (refused if the skills' training recorded it). Per task:
solved or not, the operators that reached their effects, and the paper's advancement: the
share of the first plan's operators achieved before the first miss (1 when solved).
Writes ``--out``/``results.json`` (per size and kind: tasks solved with a 95 % Wilson
interval, operators, mean advancement; every task) and ``results.png``. ``--combine`` pools
such folders (one per training and method: ``--method zero-shot``, ``"5 + experts"``, ...)
into one table and the paper's generalisation figure (per size, one bar per method).

A run journals every finished task in ``--out``/``partial.json``; the same command started
again goes on after them (each task's seeds come from its size, kind and index alone), and
one whose ``results.json`` is there already only prints its table. Another run's folder is
refused, not overwritten.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import numpy as np

KINDS = ("tower", "random")
JOURNAL = "partial.json"
SETTINGS = ("label", "method", "skills", "domain", "grounding", "eval_seed", "sizes",
            "episodes_per_kind", "jitter", "optimal_seconds", "max_plans")
"""What makes two runs the same run (a journal or results of another are not taken up)."""


def size_seed(eval_seed: int, disks: int, pegs: int, kind: int) -> int:
    """The seed of one size's tasks of one kind: independent streams per size and kind."""
    seq = np.random.SeedSequence(eval_seed, spawn_key=(disks, pegs, kind))
    return int(seq.generate_state(1, np.uint32)[0])


def advancement(task: dict[str, Any]) -> float:
    """The share of the first plan's operators achieved before the first miss
    (:func:`nsil.evaluate.advanced`)."""
    from nsil.evaluate import advanced

    first = task["lengths"][0] if task["lengths"] else 0
    return advanced(task["success"], first, [op["success"] for op in task["operators"]])


def methods_of(tasks: list[dict[str, Any]]) -> list[str]:
    return list(dict.fromkeys(t.get("method", "zero-shot") for t in tasks))


def rows_of(tasks: list[dict[str, Any]], sizes: list[str]) -> list[dict[str, Any]]:
    """Per method, size and kind (and all tasks of the size): tasks solved with a 95 %
    Wilson interval, operators that reached their effects, mean advancement."""
    from nsil.evaluate import wilson

    rows = []
    for method in methods_of(tasks):
        for size in sizes:
            for kind in (*KINDS, "tasks"):
                mine = [t for t in tasks if t["size"] == size and kind in (t["kind"], "tasks")
                        and t.get("method", "zero-shot") == method]
                if not mine:
                    continue
                k = sum(t["success"] for t in mine)
                ops = [o for t in mine for o in t["operators"]]
                ok = sum(o["success"] for o in ops)
                rows.append({
                    "method": method, "size": size, "kind": kind, "solved": k, "of": len(mine),
                    "rate": k / len(mine), "interval": list(wilson(k, len(mine))),
                    "operators_ok": ok, "operators": len(ops),
                    "operator_interval": list(wilson(ok, len(ops))) if ops else None,
                    "advancement": float(np.mean([t["advancement"] for t in mine])),
                    "trainings": sorted({t.get("training", "") for t in mine}),
                })
    return rows


def table(rows: list[dict[str, Any]]) -> str:
    lines = ["| method | size | kind | tasks | interval | operators | advancement |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        lo, hi = r["interval"]
        lines.append(f"| {r.get('method', 'zero-shot')} | {r['size']} | {r['kind']} | "
                     f"{r['solved']}/{r['of']} | {100 * lo:.1f}-{100 * hi:.1f} % | "
                     f"{r['operators_ok']}/{r['operators']} | {100 * r['advancement']:.1f} % |")
    return "\n".join(lines)


COLOURS = ("#55a868", "#dd8452", "#4c72b0", "#8172b3")


def plot(rows: list[dict[str, Any]], title: str) -> bytes:
    """The paper's generalisation figure: per size, tasks solved (95 % interval) and mean
    advancement, one bar per method (zero-shot, fine-tuned, ...), all tasks pooled."""
    from nsil.plots import png

    shown = [r for r in rows if r["kind"] == "tasks"]
    methods = list(dict.fromkeys(r.get("method", "zero-shot") for r in shown))
    # Methods may pool different trainings (a comparison run on one of them): say how many.
    pooled = {m: len({t for r in shown if r.get("method", "zero-shot") == m
                      for t in r.get("trainings", [])}) for m in methods}
    names = {m: f"{m} ({n} training{'s' if n != 1 else ''})" if n else m
             for m, n in pooled.items()}
    sizes = list(dict.fromkeys(r["size"] for r in shown))
    width = 0.8 / len(methods)

    def draw(axes: Any) -> None:
        for ax, what in zip(axes, ("tasks solved", "advancement"), strict=True):
            for m, method in enumerate(methods):
                mine = {r["size"]: r for r in shown if r.get("method", "zero-shot") == method}
                x = np.array([i for i, size in enumerate(sizes) if size in mine], float)
                got = [mine[size] for size in sizes if size in mine]
                x += (m - (len(methods) - 1) / 2) * width
                colour = COLOURS[m % len(COLOURS)]
                if what == "tasks solved":
                    rate = [100 * r["rate"] for r in got]
                    err = [[100 * (r["rate"] - r["interval"][0]) for r in got],
                           [100 * (r["interval"][1] - r["rate"]) for r in got]]
                    ax.bar(x, rate, width, yerr=err, capsize=3, color=colour, label=names[method])
                    for xi, r in zip(x, got, strict=True):
                        ax.text(xi, 100 * r["interval"][1] + 1.5, f"{r['solved']}/{r['of']}",
                                ha="center", fontsize=6)
                else:
                    ax.bar(x, [100 * r["advancement"] for r in got], width, color=colour,
                           label=names[method])
            ax.set_xticks(np.arange(len(sizes)), sizes)
            ax.set_xlim(-0.6, max(len(sizes), 3) - 0.4)  # bars of one width for any sizes
            ax.set_ylim(0, 110 if what[0] == "t" else 125)
            ax.set_ylabel(f"{what} (%)" + (", 95 % Wilson interval" if what[0] == "t" else ""))
            ax.set_xlabel("disks x pegs")
        axes[0].set_title(title, fontsize=9)
        axes[1].set_title("share of the first plan's operators achieved", fontsize=9)
        axes[1].legend(loc="upper center", fontsize=7, ncol=min(len(methods), 2))  # above the bars

    return png(draw, 1, 2, figsize=(10, 3.8))


def save(out: Path, info: dict[str, Any], tasks: list[dict[str, Any]], sizes: list[str],
         title: str) -> None:
    from nsil._atomic import write_bytes, write_text

    rows = rows_of(tasks, sizes)
    out.mkdir(parents=True, exist_ok=True)
    body = {"format": "nsil-zero-shot", "version": 1, **info, "rows": rows, "tasks": tasks}
    write_text(out / "results.json", json.dumps(body, indent=1) + "\n")
    write_bytes(out / "results.png", plot(rows, title))
    print(table(rows), flush=True)


def resumed(ap: argparse.ArgumentParser, out: Path,
            settings: dict[str, Any]) -> tuple[list[dict[str, Any]], float]:
    """The tasks (and seconds) a stopped run of these ``settings`` journaled in ``out``;
    exits after printing the table when the run is complete, and refuses a folder of
    another run."""
    done, log = out / "results.json", out / JOURNAL
    for path in (done, log):
        if not path.exists():
            continue
        try:
            body = json.loads(path.read_text())
            theirs = {k: body.get("settings", body).get(k) for k in SETTINGS}
        except (OSError, ValueError, AttributeError) as e:
            ap.error(f"{path}: not a zero-shot run's file ({e}); move it away")
        if theirs != settings:
            differ = ", ".join(k for k in SETTINGS if theirs[k] != settings[k])
            ap.error(f"{path} is another run's ({differ} differ); choose another --out")
        if path == done:
            print(table(body["rows"]))
            raise SystemExit(0)
        tasks = body["tasks"]
        for size in settings["sizes"]:
            for kind in KINDS:
                mine = [t["index"] for t in tasks if (t["size"], t["kind"]) == (size, kind)]
                if mine != list(range(len(mine))):
                    ap.error(f"{path}: {size} {kind} tasks {mine} are not the first ones")
        print(f"going on after {len(tasks)} journaled task(s)", flush=True)
        return tasks, float(body["seconds"])
    return [], 0.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--domain", help="folder written by `nsil learn` (on Hanoi 3x3)")
    ap.add_argument("--skills", help="folder written by `nsil train` or `nsil finetune`")
    ap.add_argument("--grounding", help="default: DOMAIN/grounding.pt")
    ap.add_argument("--eval-seed", type=int)
    ap.add_argument("--sizes", default="4x3,5x3,4x4,7x5", help="disks x pegs, comma-separated")
    ap.add_argument("--episodes", type=int, default=15, help="tasks per kind and size")
    ap.add_argument("--jitter", type=float, default=0.1, help="peg displacement (m)")
    ap.add_argument("--optimal-seconds", type=float, default=5.0)
    ap.add_argument("--max-plans", type=int, default=4)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--label", default="", help="a name for this run (its training)")
    ap.add_argument("--method", default="zero-shot",
                    help="what the skills are, for combined tables: zero-shot, "
                         "'5 + experts', '30 demos', ...")
    ap.add_argument("--combine", nargs="+", metavar="FOLDER",
                    help="pool these runs' results.json instead of running")
    ap.add_argument("--out", default="bench-results/zero-shot")
    args = ap.parse_args()
    out = Path(args.out)

    if args.combine:
        runs = [json.loads((Path(f) / "results.json").read_text()) for f in args.combine]
        sizes = list(dict.fromkeys(s for r in runs for s in r["sizes"]))
        tasks = [t | {"training": r.get("label") or f,
                      "method": t.get("method") or r.get("method") or "zero-shot"}
                 for r, f in zip(runs, args.combine, strict=True) for t in r["tasks"]]
        keep = ("label", "method", "skills", "eval_seed", "seeds", "seconds")
        save(out, {"runs": [{k: r.get(k) for k in keep} for r in runs], "sizes": sizes},
             tasks, sizes, "Hanoi, skills learned on 3x3; trainings pooled per method")
        return
    for need in ("domain", "skills", "eval_seed"):
        if getattr(args, need) is None:
            ap.error(f"--{need.replace('_', '-')} is needed unless --combine")

    import torch

    torch.set_num_threads(args.threads)
    from nsil.asp.model import LearnedDomain
    from nsil.evaluate import recorded_seeds
    from nsil.execution import solve
    from nsil.grounding import Grounding
    from nsil.skills.library import SkillLibrary

    learned = LearnedDomain.load(args.domain)
    library = SkillLibrary.load(args.skills)
    grounding = Grounding.load(args.grounding or Path(args.domain) / "grounding.pt")
    used = {s for seeds in recorded_seeds(library).values() for s in seeds}
    if args.eval_seed in used:
        ap.error(f"--eval-seed {args.eval_seed} is a seed the skills were trained with")
    sizes = [s for s in args.sizes.split(",") if s]
    settings = {"label": args.label, "method": args.method, "skills": str(args.skills),
                "domain": str(args.domain),
                "grounding": str(args.grounding or Path(args.domain) / "grounding.pt"),
                "eval_seed": args.eval_seed, "sizes": sizes,
                "episodes_per_kind": args.episodes, "jitter": args.jitter,
                "optimal_seconds": args.optimal_seconds, "max_plans": args.max_plans}
    tasks, spent = resumed(ap, out, settings)
    kept = len(tasks)
    seeds: dict[str, int] = {}
    total = 2 * args.episodes * len(sizes)
    t0 = time.monotonic()

    def journal() -> None:
        from nsil._atomic import write_text

        out.mkdir(parents=True, exist_ok=True)
        body = {"settings": settings, "seconds": spent + time.monotonic() - t0, "tasks": tasks}
        write_text(out / JOURNAL, json.dumps(body, indent=1) + "\n")

    for size in sizes:
        disks, pegs = (int(x) for x in size.split("x"))
        options = {"disks": disks, "pegs": pegs, "peg_jitter": args.jitter}
        for k, kind in enumerate(KINDS):
            seed = size_seed(args.eval_seed, disks, pegs, k)
            seeds[f"{size} {kind}"] = seed
            start, goal = ("initial", f"tower:peg{pegs}") if kind == "tower" else ("random",) * 2
            first = sum(1 for t in tasks if (t["size"], t["kind"]) == (size, kind))
            if first == args.episodes:
                continue

            def heard(i: int, solved: Any, size: str = size, kind: str = kind) -> None:
                task = solved.to_json() | {"size": size, "kind": kind, "index": i,
                                           "method": args.method}
                task["advancement"] = advancement(task)
                tasks.append(task)
                journal()
                done = len(tasks) - kept
                rate = (time.monotonic() - t0) / done
                ep = solved.episode
                print(f"{size} {kind} {i + 1}/{args.episodes}: "
                      f"{'solved' if ep.success else 'FAILED (' + (ep.reason or 'missed') + ')'}"
                      f", {len(ep.operators)} operators, {ep.seconds:.0f} s; "
                      f"{rate:.0f} s/task, ETA {rate * (total - len(tasks)) / 60:.0f} min",
                      flush=True)

            solve("hanoi", learned, library, grounding, goal=goal, start=start,
                  episodes=args.episodes, seed=seed, first=first, env_options=options,
                  max_plans=args.max_plans, optimal_seconds=args.optimal_seconds,
                  on_task=heard)
    info = {**settings, "seeds": seeds, "seconds": round(spent + time.monotonic() - t0, 1)}
    save(out, info, tasks, sizes, f"Hanoi zero-shot {args.label}".strip())
    (out / JOURNAL).unlink(missing_ok=True)


if __name__ == "__main__":
    main()
