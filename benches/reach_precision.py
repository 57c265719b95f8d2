"""How precisely a trained reach policy (the first action step of MOVE) brings the hand to
the cube it should grasp, from new stack layouts: a check of the policy alone, without
termination or the rest of the skill.

    python benches/reach_precision.py --demos 5 20 --iterations 3000 --trials 10
    python benches/reach_precision.py --demos 5 --iterations 8000 \
        --policy obs_floor=0.1 --policy obs_noise=0.05

Records the demonstrations, segments them, trains the reach step's diffusion policy (on the
step's focused view, with ``--rotations`` turned copies of each demonstration, as
``train_skills`` does), runs it for 64 control steps from each new layout and reports the
horizontal hand-to-cube distance at the end, the height above the grasp point, and the
closest the hand came.
"""

from __future__ import annotations

import argparse
import time
from collections import deque

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--demos", type=int, nargs="+", default=[5, 20])
    ap.add_argument("--iterations", type=int, default=3000)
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
    from nsil.policy import DiffusionPolicy, PolicyConfig
    from nsil.skills.augment import rotated
    from nsil.skills.oracle import View
    from nsil.skills.steps import full_action, step_data

    schema = nsil.learn_domain(reference.anonymous_graph(reference.stack(3))).actions[0]
    env = make("stack", seed=args.seed)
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
        _, data = step_data(schema, eps, keys)
        reach = data[0]
        t0 = time.monotonic()
        settings = key_values(args.policy, "--policy")
        policy = DiffusionPolicy(
            reach.episodes[0][0].shape[1],
            len(reach.free),
            PolicyConfig(**{"iterations": args.iterations, "seed": args.seed, **settings}),
        )
        policy.fit(rotated(reach.episodes, len(reach.focus), reach.free, args.rotations))
        seconds = time.monotonic() - t0
        dist, high, closest = [], [], []
        for trial in range(args.trials):
            env.rng = np.random.default_rng(100 + trial)
            env.reset(env.initial_config())
            options = env.skills(env.detect())
            skill = options[trial % len(options)]
            view = View.of(schema, skill.entities, env.obs_keys, focus=reach.focus)
            history = deque([view(env.observation())], maxlen=policy.cfg.n_obs)
            end_z = float(np.mean([o[-1, 2] for o, _ in reach.episodes]))
            best = np.inf
            for k in range(64 // policy.cfg.n_action):
                gap = env.observation()["eef_pos"] - env.scene.pose(skill.entities[0])[0]
                best = min(best, float(np.linalg.norm(gap)))
                for free in policy.act(np.stack(history), seed=k):
                    env.step(full_action(reach.held, reach.free, free))
                    history.append(view(env.observation()))
            gap = env.observation()["eef_pos"] - env.scene.pose(skill.entities[0])[0]
            dist.append(float(np.linalg.norm(gap[:2])))
            high.append(float(gap[2] + end_z))  # end_z: the view's cube-minus-hand offset
            closest.append(best)
        print(
            f"{n} demonstrations (trained in {seconds:.0f} s): hand to cube after 64 steps "
            f"median {100 * np.median(dist):.1f} cm, max {100 * np.max(dist):.1f} cm, "
            f"within 2 cm {sum(d < 0.02 for d in dist)}/{args.trials}; above the grasp "
            f"height median {100 * np.median(high):.1f} cm, within 2 cm "
            f"{sum(abs(h) < 0.02 for h in high)}/{args.trials}; closest "
            f"{100 * np.median(closest):.1f} cm (median)",
            flush=True,
        )


if __name__ == "__main__":
    main()
