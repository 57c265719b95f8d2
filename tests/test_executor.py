"""The whole loop on tiny data: explore nut assembly, learn its domain, train every action
step for a few iterations, then plan and act one short episode in the simulator."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch

import nsil
from conftest import TINY_POLICY
from nsil.datasets import Dataset
from nsil.envs import make
from nsil.envs.base import Config
from nsil.execution import Executor
from nsil.explore import DetectorMatcher, explore, finish
from nsil.policy import PolicyConfig, TerminationConfig
from nsil.skills.library import SkillLibrary, train_skills


def node_with(graph: nsil.Graph, reading: Config) -> str | None:
    """The explored node whose detector reading is ``reading``."""
    return next(
        (n for n in graph.nodes if Config.of(graph.node_attrs(n)["detected"]) == reading), None
    )


@pytest.mark.slow
def test_plan_and_act_runs_learned_steps_and_checks_effects(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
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
        # The seeds the training used, recorded so a held-out evaluation can refuse them.
        shown = sorted({int(ep["seed"]) for ep in Dataset(data.path) if ep["success"]})
        seeds = {"policy": tiny.seed, "termination": 0, "demonstrations": shown}
        assert lib.training_seeds == seeds
        assert lib.trained_on == {"env": "nut-assembly", "robots": ["Panda"]}
        assert json.loads((tmp_path / "skills" / "skills.json").read_text())[
            "training_seeds"] == seeds
        move = lib.skills["MOVE"]
        # The four recorded moves, segmented: to the nut, grasp (still), up, across, down,
        # release (still), up; a still step has no policy.
        assert move.demos == 4
        assert [st.free for st in move.steps] == [[0, 1, 2], [], [2], [0, 1], [2], [], [2]]
        assert all((st.policy is None) == (not st.free) for st in move.steps)
        # Saved step by step and loaded back: the same layout, terminations and actions.
        again = SkillLibrary.load(tmp_path / "skills")
        assert again.trained_on == lib.trained_on

        def layout(skill: Any) -> list[Any]:
            return [
                (s.free, s.focus, s.anchor, s.turns, s.axes, s.attitude, s.stop.dims,
                 s.stop.limit, s.stop.duration)
                for s in skill.steps
            ]  # fmt: skip

        assert layout(again.skills["MOVE"]) == layout(move)
        for st, back in zip(move.steps, again.skills["MOVE"].steps, strict=True):
            if st.policy is not None:
                x = np.zeros((st.policy.cfg.n_obs, st.policy.obs_dim), dtype=np.float32)
                assert np.allclose(back.policy.act(x, seed=1), st.policy.act(x, seed=1))
        # One short episode from the initial state to the farthest node.
        env.reset(env.initial_config())
        runner = Executor(env, learned, again, graph, max_plans=1, probe=env.detect)
        assert runner.where() == "s0"
        goal = graph.nodes[-1]
        heard: list[object] = []
        episode = runner.solve(goal, on_operator=heard.append)
        assert heard == episode.operators  # each operator reported as it ended
        # The first operator is the plan's first action, expected to lead where the graph's
        # edge with its entities goes.
        problem = learned.problem_pddl(0, init_node="s0", goal_node=goal)
        first = nsil.plan(learned.domain_pddl, problem)[0]
        op = episode.operators[0]
        assert (op.label, op.args) == ("MOVE", first.args)
        assert op.expected == next(
            e.target
            for k, e in enumerate(graph.edges)
            if e.source == "s0" and tuple(graph.edge_attrs(k)["entities"]) == first.args
        )
        # Each step ran until its termination fired or its limit: the limit counts the
        # step's first observation, so a limited step took limit - 1 control steps (a
        # moving step still closing in goes on, up to stretch times its limit, and is
        # limited once it stops closing in past its limit), and a timed still step exactly
        # its duration.
        assert len(op.steps) == len(op.limited) == len(op.probes) == len(move.steps)
        for n, lim, st in zip(op.steps, op.limited, move.steps, strict=True):
            longest = math.ceil(st.stop.cfg.stretch * st.stop.limit) - 1
            assert 0 <= n <= longest and lim == (n >= st.stop.limit - 1)
            if st.stop.duration is not None and st.stop.duration < st.stop.limit - 1:
                assert n == st.stop.duration and not lim
        # The executor's verdict is the detector's: where the scene was after an operator's
        # last step is the node with that reading (the tiny policies usually miss).
        for o in episode.operators:
            assert o.reached == node_with(graph, o.probes[-1])
            assert o.success == (o.reached == o.expected)
        last = episode.operators[-1]
        assert last.probes[-1] == env.detect()
        # One plan (max_plans=1): its operators ran until the first miss.
        assert episode.plans == 1
        assert all(o.success for o in episode.operators[:-1])
        assert episode.success == (last.success and last.reached == goal)
        if not last.success:
            assert episode.reason == "no success within 1 plans"
            assert episode.failed_step == (
                f"MOVE({', '.join(last.args)}) reached {last.reached or 'no known state'}, "
                f"not {last.expected}"
            )
        # The same through the command line: train (resuming the saved steps) and run.
        from nsil.cli import main

        learned.save(tmp_path / "learned")
        graph.save(tmp_path / "graph.json")
        train = ["train", str(data.path), "--domain", str(tmp_path / "learned")]
        train += ["--iterations", "20"]
        # Resuming with other settings is refused, with the settings named, before any
        # training: the saved skills stay as they were.
        saved = (tmp_path / "skills" / "skills.json").read_bytes()
        capsys.readouterr()
        assert main([*train, "-o", str(tmp_path / "skills")]) == 2
        horizon = f"horizon: {TINY_POLICY['horizon']} there, {PolicyConfig().horizon} here"
        assert horizon in capsys.readouterr().err
        assert (tmp_path / "skills" / "skills.json").read_bytes() == saved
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
                "--pictures",
            ]
        )
        report = json.loads((tmp_path / "run.json").read_text())
        assert report["format"] == "nsil-solve" and len(report["tasks"]) == 1
        ran = report["tasks"]
        assert status == (0 if ran[0]["success"] else 1) and ran[0]["goal"] == goal
        assert ran[0]["start"] in graph.nodes and ran[0]["operators"]
        # Every operator's pictures, before and after, beside the report (what the page shows).
        for op in ran[0]["operators"]:
            names = op["pictures"]
            assert len(names) == 2
            for name in names:
                assert (tmp_path / name).read_bytes().startswith(b"\x89PNG")
        _check_finetune(again, data.path, learned, tmp_path, capsys)
        # A miss names the operator and where the scene went instead.
        if not ran[0]["success"]:
            failed = re.fullmatch(r"MOVE\((.+)\) reached (.+), not (s\d+)", ran[0]["failed"])
            assert failed is not None and failed[3] in graph.nodes
            assert ran[0]["reason"] in (
                "no success within 4 plans",
                "the scene matches no known state",
            )
    finally:
        env.close()


def _check_finetune(
    lib: SkillLibrary, data: Path, learned: Any, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Fine-tuning one step trains that step's policy further and leaves every other step,
    and the library it started from, as they were; the CLI writes only a new folder."""
    from nsil.cli import main
    from nsil.errors import InputError
    from nsil.skills.finetune import finetune_skills

    before = lib.skills["MOVE"].steps[0].policy
    trained_for = before.step
    weights = [p.detach().clone() for p in before.ema.parameters()]
    tuned = finetune_skills(lib, list(Dataset(data)), learned, {"MOVE": [1]}, iterations=10,
                            rotations=0)
    step1 = tuned.skills["MOVE"].steps[0].policy
    assert step1.step == trained_for + 10 and before.step == trained_for
    assert any(not torch.equal(a, b) for a, b in zip(weights, step1.ema.parameters(), strict=True))
    assert all(torch.equal(a, b) for a, b in zip(weights, before.ema.parameters(), strict=True))
    for old, new in zip(lib.skills["MOVE"].steps[1:], tuned.skills["MOVE"].steps[1:], strict=True):
        assert new.policy is old.policy
    assert tuned.skills["MOVE"].info["finetuned"]["steps"] == [1]
    assert tuned.trained_on == lib.trained_on
    # The demonstrations it was tuned on join the seeds no evaluation may draw from.
    recorded = set((tuned.training_seeds or {})["demonstrations"])
    assert recorded >= {ep["seed"] for ep in Dataset(data)} | set(
        (lib.training_seeds or {}).get("demonstrations") or [])
    with pytest.raises(InputError, match="holds every dimension"):
        finetune_skills(lib, list(Dataset(data)), learned, {"MOVE": [2]})
    with pytest.raises(InputError, match="MOVE has steps 1-7, not 9"):
        finetune_skills(lib, list(Dataset(data)), learned, {"MOVE": [9]})
    args = ["finetune", str(data), "--domain", str(tmp_path / "learned"), "--skills",
            str(tmp_path / "skills"), "--step", "MOVE:3", "--iterations", "5", "--rotations", "0"]
    saved = (tmp_path / "skills" / "skills.json").read_bytes()
    capsys.readouterr()
    assert main([*args, "-o", str(tmp_path / "skills")]) == 2
    assert "not over the ones they start from" in capsys.readouterr().err
    assert main([*args, "-o", str(tmp_path / "tuned")]) == 0
    assert "MOVE step 3: 5 more iterations" in capsys.readouterr().out
    assert (tmp_path / "skills" / "skills.json").read_bytes() == saved
    back = SkillLibrary.load(tmp_path / "tuned")
    assert back.skills["MOVE"].steps[2].policy.step == lib.skills["MOVE"].steps[2].policy.step + 5
