"""Success rates of the scripted demonstrators, per environment and skill (robosuite, and
the forklift's MuJoCo warehouse).

Each trial resets the environment into a random legal configuration, picks a random skill
application the demonstrator may perform there, runs it with the paper's action noise
(mean 0.5, standard deviation 0.3 of the command) and checks the configuration it reached
with the detector. Prints a table, writes JSON and a bar chart. ``--robots`` runs every
robosuite setup once per arm (:data:`nsil.envs.arms.ARMS`); the warehouse has its forklift.

    python benches/demonstrators.py                       # 50 trials per skill
    python benches/demonstrators.py --trials 10 --only hanoi-3x3
    python benches/demonstrators.py --trials 20 --robots Panda,UR5e,Kinova3,IIWA \
        --only stack,hanoi-3x3,nut-assembly-2x2,kitchen
    python benches/demonstrators.py --combine RUN_A RUN_B --out BOTH   # runs in one table
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from nsil.demos import Noise, demonstrate
from nsil.envs import make
from nsil.envs.arms import ARMS, DEFAULT
from nsil.envs.options import OPTIONS

SETUPS: dict[str, tuple[str, dict[str, Any]]] = {
    "stack": ("stack", {}),
    "hanoi-3x3": ("hanoi", {"disks": 3, "pegs": 3}),
    "hanoi-7x5": ("hanoi", {"disks": 7, "pegs": 5, "peg_jitter": 0.1}),
    "nut-assembly-2x2": ("nut-assembly", {"nuts": 2, "pegs": 2}),
    "kitchen": ("kitchen", {}),
    "forklift": ("forklift", {}),
    "pallet-storage-2x2": ("pallet-storage", {"pallets": 2, "locations": 2}),
    "pallet-storage-3x5": ("pallet-storage", {"pallets": 3, "locations": 5, "jitter": 0.3}),
}


def run(name: str, trials: int, seed: int, robot: str | None = None) -> list[dict[str, Any]]:
    """One setup's rows (one per skill); ``robot``: the arm (None: the environment's own,
    the forklift's or the default arm)."""
    from rich.progress import Progress

    kind, cfg = SETUPS[name]
    arm = {"robot": robot} if robot is not None else {}
    env = make(kind, seed=seed, **cfg, **arm)
    shown = robot or ("forklift" if "robot" not in OPTIONS[kind] else DEFAULT)
    rng = np.random.default_rng(seed)
    rows = []
    for label in env.labels:
        ok, steps, failures = 0, [], []
        t0 = time.monotonic()
        env.steps, env.step_seconds = 0, 0.0
        with Progress() as bar:
            task = bar.add_task(f"{name} {label} ({shown})", total=trials)
            for i in range(trials):
                skills = []
                while not skills:  # a configuration where the skill applies
                    config = env.random_config()
                    skills = [s for s in env.skills(config) if s.label == label]
                env.reset(config)
                skills = [s for s in env.skills(env.detect()) if s.label == label]
                skill = skills[int(rng.integers(len(skills)))]
                demo = demonstrate(
                    env, skill, seed=seed * 100_003 + i, noise=Noise(), snapshots=False
                )
                ok += demo.success
                steps.append(demo.steps)
                if not demo.success:
                    failures.append(f"{skill}: reached {demo.end}")
                bar.advance(task)
        rows.append(
            {
                "setup": name,
                "robot": shown,
                "skill": label,
                "trials": trials,
                "successes": ok,
                "rate": ok / trials,
                "mean_steps": float(np.mean(steps)),
                "max_steps": int(np.max(steps)),
                "steps_per_second": env.steps_per_second(),
                "seconds": time.monotonic() - t0,
                "failures": failures,
            }
        )
    env.close()
    return rows


def plot(rows: list[dict[str, Any]], path: Path) -> None:
    """One group of bars per setup and skill, one bar per arm in it."""
    from nsil._atomic import write_bytes
    from nsil.plots import png

    groups = list(dict.fromkeys(f"{r['setup']}\n{r['skill']}" for r in rows))
    arms = list(dict.fromkeys(r.get("robot", DEFAULT) for r in rows))
    width = 0.8 / len(arms)

    def draw(ax: Any) -> None:
        for j, arm in enumerate(arms):
            xs, ys = [], []
            for r in rows:
                if r.get("robot", DEFAULT) == arm:
                    xs.append(
                        groups.index(f"{r['setup']}\n{r['skill']}")
                        + (j - (len(arms) - 1) / 2) * width
                    )
                    ys.append(100 * r["rate"])
            ax.bar(xs, ys, width=width, label=arm)
        ax.set_xticks(range(len(groups)), groups)
        ax.axhline(95, color="#c44e52", linestyle="--", linewidth=1, label="target 95 %")
        ax.set_ylim(0, 100)
        ax.set_ylabel("success (%)")
        ax.set_title(f"scripted skills, {rows[0]['trials']} trials each")
        ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize="small")

    write_bytes(path, png(draw, figsize=(2.5 + 1.2 * len(groups), 3.4), dpi=120))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=50)
    ap.add_argument("--only", help="comma-separated setups: " + ", ".join(SETUPS))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument(
        "--robots",
        help="comma-separated arms for the robosuite setups: "
        + ", ".join(ARMS)
        + f" (default: {DEFAULT})",
    )
    ap.add_argument(
        "--combine",
        nargs="+",
        metavar="FOLDER",
        help="put these runs' demonstrators.json in one table and plot instead",
    )
    ap.add_argument("--out", default="bench-results", help="folder for JSON and the plot")
    args = ap.parse_args()
    if args.combine:
        if missing := [f for f in args.combine if not (Path(f) / "demonstrators.json").is_file()]:
            ap.error(f"no demonstrators.json in {', '.join(missing)}")
        rows = [
            r
            for f in args.combine
            for r in json.loads((Path(f) / "demonstrators.json").read_text())
        ]
        report(rows, Path(args.out))
        return
    names = args.only.split(",") if args.only else list(SETUPS)
    if unknown := [n for n in names if n not in SETUPS]:
        ap.error(f"unknown setup(s) {', '.join(unknown)}; choose from {', '.join(SETUPS)}")
    robots = args.robots.split(",") if args.robots else [DEFAULT]
    if unknown := [r for r in robots if r not in ARMS]:
        ap.error(f"unknown robot(s) {', '.join(unknown)}; choose from {', '.join(ARMS)}")
    rows = [
        r
        for n in names
        for robot in (robots if "robot" in OPTIONS[SETUPS[n][0]] else [None])
        for r in run(n, args.trials, args.seed, robot)
    ]
    report(rows, Path(args.out))


def report(rows: list[dict[str, Any]], out: Path) -> None:
    """Prints the table and writes ``out``/demonstrators.{json,png}."""
    from nsil._atomic import write_bytes

    print("\n| setup | robot | skill | success | mean steps | max steps | control steps/s |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print(
            f"| {r['setup']} | {r.get('robot', DEFAULT)} | {r['skill']} | "
            f"{r['successes']}/{r['trials']} "
            f"({100 * r['rate']:.0f} %) | {r['mean_steps']:.0f} | {r['max_steps']} | "
            f"{r['steps_per_second']:.0f} |"
        )
        for f in r["failures"]:
            print(f"    failed: {f}")
    out.mkdir(parents=True, exist_ok=True)
    write_bytes(out / "demonstrators.json", json.dumps(rows, indent=1).encode())
    plot(rows, out / "demonstrators.png")
    print(f"wrote {out / 'demonstrators.json'} and {out / 'demonstrators.png'}")


if __name__ == "__main__":
    main()
