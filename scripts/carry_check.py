"""Can the arm carry where the demonstrator carries? Issue 18's check of the carry height.

Part 1 commands the hand, with the scripted demonstrator's own controller, to heights over
fixed points (nominal pegs and a peg displaced by the 10 cm jitter) and prints how far from
each goal it ends and in how many steps. Part 2 runs the scripted MOVE on a big Hanoi scene
from its initial tower (the first three moves of a tower transfer) and prints whether each
reached its configuration, its steps and the highest the hand went.

    python scripts/carry_check.py                      # both parts, Hanoi 7x5, 2 layouts
    python scripts/carry_check.py --disks 5 --pegs 3 --layouts 3 --skip-reach
"""

from __future__ import annotations

import argparse
import collections

import numpy as np


def reach_heights() -> None:
    from nsil.demos.pick_place import OPEN, command
    from nsil.envs import make

    env = make("hanoi", seed=0, disks=3, pegs=3, peg_jitter=0.0)
    try:
        env.reset(env.initial_config())
        start = env.state()
        print(f"carry height {env.carry_height():.3f} m")
        for xy in [(0.0, -0.3), (0.0, 0.0), (0.0, 0.3), (0.1, 0.3), (-0.1, 0.0)]:
            for z in (1.2, 1.3, 1.4, 1.5, 1.6):
                env.restore(start)
                goal = np.array([*xy, z])
                taken = 0
                while taken < 150:
                    obs = env.observation()
                    if np.linalg.norm(goal - obs["eef_pos"]) < 0.007:
                        break
                    env.step(command(obs, goal, OPEN))
                    taken += 1
                off = env.observation()["eef_pos"] - goal
                print(f"over {xy} to {z} m: {taken} steps, off by {np.round(off, 3)}")
    finally:
        env.close()


def expert_moves(disks: int, pegs: int, layouts: int) -> None:
    from nsil.demos import demonstrate
    from nsil.envs import make
    from nsil.envs.base import Skill

    moves = [("disk1", "disk2", f"peg{pegs}"), ("disk2", "disk3", "peg2"),
             ("disk1", f"peg{pegs}", "disk2")]
    for layout in range(layouts):
        env = make("hanoi", seed=layout, disks=disks, pegs=pegs, peg_jitter=0.1)
        try:
            env.reset(env.initial_config())
            for k, args in enumerate(moves):
                demo = demonstrate(env, Skill("MOVE", args), seed=10 * layout + k,
                                   snapshots=False)
                phases = dict(collections.Counter(demo.phases))
                top = float(demo.obs["eef_pos"][:, 2].max())
                print(f"layout {layout} MOVE{args}: {'ok' if demo.success else 'MISSED'}, "
                      f"{len(demo.actions)} steps {phases}, hand up to {top:.3f} m")
                if not demo.success:
                    break
        finally:
            env.close()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--disks", type=int, default=7)
    ap.add_argument("--pegs", type=int, default=5)
    ap.add_argument("--layouts", type=int, default=2)
    ap.add_argument("--skip-reach", action="store_true")
    args = ap.parse_args()
    if not args.skip_reach:
        reach_heights()
    expert_moves(args.disks, args.pegs, args.layouts)


if __name__ == "__main__":
    main()
