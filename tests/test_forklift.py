"""The forklift domains (issue 21): a MuJoCo warehouse with a rear-steered forklift, its
detector, scripted skills, and the graph and domain explored from it."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

import nsil
from nsil import reference
from nsil.actions import FORKLIFT
from nsil.asp.learner import fit_instance
from nsil.demos import demonstrate
from nsil.envs import ENVIRONMENTS, action_layout, make
from nsil.envs.base import Config, Skill
from nsil.envs.warehouse import MAX_STEER, WHEELBASE
from nsil.errors import OptionError
from nsil.explore import DetectorMatcher, explore, finish


def test_the_registry_has_six_environments_and_the_forklift_its_own_actions() -> None:
    assert len(ENVIRONMENTS) == 6 and {"forklift", "pallet-storage"} <= set(ENVIRONMENTS)
    for name in ("forklift", "pallet-storage"):
        layout = action_layout(name)
        assert layout is FORKLIFT and layout.dim == 3
        assert layout.translation == () and layout.gripper is None
    with pytest.raises(OptionError, match="pallets"):
        make("pallet-storage", pallets=9)


def test_detector_reads_back_every_configuration_and_states_restore_exactly() -> None:
    env = make("pallet-storage", pallets=3, locations=3, seed=4)
    try:
        for _ in range(12):
            config = env.random_config()
            obs = env.reset(config)
            assert env.detect() == config
            assert [k for k, _ in env.obs_keys] == list(obs)
            assert env.flat(obs).shape == (sum(w for _, w in env.obs_keys),)
        # The observation: poses of pallets and zones, each zone's free bay, the forks.
        assert obs["eef_quat"].shape == (4,) and obs["gripper_qpos"].shape == (2,)
        assert {"location1_bay_pos", "pallet3_half", "location2_half"} <= set(obs)
        # What perception reports for grounding: pallets move, zones are fixed.
        from nsil.grounding.scene import layout_of

        kinds = dict(zip(env.entities, layout_of(env).kinds, strict=True))
        assert kinds == {"pallet1": "movable", "pallet2": "movable", "pallet3": "movable",
                         "location1": "fixed", "location2": "fixed", "location3": "fixed"}
        saved = env.state()
        drive = np.array([0.5, 0.3, 0.2])
        after = [env.step(drive)["eef_pos"] for _ in range(5)]
        env.restore(saved)
        again = [env.step(drive)["eef_pos"] for _ in range(5)]
        np.testing.assert_allclose(after, again, atol=1e-9)
        with pytest.raises(ValueError, match="numbers"):
            env.restore(saved[:-3])
    finally:
        env.close()


def test_the_rear_steered_forklift_turns_about_its_front_axle() -> None:
    env = make("forklift", seed=0)
    try:
        env.reset(env.initial_config())
        for _ in range(10):  # the steering servo settles
            env.step(np.array([0.3, 0.6, 0.0]))
        poses = []
        for _ in range(30):
            env.step(np.array([0.3, 0.6, 0.0]))
            poses.append(env.vehicle())
        p = np.array(poses)
        steps = np.diff(p[:, :2], axis=0)
        mid = (p[1:, 2] + p[:-1, 2]) / 2
        # The front axle moves only along the heading (no sideways slip) ...
        sideways = -steps[:, 0] * np.sin(mid) + steps[:, 1] * np.cos(mid)
        assert np.max(np.abs(sideways)) < 1e-3
        # ... on an arc turning right (rear to the left) of curvature tan(delta) / wheelbase.
        length = np.sum(np.linalg.norm(steps, axis=1))
        turned = p[-1, 2] - p[0, 2]
        want = -np.tan(0.6 * MAX_STEER) / WHEELBASE
        assert length > 1.0 and abs(turned / length - want) < 0.02
    finally:
        env.close()


@pytest.mark.parametrize("label", ["MOVE", "LOAD", "UNLOAD"])
def test_scripted_skills_reach_their_configuration(label: str) -> None:
    env = make("pallet-storage", pallets=2, locations=3, seed=11)
    try:
        done = 0
        for trial in range(40):
            config = env.random_config()
            skills = [s for s in env.skills(config) if s.label == label]
            if not skills:
                continue
            demo = demonstrate(env, skills[0], seed=trial, start=config, snapshots=False)
            assert demo.success, (demo.skill, str(demo.start), str(demo.end), demo.steps)
            assert demo.steps <= 300 and demo.actions.shape[1] == 3
            done += 1
            if done == 2:
                break
        assert done == 2
    finally:
        env.close()


def test_a_pallet_put_where_there_is_no_bay_is_no_configuration() -> None:
    """Dropped in the aisle, a pallet is neither stored nor loaded: the detector says so
    (no atom for it), and the scene is no state of the domain."""
    env = make("pallet-storage", seed=2)
    try:
        start = Config.of([
            ("forklift-at", "location1"), ("free-location", "location2"),
            ("loaded", "pallet1"), ("at", "pallet2", "location2"),
        ])
        env.reset(start)
        for _ in range(40):
            env.step(np.array([-0.3, 0.0, 0.0]))
        for _ in range(40):
            env.step(np.array([0.0, 0.0, -1.0]))
        atoms = env.detect().atoms
        assert not any("pallet1" in a for a in atoms)
        with pytest.raises(ValueError, match="not a configuration"):
            env.skills(env.detect())
    finally:
        env.close()


def _explored(env: Any, seed: int, pallets: int, locations: int) -> nsil.Graph:
    """The graph explored in ``env``, checked to be the reference state graph."""
    ex = explore(env, DetectorMatcher(), seed=seed)
    assert not ex.failures
    graph = finish(ex.graph)
    assert nsil.isomorphic(graph, reference.anonymous_graph(reference.forklift(pallets, locations)))
    return graph


def test_loading_and_unloading_is_two_states() -> None:
    env = make("forklift", seed=0)
    try:
        graph = _explored(env, 0, 1, 1)
        assert (graph.num_nodes, graph.num_edges) == (2, 2)
        assert {e.label for e in graph.edges} == {"LOAD", "UNLOAD"}
        assert env.skills(env.initial_config()) == [Skill("LOAD", ("pallet1", "location1"))]
    finally:
        env.close()


@pytest.mark.slow
def test_explored_pallet_storage_is_the_reference_and_its_domain_generalises() -> None:
    env = make("pallet-storage", seed=0)
    try:
        graph = _explored(env, 1, 2, 2)
        assert (graph.num_nodes, graph.num_edges) == (16, 32)
        learned = nsil.learn_domain(graph, timeout=120)
        assert learned.stats.proven_optimal
        # The domain learned on 2 pallets x 2 zones is that of 3 x 2 and 2 x 3 too.
        for pallets, locations in ((3, 2), (2, 3)):
            big = reference.anonymous_graph(reference.forklift(pallets, locations))
            fit_instance(learned, big, timeout=120)
    finally:
        env.close()


@pytest.mark.slow
def test_forklift_skills_train_in_the_forks_frame_and_act(tmp_path: Path) -> None:
    """Learned LOAD and UNLOAD on tiny data: the steps see offsets in the forks' frame,
    a training of one label keeps the other's skills in the folder, and the executor runs
    the learned operators in the warehouse (tiny policies: whether they succeed is not
    the point)."""
    import torch

    from conftest import TINY_POLICY
    from nsil.datasets import Dataset
    from nsil.demos.recording import record
    from nsil.execution import Executor
    from nsil.policy import PolicyConfig, TerminationConfig
    from nsil.skills.library import SkillLibrary, train_skills

    torch.set_num_threads(1)
    env = make("forklift", seed=0)
    try:
        graph = _explored(env, 0, 1, 1)
        learned = nsil.learn_domain(graph, timeout=60)
        data = Dataset(tmp_path / "fork.zarr", env=env.name, mode="a")
        rng = np.random.default_rng(3)
        for label in ("LOAD", "UNLOAD"):
            record(env, label, 3, rng, data.append, prelude=0.0)
        tiny = PolicyConfig(**TINY_POLICY, iterations=10, warmup=2, batch=8,  # type: ignore[arg-type]
                            checkpoint_every=10)
        folder = tmp_path / "skills"
        for label in ("LOAD", "UNLOAD"):
            train_skills(list(Dataset(data.path)), learned, labels=[label], policy_config=tiny,
                         termination_config=TerminationConfig(iterations=10), folder=folder,
                         rotations=0)
        lib = SkillLibrary.load(folder)
        assert set(lib.skills) == {"LOAD", "UNLOAD"} and lib.actions == FORKLIFT
        steps = lib.skills["LOAD"].steps
        assert all(st.local and st.turns for st in steps)
        assert any(st.free == [2] for st in steps)  # the lift: the forks alone
        # The view of a step, in the forks' frame: turning the whole scene about the
        # vertical leaves it as it is.
        schema = next(a for a in learned.actions if a.label == "LOAD")
        binding = ("pallet1", "location1")
        view = steps[0].view(schema, binding, env.obs_keys)
        obs = env.reset(env.initial_config())
        turned = _turned(obs, 0.7)
        np.testing.assert_allclose(view(obs), view(turned), atol=1e-5)
        env.reset(env.initial_config())
        runner = Executor(env, learned, lib, graph, max_plans=1, probe=env.detect)
        goal = next(n for n in graph.nodes if n != runner.where())
        episode = runner.solve(goal)
        op = episode.operators[0]
        assert op.label == "LOAD" and len(op.steps) == len(steps)
    finally:
        env.close()


def _turned(obs: dict[str, Any], angle: float) -> dict[str, Any]:
    """``obs`` with every pose turned by ``angle`` about the world's vertical axis."""
    from nsil.rotations import about_z, compose, rotate

    q = about_z(angle)
    out = dict(obs)
    for k, v in obs.items():
        if k.endswith("_pos"):
            out[k] = rotate(q, v)
        elif k.endswith("_quat"):
            out[k] = compose(q, v)
    return out


def test_pallet_storage_names_its_stored_configurations() -> None:
    from nsil.envs.goals import entities, named_configs, parse_config

    objects = entities("pallet-storage", {"pallets": 3, "locations": 4})
    assert objects == [*(f"pallet{i}" for i in (1, 2, 3)), *(f"location{k}" for k in (1, 2, 3, 4))]
    named = named_configs("pallet-storage", {"pallets": 3, "locations": 4})
    assert list(named) == [f"stored:location{k}" for k in (1, 2, 3, 4)]
    env = make("pallet-storage", pallets=3, locations=4, seed=1)
    try:
        for config in named.values():
            env.reset(config)
            assert env.detect() == config
    finally:
        env.close()
    # Atoms without objects are written alone.
    assert parse_config("(free-forklift) (loaded pallet1)", objects).holds("free-forklift")
