"""How precisely the learned reaches of MOVE bring the hand, or the object it carries, to
their goal from new stack layouts: each step runs until its learned termination fires (or
its step limit), as the executor runs it.

    python benches/reach_precision.py --demos 5 --trials 10            # reach-pick
    python benches/reach_precision.py --demos 5 --trials 10 --drop     # reach-drop
    python benches/reach_precision.py --drop --miss 0.015 --policy obs_noise=0.05

reach-pick: the action steps before the grasp (across, then down); reported per layout: the
horizontal hand-to-grasp-point distance and the height above the grasp point. reach-drop
(``--drop``): a scripted pick and lift, then the two learned steps after the lift (across
with the object, down with it); reported: the object's horizontal distance from the
target's top after each of them, and how high above its resting height the object is when
the descent ends (a cube let go more than 2 cm off its target, or from high up, tips).

Records the demonstrations (``--miss``: the demonstrator's lining-up error, see
:class:`nsil.demos.Noise`), segments them, trains the steps (diffusion policy on the step's
focused view with ``--rotations`` turned copies, and termination classifier, as
``train_skills`` does).
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import numpy as np


def scripted_lift(env: Any, obj: str, target: str) -> None:
    """The scripted MOVE up to the end of its lift (its across, down, grasp and up)."""
    from nsil.demos.pick_place import PickPlace

    for cmd, _ in PickPlace(env, obj, target).pick(env.observation()):
        env.step(cmd)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--demos", type=int, nargs="+", default=[5])
    ap.add_argument("--iterations", type=int, default=5000)
    ap.add_argument("--trials", type=int, default=10)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--rotations", type=int, default=16)
    ap.add_argument("--drop", action="store_true", help="reach-drop instead of reach-pick")
    ap.add_argument("--miss", type=float, default=None,
                    help="the demonstrator's lining-up error in metres (default: Noise's)")
    ap.add_argument("--policy", action="append", default=[], metavar="KEY=VALUE")
    args = ap.parse_args()

    import torch

    torch.set_num_threads(1)
    import nsil
    from nsil import reference
    from nsil.demos import Noise, demonstrate
    from nsil.envs import make
    from nsil.execution.operators import run_step
    from nsil.options import key_values
    from nsil.policy import DiffusionPolicy, PolicyConfig, Termination
    from nsil.skills.augment import rotated
    from nsil.skills.library import TrainedStep
    from nsil.skills.steps import step_data

    schema = nsil.learn_domain(reference.anonymous_graph(reference.stack(3))).actions[0]
    env = make("stack", seed=args.seed)
    settings = key_values(args.policy, "--policy")
    noise = Noise() if args.miss is None else Noise(miss=args.miss)
    for n in args.demos:
        rng = np.random.default_rng(args.seed)
        eps = []
        while len(eps) < n:
            env.reset(env.initial_config())
            options = env.skills(env.detect())
            skill = options[int(rng.integers(len(options)))]
            d = demonstrate(env, skill, seed=int(rng.integers(2**31)), snapshots=False,
                            noise=noise)
            if d.success:
                eps.append({"obs": d.obs, "actions": d.actions, "entities": skill.entities})
        keys = [(k, int(v.shape[-1])) for k, v in eps[0]["obs"].items()]
        seg, data = step_data(schema, eps, keys)
        grasp = next(k for k, s in enumerate(seg.steps) if not s.pattern.moving)
        chosen = data[grasp + 2 : grasp + 4] if args.drop else data[:grasp]
        t0 = time.monotonic()
        trained = []
        for sd in chosen:
            width = sd.episodes[0][0].shape[1]
            policy = DiffusionPolicy(
                width,
                len(sd.free),
                PolicyConfig(**{"iterations": args.iterations, "seed": args.seed, **settings}),
            )
            policy.fit(rotated(sd.episodes, len(sd.focus), sd.free, args.rotations, pose=sd.pose))
            stop = Termination(width).fit(sd.stretches(), sd.goal_groups)
            trained.append(TrainedStep(sd.index, sd.free, sd.held, sd.focus, policy, stop,
                                       anchor=sd.anchor, turns=sd.turns))
        seconds = time.monotonic() - t0
        first = [sd.index + 1 for sd in chosen]
        rows = []
        for trial in range(args.trials):
            env.rng = np.random.default_rng(100 + trial)
            env.reset(env.initial_config())
            options = env.skills(env.detect())
            skill = options[trial % len(options)]
            obj, target = skill.entities[0], skill.entities[-1]
            if args.drop:
                scripted_lift(env, obj, target)
            taken, gaps = [], []
            for step in trained:
                view = step.view(schema, skill.entities, env.obs_keys)
                taken.append(run_step(env, view, step)[0])
                if args.drop:
                    gap = env.scene.pose(obj)[0] - env.top(target)
                    gap[2] -= env.half(obj)[2]  # above the resting height
                else:
                    gap = env.observation()["eef_pos"] - (
                        env.scene.pose(obj)[0] + env.grasp_offset(obj))
                gaps.append(gap)
            rows.append([float(np.linalg.norm(g[:2])) for g in gaps] + [float(gaps[-1][2])])
            across = ", ".join(f"{100 * d:.1f}" for d in rows[-1][:-1])
            print(f"  layout {trial + 1}: steps {taken}, {across} cm across after each step, "
                  f"{100 * rows[-1][-1]:.1f} cm above", flush=True)
        r = 100 * np.array(rows)
        what = "the object from the target's top" if args.drop else "the hand from the grasp point"
        print(f"{n} demonstrations, steps {first} (trained in {seconds:.0f} s), {what}: "
              f"across at the end median {np.median(r[:, -2]):.1f} cm, max "
              f"{np.max(r[:, -2]):.1f} cm, within 1 cm {int(np.sum(r[:, -2] < 1))}/{args.trials}"
              f", within 2 cm {int(np.sum(r[:, -2] < 2))}/{args.trials}; height median "
              f"{np.median(r[:, -1]):.1f} cm, within 2 cm "
              f"{int(np.sum(np.abs(r[:, -1]) < 2))}/{args.trials}", flush=True)


if __name__ == "__main__":
    main()
