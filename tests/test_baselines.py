"""The baselines (issue 20): full-task demonstrations (scripted skills chained along a
shortest plan, one continuous trajectory with its operations, kept in a dataset) and IL
trained on them and acted."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from conftest import TINY_POLICY
from nsil.baselines.full_task import TASK, demonstrate_task, shortest_skills, tasks
from nsil.baselines.high_level import HighLevel, HighLevelConfig, decisions
from nsil.baselines.hil import HIL, run_hil, train_hil
from nsil.baselines.il import ILPolicy, run_task, train_il
from nsil.datasets import Dataset, DatasetError
from nsil.demos import Noise
from nsil.envs import make
from nsil.envs.base import Config
from nsil.envs.goals import named_configs
from nsil.errors import CheckpointError, InputError
from nsil.evaluate import Seeds, evaluate_baseline
from nsil.explore.symbolic import model_graph
from nsil.policy import PolicyConfig, TerminationConfig


@pytest.mark.slow
def test_a_full_task_demonstration_chains_a_shortest_plan(tmp_path: Path) -> None:
    options = {"cubes": 3}
    env = make("stack", seed=0, **options)
    try:
        named = named_configs("stack", options)
        # Stacking three cubes from the table takes two moves, and the search finds them.
        plan = shortest_skills(env, named["table"], named["tower"])
        assert [str(s) for s in plan] == ["MOVE(cube2, table, cube3)", "MOVE(cube1, table, cube2)"]
        assert shortest_skills(env, named["tower"], named["tower"]) == []
        kinds = []
        data = Dataset(tmp_path / "tasks.zarr", env="stack", env_config=options, mode="a")
        for kind, start, goal, seed in tasks(env, 2, seed=5, options=options):
            kinds.append(kind)
            demo = demonstrate_task(env, start, goal, seed=seed, noise=Noise(miss=0.015))
            assert demo.success and demo.end == goal and demo.skill.label == TASK
            # The operations follow each other and cover every action.
            assert demo.operations[0][1] == 0 and demo.operations[-1][2] == demo.steps
            assert all(a[2] == b[1] for a, b in zip(demo.operations, demo.operations[1:],
                                                     strict=False))
            assert [op[0] for op in demo.operations] == shortest_skills(env, start, goal)
            assert all(len(v) == demo.steps + 1 for v in demo.obs.values())
            data.append(demo)
        assert kinds == ["tower", "random"]
        # Stack's moves cannot be undone: every random task's goal is one its start leads
        # to (a grid's IL cell once drew one it does not).
        for _, start, goal, _ in tasks(env, 40, seed=6, options=options):
            assert start != goal and shortest_skills(env, start, goal)
        # IL: one policy over whole tasks, on absolute observations, trained and acted.
        torch.set_num_threads(1)
        tiny = PolicyConfig(**TINY_POLICY, iterations=20, warmup=5, batch=16)  # type: ignore[arg-type]
        il = train_il(list(Dataset(data.path)), config=tiny, folder=tmp_path / "il")
        assert il.demos == 2 and il.keys == sorted(il.keys) and "eef_pos" in il.keys
        again = ILPolicy.load(tmp_path / "il")
        assert (again.keys, again.env, again.demos) == (il.keys, "stack", 2)
        start, goal = named["table"], named["tower"]
        run = run_task(env, again, start, goal, max_steps=30, seed=3)
        assert run.plan_length == 2 and 0.0 <= run.advancement <= 1.0
        assert run.success or run.steps == 30  # 20 iterations stack nothing
        assert run.to_json()["goal"] == str(goal)
        # H-IL's high level: the next skill and objects from one point, or (Dense) from
        # the operation starts so far; it learns the demonstrations' choices.
        episodes = list(Dataset(data.path))
        for dense in (False, True):
            high = HighLevel.fit(episodes, dense=dense, config=HighLevelConfig(iterations=300))
            shown = {skill for _, skill in decisions(episodes, high.keys)}
            assert high.accuracy(episodes) == 1.0 and set(high.choices) == shown
            high.save(tmp_path / f"high-{dense}")
            back = HighLevel.load(tmp_path / f"high-{dense}")
            seen = [seen for seen, _ in decisions(episodes, back.keys)]
            assert [back.pick(s) for s in seen] == [high.pick(s) for s in seen]
        # H-IL: that high level over low-level skills cut from the same demonstrations,
        # each step seeing every object relative to the hand (alpha without gamma).
        hil = train_hil(episodes, policy_config=tiny, rotations=0,
                        termination_config=TerminationConfig(iterations=20),
                        high_config=HighLevelConfig(iterations=300), folder=tmp_path / "hil")
        assert hil.method == "hil" and all(len(s.steps) > 2 for s in hil.skills.skills.values())
        move = hil.skills.skills["MOVE"].steps[0]
        assert move.sees_all and move.focus == list(range(len(move.focus)))
        view = move.view(hil.domain.actions[0], ("cube1", "table", "cube2"), env.obs_keys)
        assert set(view.objects) == {"cube1", "cube2", "cube3", "table"}
        again_hil = HIL.load(tmp_path / "hil")
        assert again_hil.skills.skills["MOVE"].steps[0].sees_all
        run = run_hil(env, again_hil, start, goal, max_operations=1, seed=2)
        assert run.plan_length == 2 and 0.0 <= run.advancement <= 1.0 and run.steps > 0
        # Evaluated like N-S: the same tasks, layouts and noise from the evaluation seed.
        graph, _ = model_graph(env)
        with pytest.raises(InputError, match="is a policy training seed"):
            evaluate_baseline("stack", il, graph, episodes=1, seed=tiny.seed, tasks="tower",
                              env_options=options)
        ev = evaluate_baseline("stack", again, graph, episodes=1, seed=77, tasks="tower",
                               env_options=options)
        (episode,) = ev.episodes
        assert episode.layout_seed == Seeds.derive(77).episode("layout", 0)
        assert episode.advancement is not None and 0.0 <= episode.advancement <= 1.0
        assert ev.training_seeds["demonstrations"] == sorted(
            ep["seed"] for ep in episodes if ep["success"])
        (tmp_path / "high-True" / "high_level.pt").write_bytes(b"not torch")
        with pytest.raises(CheckpointError, match="not a readable checkpoint"):
            HighLevel.load(tmp_path / "high-True")
    finally:
        env.close()
    first = Dataset(tmp_path / "tasks.zarr").episode(0)
    assert first["label"] == TASK and [op["entities"] for op in first["operations"]] == [
        ["cube2", "table", "cube3"], ["cube1", "table", "cube2"]]
    assert np.shape(first["actions"])[0] == first["operations"][-1]["end"]
    # Operations that overlap are damage, named as such.
    attrs = tmp_path / "tasks.zarr" / "episodes" / first["name"] / "zarr.json"
    meta = json.loads(attrs.read_text())
    meta["attributes"]["operations"][1]["start"] -= 1
    attrs.write_text(json.dumps(meta))
    with pytest.raises(DatasetError, match="operations must follow each other"):
        Dataset(tmp_path / "tasks.zarr").episode(0)


def test_no_plan_is_a_clear_error() -> None:
    class Line:  # a toy transition model: 0 -> 1 -> 2, nothing reaches 9
        def skills(self, config: Config) -> list[object]:
            n = int(next(iter(config.atoms))[1])
            return [("STEP", n)] if n < 2 else []

        def expected(self, config: Config, skill: tuple[str, int]) -> Config:
            return Config.of([("at", str(skill[1] + 1))])

    line = Line()
    at = Config.of([("at", "0")])
    assert shortest_skills(line, at, Config.of([("at", "2")])) == [("STEP", 0), ("STEP", 1)]  # type: ignore[arg-type,comparison-overlap]
    with pytest.raises(ValueError, match="cannot be reached"):
        shortest_skills(line, at, Config.of([("at", "9")]))  # type: ignore[arg-type]
