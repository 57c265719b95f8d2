"""Symbol grounding in robosuite (Hanoi, 2 disks): classifiers of the learned predicate,
trained on scenes of the explored states, read held-out scenes (pegs displaced elsewhere)
and a scene with one more peg than training had; they survive a save and load."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
import torch

import nsil
from nsil.asp.model import LearnedDomain
from nsil.demos import NO_NOISE, demonstrate
from nsil.envs import make
from nsil.envs.base import Config, Skill
from nsil.envs.goals import entities, named_configs, parse_config, tower_task
from nsil.errors import CheckpointError, InputError
from nsil.examples import hanoi_graph
from nsil.execution import GroundedExecutor, OperatorRun, solve
from nsil.explore.symbolic import model_graph
from nsil.grounding import Grounding, arranged_scenes, layout_of, truth
from nsil.grounding.classifier import ClassifierConfig
from nsil.grounding.grounder import _better, patterns
from nsil.main_job import robot_data_path
from nsil.skills.library import SkillLibrary

FAST = ClassifierConfig(iterations=600)


@pytest.fixture(scope="module")
def trained() -> Iterator[tuple[LearnedDomain, Grounding]]:
    torch.set_num_threads(1)
    env = make("hanoi", disks=2, pegs=3, peg_jitter=0.1, seed=0)
    try:
        graph, _ = model_graph(env)
        learned = nsil.learn_domain(graph, timeout=120)
        scenes = list(arranged_scenes(env, graph, 4, seed=1))
        yield learned, Grounding.fit(learned, scenes, config=FAST, seed=0)
    finally:
        env.close()


def test_scenes_demonstrations_left_train_the_grounding_as_their_states(tmp_path: Path) -> None:
    """A recorded demonstration's first and last observations are scenes of the explored
    states its detector readings name (the ground truth of where moves leave boxes)."""
    from nsil.datasets import Dataset
    from nsil.demos.recording import record
    from nsil.grounding import recorded_scenes

    env = make("hanoi", disks=2, pegs=3, peg_jitter=0.1, seed=0)
    try:
        graph, _ = model_graph(env)
        data = Dataset(tmp_path / "moves.zarr", env="hanoi", mode="a")
        record(env, "MOVE", 2, np.random.default_rng(0), data.append, prelude=0.0)
        episodes = list(Dataset(data.path))
        seen = list(recorded_scenes(layout_of(env), graph, episodes))
    finally:
        env.close()
    assert len(seen) == 2 * len(episodes) == 4
    for (node, scene), (ep, t) in zip(seen, [(e, t) for e in episodes for t in (0, -1)],
                                      strict=True):
        where = "start" if t == 0 else "end"
        assert Config.of(graph.node_attrs(node)["detected"]) == Config.of(ep[where])
        np.testing.assert_allclose(scene.pos[0], np.asarray(ep["obs"]["disk1_pos"])[t])


def test_patterns_are_the_ways_arguments_can_coincide() -> None:
    assert patterns(0) == [()]
    assert patterns(2) == [(0, 0), (0, 1)]
    assert len(patterns(3)) == 5  # the Bell number: xxx, xxy, xyx, xyy, xyz


def test_the_scene_classifier_must_be_significantly_better_to_be_chosen() -> None:
    alone, scene = np.zeros(500, dtype=bool), np.zeros(500, dtype=bool)
    alone[0] = True  # one held-back tuple the tuple-alone classifier misses
    assert not _better(alone, scene)
    alone[:8] = True
    assert _better(alone, scene)
    scene[8:16] = True  # as many new mistakes as it fixes
    assert not _better(alone, scene)


def test_pair_features_do_not_grow_past_what_a_small_scene_shows() -> None:
    """Distances saturate (issue 18): a disk on an end peg of a wide 5-peg row, or above a
    tall tower, is described as a disk on a 3-peg scene's end peg is, and the overlap of
    two large footprints as that of two small ones."""
    from nsil.grounding import Scene
    from nsil.grounding.features import NEAR, pairs

    def scene(x: float, half: float) -> Scene:
        n = 3
        return Scene(names=("disk1", "disk2", "peg1"), kinds=("movable",) * 2 + ("fixed",),
                     half=np.array([[half, half, 0.01], [0.02, 0.02, 0.01], [0.04, 0.04, 0.005]]),
                     pos=np.array([[x, 0.0, 0.9], [0.0, 0.0, 0.82], [0.0, 0.0, 0.8]]),
                     quat=np.tile([0.0, 0.0, 0.0, 1.0], (n, 1)), attr_names=(),
                     attrs=np.zeros((n, 0)), has=np.zeros((n, 0)))

    near, far = pairs(scene(0.3, 0.02)), pairs(scene(0.7, 0.02))
    np.testing.assert_array_equal(near, far)
    assert np.abs(far[..., :4]).max() <= NEAR
    # Footprints: what differs between a small and a large disk 1 is only the size
    # comparison, not how deep their footprints overlap.
    small, large = pairs(scene(0.0, 0.03)), pairs(scene(0.0, 0.09))
    np.testing.assert_array_equal(small[0, 2, 1:4], large[0, 2, 1:4])
    assert not np.array_equal(pairs(scene(0.01, 0.02)), near)  # close by still tells


@pytest.mark.slow
def test_held_out_scenes_and_a_fourth_peg_are_grounded(
    trained: tuple[LearnedDomain, Grounding], tmp_path: Path
) -> None:
    learned, grounding = trained
    env = make("hanoi", disks=2, pegs=3, peg_jitter=0.1, seed=5)
    try:
        graph, _ = model_graph(env)
        held_out = [(truth(learned, 0, n), s) for n, s in arranged_scenes(env, graph, 1, seed=9)]
    finally:
        env.close()
    report = grounding.report(held_out, learned.instances[0].objects)
    assert report.exact == report.scenes == graph.num_nodes, report.summary()
    # One peg more than any training scene: the states of the 2x4 instance, whose true
    # valuations the learned domain's instance for that graph gives.
    env = make("hanoi", disks=2, pegs=4, peg_jitter=0.1, seed=6)
    try:
        big, _ = model_graph(env)
        fitted = nsil.fit_instance(learned, big, timeout=120)
        scenes = [(truth(fitted, 0, n), s) for n, s in arranged_scenes(env, big, 1, seed=3)]
        assert fitted.stats.fewest_atoms
    finally:
        env.close()
    wide = grounding.report(scenes, fitted.instances[0].objects)
    assert wide.exact >= 0.9 * wide.scenes, wide.summary()
    # Saved and loaded, it grounds alike.
    path = tmp_path / "grounding.pt"
    grounding.save(path)
    again = Grounding.load(path)
    assert all(again.atoms(s) == grounding.atoms(s) for _, s in scenes[:5])


def test_bad_grounding_files_and_scenes_say_what_is_wrong(
    trained: tuple[LearnedDomain, Grounding], tmp_path: Path
) -> None:
    _, grounding = trained
    with pytest.raises(CheckpointError, match="no such checkpoint"):
        Grounding.load(tmp_path / "absent.pt")
    damaged = tmp_path / "damaged.pt"
    damaged.write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError, match="not a readable checkpoint"):
        Grounding.load(damaged)
    foreign = tmp_path / "foreign.pt"
    torch.save({"format": "other", "version": 1, "predicates": [], "classifiers": {}}, foreign)
    with pytest.raises(CheckpointError, match="not a grounding"):
        Grounding.load(foreign)
    env = make("hanoi", disks=2, pegs=3, seed=0)
    try:
        scene = layout_of(env).scene(env.reset())
    finally:
        env.close()
    with pytest.raises(InputError, match="no entity 'disk9'"):
        grounding.atoms(scene, ["disk1", "disk9"])


class ScriptedScene(GroundedExecutor):
    """Acts operators with the scripted demonstrator (the skills are not under test)."""

    def run_operator(self, name: str, args: tuple[str, ...]) -> OperatorRun:
        skill = Skill(self.schemas[name.lower()].label, args)
        demo = demonstrate(self.env, skill, noise=NO_NOISE, snapshots=False)
        return OperatorRun(skill.label, args, steps=[demo.steps], limited=[False])


@pytest.mark.slow
def test_a_task_posed_from_scenes_is_planned_acted_and_checked_by_grounding(
    trained: tuple[LearnedDomain, Grounding],
) -> None:
    learned, grounding = trained
    env = make("hanoi", disks=2, pegs=3, peg_jitter=0.1, seed=12)
    try:
        tower = Config.of([("on", "disk1", "disk2"), ("on", "disk2", "peg3")])
        env.reset(tower)
        runner = ScriptedScene(env, learned, SkillLibrary({}), grounding, check_skills=False)
        goal = runner.state()
        env.reset(env.initial_config())
        episode = runner.solve(goal)
    finally:
        env.close()
    assert episode.success, (episode.reason, episode.misses)
    assert (episode.plans, episode.searches, episode.lengths) == (1, ["astar"], [3])
    assert all(op.success for op in episode.operators) and len(episode.operators) == 3


class Fumbling(GroundedExecutor):
    """Skills that do nothing: every operator misses its effects."""

    def run_operator(self, name: str, args: tuple[str, ...]) -> OperatorRun:
        return OperatorRun(self.schemas[name.lower()].label, args, steps=[0], limited=[True])


def test_an_expert_shows_a_missed_operator_again_from_the_state_before_it(
    trained: tuple[LearnedDomain, Grounding], tmp_path: Path
) -> None:
    from nsil.datasets import Dataset
    from nsil.execution.solving import SolveResult, _expert

    learned, grounding = trained
    env = make("hanoi", disks=2, pegs=3, peg_jitter=0.1, seed=5)
    path = tmp_path / "experts.zarr"
    try:
        runner = Fumbling(env, learned, SkillLibrary({}), grounding, check_skills=False)
        env.reset(Config.of([("on", "disk1", "disk2"), ("on", "disk2", "peg3")]))
        goal = runner.state()
        result = SolveResult("hanoi", {"disks": 2}, 0)
        options = {"disks": 2, "pegs": 3, "peg_jitter": 0.1, "control_freq": 20}
        starts, episodes = [], []
        for _ in range(2):  # the second task finds the one showing allowed kept already
            starts.append(env.reset(env.initial_config()))
            show = _expert(env, path, options, result, None, 0, 1)
            episodes.append(runner.solve(goal, on_miss=show))
        # A binding that is no legal move (disk2 onto the smaller disk1) is not shown.
        env.reset(env.initial_config())
        show = _expert(env, path, options, SolveResult("hanoi", {"disks": 2}, 0), None, 0, 5)
        illegal = show("MOVE", ("disk2", "disk1", "disk1"), env.state())
    finally:
        env.close()
    for episode in episodes:
        assert not episode.success and len(episode.operators) == 1
    assert episodes[0].reason.endswith("missed (an expert showed it)")
    assert episodes[1].reason.endswith("missed (no expert showing left of 1)")
    assert illegal.endswith("could not show it: it is no legal move of the scene there")
    data = Dataset(path)
    assert len(data) == 1 and result.experts == data.names()
    shown = data.episode(0)
    first = episodes[0].operators[0]
    assert shown["success"] and shown["label"] == first.label == "MOVE"
    assert tuple(shown["entities"]) == first.args
    # Shown from where the skill started, not from where it left the scene.
    assert np.allclose(shown["obs"]["disk1_pos"][0], starts[0]["disk1_pos"], atol=1e-3)


def test_named_configurations_and_written_ones_come_from_the_options_alone() -> None:
    named = named_configs("hanoi", {"disks": 2, "pegs": 4})
    assert list(named) == ["tower:peg1", "tower:peg2", "tower:peg3", "tower:peg4"]
    assert named["tower:peg4"] == Config.of([("on", "disk1", "disk2"), ("on", "disk2", "peg4")])
    start, goal = tower_task("stack", {"cubes": 2})
    assert str(start) == "(on cube1 table) (on cube2 table)"
    assert str(goal) == "(on cube1 cube2) (on cube2 table)"
    objects = entities("hanoi", {"disks": 2})
    assert objects == ["disk1", "disk2", "peg1", "peg2", "peg3"]
    assert parse_config("(on disk1 peg2) on disk2 peg3", objects) == parse_config(
        "on disk2 peg3, on disk1 peg2", objects
    )
    with pytest.raises(InputError, match="'disk3', which is not an object here"):
        parse_config("on disk3 peg1", objects)
    with pytest.raises(InputError, match="no atoms"):
        parse_config(" , ", objects)
    with pytest.raises(InputError, match="tower tasks exist for hanoi and stack"):
        tower_task("kitchen")


def test_solve_refuses_a_task_it_cannot_pose_before_the_scene_loads(
    trained: tuple[LearnedDomain, Grounding],
) -> None:
    learned, grounding = trained
    library = SkillLibrary.load(robot_data_path() / "skills", device="cpu")
    with pytest.raises(InputError, match="'tower:peg9' is not a configuration"):
        solve("hanoi", learned, library, grounding, goal="tower:peg9")
    with pytest.raises(InputError, match="the start must be a name or a Config"):
        solve("hanoi", learned, library, grounding, goal="random", start=frozenset())
    other = nsil.learn_domain(hanoi_graph(1, 3), timeout=60)
    with pytest.raises(InputError, match="trained for another"):
        solve("hanoi", other, library, grounding, goal="tower:peg3")
    with pytest.raises(InputError, match="the skills have no 'MOVE'"):
        solve("hanoi", learned, SkillLibrary({}), grounding, goal="tower:peg3")
    with pytest.raises(InputError, match=r"first must be an integer from 0 to episodes \(2\)"):
        solve("hanoi", learned, library, grounding, goal="tower:peg3", episodes=2, first=3)
    with pytest.raises(InputError, match="first and experts do not go together"):
        solve("hanoi", learned, library, grounding, goal="tower:peg3", episodes=2, first=1,
              experts="x.zarr")


@pytest.mark.slow
def test_cli_grounds_and_solves_a_scene_posed_task_with_the_shipped_skills(
    trained: tuple[LearnedDomain, Grounding], tmp_path: Path
) -> None:
    """The shipped skills (trained on 3 disks) move the 2-disk tower to the last peg,
    from a domain and grounding learned on 2 disks; `nsil ground` writes a grounding
    beside the domain that `nsil solve` reads by default."""
    from test_cli import run

    learned, grounding = trained
    env = make("hanoi", disks=2, pegs=3, seed=0)
    try:
        graph, _ = model_graph(env)
    finally:
        env.close()
    graph.save(tmp_path / "graph.json")
    learned.save(tmp_path / "domain")
    r = run("ground", "hanoi", "--graph", str(tmp_path / "graph.json"), "--domain",
            str(tmp_path / "domain"), "--per-node", "1", "--iterations", "20", "--set",
            "disks=2", "--json", str(tmp_path / "accuracy.json"))
    assert r.returncode == 0, r.stderr
    assert "fresh scenes:" in r.stdout and "states exact" in r.stdout
    assert Grounding.load(tmp_path / "domain" / "grounding.pt").domain == grounding.domain
    assert json.loads((tmp_path / "accuracy.json").read_text())["scenes"] == graph.num_nodes
    # Solved with the fixture's better-trained grounding.
    grounding.save(tmp_path / "domain" / "grounding.pt")
    skills = robot_data_path() / "skills"
    r = run("solve", "hanoi", "--domain", str(tmp_path / "domain"), "--skills", str(skills),
            "--goal", "tower:peg3", "--set", "disks=2", "--set", "peg_jitter=0.1", "--seed",
            "4", "--json", str(tmp_path / "solved.json"), "--pictures")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "task 1/1: initial -> tower:peg3: solved" in r.stdout
    assert r.stdout.count("  task 1: MOVE(") >= 3
    assert "solved 1/1 task(s)" in r.stdout
    task = json.loads((tmp_path / "solved.json").read_text())["tasks"][0]
    assert task["success"] and task["lengths"][0] == 3 and task["searches"][0] == "astar"
    # Each operator's pictures, before and after, beside the report; the page shows them.
    first = task["operators"][0]["pictures"]
    assert first == ["solved-pictures/task001-op001-start.png",
                     "solved-pictures/task001-op001-end.png"]
    assert len(list((tmp_path / "solved-pictures").iterdir())) == 2 * len(task["operators"])
    from fastapi.testclient import TestClient

    from nsil.web.app import create_app

    with TestClient(create_app(tmp_path)) as page:
        shown = page.get("/api/episodes", params={"id": "solved.json"}).json()
        assert all(o["pictures"] for o in shown["tasks"][0]["operators"])
        png = page.get("/api/episodes/picture", params={"id": "solved.json", "task": 0, "op": 0,
                                                        "which": "end"})
        assert png.status_code == 200
        assert png.content == (tmp_path / first[1]).read_bytes()
    r = run("solve", "hanoi", "--domain", str(tmp_path / "domain"), "--skills", str(skills),
            "--goal", "on disk1 peg9", "--set", "disks=2")
    assert r.returncode == 2 and "'peg9', which is not an object here" in r.stderr
    r = run("solve", "hanoi", "--domain", str(tmp_path / "domain"), "--skills", str(skills),
            "--goal", "tower:peg9")
    assert r.returncode == 2 and "'tower:peg9' is not a configuration hanoi names" in r.stderr
