"""The whole loop on tiny data: explore nut assembly, learn its domain, train every action
step for a few iterations, then plan and act one short episode in the simulator."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import torch

import nsil
from conftest import TINY_POLICY
from nsil.datasets import Dataset
from nsil.envs import make
from nsil.executor import Executor
from nsil.explore import DetectorMatcher, explore, finish
from nsil.policy import PolicyConfig, TerminationConfig
from nsil.skills.library import SkillLibrary, train_skills


def test_plan_and_act_runs_learned_steps_and_checks_effects(tmp_path: Path) -> None:
    torch.set_num_threads(1)
    env = make("nut-assembly", seed=0)
    try:
        data = Dataset(tmp_path / "nuts.zarr", env=env.name, mode="a")
        ex = explore(env, DetectorMatcher(), seed=0, dataset=data)
        graph = finish(ex.graph)
        learned = nsil.learn_domain(graph, timeout=120)
        tiny = PolicyConfig(
            **TINY_POLICY,  # type: ignore[arg-type]
            iterations=20,
            warmup=5,
            batch=16,
            checkpoint_every=10,
        )
        lib = train_skills(
            list(Dataset(data.path)),
            learned,
            policy_config=tiny,
            termination_config=TerminationConfig(iterations=20),
            folder=tmp_path / "skills",
        )
        move = lib.skills["MOVE"]
        assert len(move.steps) >= 4 and move.demos == 4
        assert any(st.policy is not None for st in move.steps)
        # Saved step by step and loaded back.
        again = SkillLibrary.load(tmp_path / "skills")

        def layout(skill: Any) -> list[Any]:
            return [(s.free, s.focus, s.anchor, s.turns, s.axes, s.attitude) for s in skill.steps]

        assert layout(again.skills["MOVE"]) == layout(move)
        # One short episode from the initial state to the farthest node.
        env.reset(env.initial_config())
        runner = Executor(env, learned, again, graph, max_plans=1, probe=env.detect)
        assert runner.where() == "s0"
        goal = graph.nodes[-1]
        heard: list[object] = []
        episode = runner.solve(goal, on_operator=heard.append)
        assert episode.plans == 1 and episode.operators
        assert heard == episode.operators  # each operator reported as it ended
        op = episode.operators[0]
        assert op.label == "MOVE" and len(op.steps) == len(move.steps)
        # Each step stopped by its termination or its step limit.
        assert all(0 <= n <= st.stop.limit for n, st in zip(op.steps, move.steps, strict=True))
        assert len(op.limited) == len(op.probes) == len(op.steps)
        # A step marked as stopped by its limit ran that long.
        ran = zip(op.limited, op.steps, move.steps, strict=True)
        assert all(n >= st.stop.limit - 1 for lim, n, st in ran if lim)
        assert op.probes[-1] == env.detect()  # the detector's reading after the last step
        assert op.expected in graph.nodes
        assert episode.success == (op.reached == goal) or not op.success
        if not episode.success:
            assert episode.failed_step is not None or episode.reason
        # The same through the command line: train (resuming the saved steps) and run.
        from nsil.cli import main

        learned.save(tmp_path / "learned")
        graph.save(tmp_path / "graph.json")
        train = ["train", str(data.path), "--domain", str(tmp_path / "learned")]
        train += ["--iterations", "20"]
        # Resuming with other settings is refused, with the settings named.
        assert main([*train, "-o", str(tmp_path / "skills")]) == 2
        tiny_cli = [
            f"--policy={k}={v}"
            for k, v in (
                ("horizon", 8),
                ("n_obs", 2),
                ("n_action", 4),
                ("width", 32),
                ("layers", 1),
                ("heads", 2),
            )
        ]
        assert main([*train, "-o", str(tmp_path / "skills2"), *tiny_cli]) == 0
        status = main(
            [
                "run",
                "nut-assembly",
                "--domain",
                str(tmp_path / "learned"),
                "--graph",
                str(tmp_path / "graph.json"),
                "--skills",
                str(tmp_path / "skills"),
                "--task",
                goal,
                "--episodes",
                "1",
                "--json",
                str(tmp_path / "run.json"),
            ]
        )
        ran = json.loads((tmp_path / "run.json").read_text())
        assert len(ran) == 1 and status == (0 if ran[0]["success"] else 1)
    finally:
        env.close()
