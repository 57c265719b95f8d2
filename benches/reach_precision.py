"""How precisely the learned reach (MOVE's action steps before the grasp: across, then down)
brings the hand to the cube it should grasp, from new stack layouts: each step runs until
its learned termination fires (or its step limit), as the executor runs it.

    python benches/reach_precision.py --demos 5 --iterations 5000 --trials 10
    python benches/reach_precision.py --demos 5 --iterations 5000 \
        --policy obs_floor=0.1 --policy obs_noise=0.05

Records the demonstrations, segments them, trains the reach's steps (diffusion policy on the
step's focused view with ``--rotations`` turned copies, and termination classifier, as
``train_skills`` does) and reports, per new layout, the horizontal hand-to-grasp-point
distance and the height above the grasp point when the last reach step ends.
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--demos", type=int, nargs="+", default=[5])
    ap.add_argument("--iterations", type=int, default=5000)
    ap.add_argument("--trials", type=int, default=10)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--rotations", type=int, default=16)
    ap.add_argument("--policy", action="append", default=[], metavar="KEY=VALUE")
    args = ap.parse_args()

    import torch

    torch.set_num_threads(1)
    import nsil
    from nsil import reference
    from nsil.cli_envs import key_values
    from nsil.demos import demonstrate
    from nsil.envs import make
    from nsil.executor import run_step
    from nsil.policy import DiffusionPolicy, PolicyConfig, Termination
    from nsil.skills.augment import rotated
    from nsil.skills.library import TrainedStep
    from nsil.skills.oracle import View
    from nsil.skills.steps import step_data

    schema = nsil.learn_domain(reference.anonymous_graph(reference.stack(3))).actions[0]
    env = make("stack", seed=args.seed)
    settings = key_values(args.policy, "--policy")
    for n in args.demos:
        rng = np.random.default_rng(args.seed)
        eps = []
        while len(eps) < n:
            env.reset(env.initial_config())
            options = env.skills(env.detect())
            skill = options[int(rng.integers(len(options)))]
            d = demonstrate(env, skill, seed=int(rng.integers(2**31)), snapshots=False)
            if d.success:
                eps.append({"obs": d.obs, "actions": d.actions, "entities": skill.entities})
        keys = [(k, int(v.shape[-1])) for k, v in eps[0]["obs"].items()]
        seg, data = step_data(schema, eps, keys)
        grasp = next(k for k, s in enumerate(seg.steps) if not s.pattern.moving)
        reach = data[:grasp]
        t0 = time.monotonic()
        trained = []
        for sd in reach:
            width = sd.episodes[0][0].shape[1]
            policy = DiffusionPolicy(
                width,
                len(sd.free),
                PolicyConfig(**{"iterations": args.iterations, "seed": args.seed, **settings}),
            )
            policy.fit(rotated(sd.episodes, len(sd.focus), sd.free, args.rotations))
            stop = Termination(width).fit(sd.stretches(), sd.goal_candidates)
            trained.append(TrainedStep(sd.index, sd.free, sd.held, sd.focus, policy, stop,
                                       anchor=sd.anchor))
        seconds = time.monotonic() - t0
        dist, high = [], []
        for trial in range(args.trials):
            env.rng = np.random.default_rng(100 + trial)
            env.reset(env.initial_config())
            options = env.skills(env.detect())
            skill = options[trial % len(options)]
            taken = []
            for step in trained:
                view = View.of(schema, skill.entities, env.obs_keys, focus=step.focus,
                               anchor=step.anchor)
                taken.append(run_step(env, view, step)[0])
            obj = skill.entities[0]
            target = env.scene.pose(obj)[0] + env.grasp_offset(obj)
            gap = env.observation()["eef_pos"] - target
            dist.append(float(np.linalg.norm(gap[:2])))
            high.append(float(gap[2]))
            print(f"  layout {trial + 1}: steps {taken}, {100 * dist[-1]:.1f} cm across, "
                  f"{100 * high[-1]:.1f} cm above the grasp point", flush=True)
        print(
            f"{n} demonstrations, reach = steps 1-{grasp} (trained in {seconds:.0f} s): "
            f"across median {100 * np.median(dist):.1f} cm, max {100 * np.max(dist):.1f} cm, "
            f"within 2 cm {sum(d < 0.02 for d in dist)}/{args.trials}; above the grasp point "
            f"median {100 * np.median(high):.1f} cm, within 2 cm "
            f"{sum(abs(h) < 0.02 for h in high)}/{args.trials}",
            flush=True,
        )


if __name__ == "__main__":
    main()
