"""The simulated environments, scripted demonstrators, datasets and the explorer, run in
robosuite (MuJoCo) at small sizes."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

import nsil
from nsil import reference
from nsil.datasets import Dataset, DatasetError
from nsil.demos import Noise, demonstrate
from nsil.envs import make
from nsil.envs.base import Config, Skill
from nsil.explore import (
    DetectorMatcher,
    ImageMatcher,
    InteractiveMatcher,
    Snapshot,
    explore,
    finish,
    graph_from_dataset,
)


@pytest.fixture(scope="module")
def hanoi23():  # type: ignore[no-untyped-def]
    env = make("hanoi", disks=2, pegs=3, seed=0)
    yield env
    env.close()


@pytest.fixture(scope="module")
def stack3():  # type: ignore[no-untyped-def]
    env = make("stack", seed=0)
    yield env
    env.close()


def test_observation_layout_is_stable_and_documented(stack3) -> None:  # type: ignore[no-untyped-def]
    obs = stack3.reset()
    keys = [k for k, _ in stack3.obs_keys]
    assert keys[:2] == ["cube1_pos", "cube1_quat"] and keys[-3:] == [
        "eef_pos",
        "eef_quat",
        "gripper_qpos",
    ]
    assert set(obs) == set(keys)
    assert all(obs[k].shape == (w,) for k, w in stack3.obs_keys)
    assert stack3.flat(obs).shape == (sum(w for _, w in stack3.obs_keys),)
    assert stack3.entities == ("cube1", "cube2", "cube3", "table")


def test_detector_reads_back_every_configuration_it_was_reset_into() -> None:
    env = make("hanoi", disks=7, pegs=5, peg_jitter=0.1, seed=3)
    try:
        for _ in range(4):
            config = env.random_config()
            env.reset(config)
            assert env.detect() == config
        assert len(env.entities) == 12
    finally:
        env.close()


def test_bad_environment_options_are_refused() -> None:
    with pytest.raises(ValueError, match="disks: must be an integer from 1 to 7, not 8"):
        make("hanoi", disks=8)
    with pytest.raises(ValueError, match="peg_jitter"):
        make("hanoi", peg_jitter=0.2)
    with pytest.raises(ValueError, match="unknown environment"):
        make("kitchenette")


def test_scripted_moves_reach_their_configuration(hanoi23, stack3) -> None:  # type: ignore[no-untyped-def]
    for env, seed in ((hanoi23, 1), (stack3, 2)):
        env.reset(env.initial_config())
        start = env.detect()
        skill = env.skills(start)[0]
        demo = demonstrate(env, skill, seed=seed)
        assert demo.success, (skill, demo.end)
        assert demo.end == env.expected(start, skill) != start
        assert demo.steps <= 300 and demo.actions.shape == (demo.steps, 7)
        assert demo.obs["eef_pos"].shape == (demo.steps + 1, 3)
        assert demo.start_png.startswith(b"\x89PNG") and demo.end_png != demo.start_png
        assert {"reach-pick", "pick", "reach-drop", "drop"} <= set(demo.phases)


def test_lining_up_error_is_corrected_on_the_way_down(stack3) -> None:  # type: ignore[no-untyped-def]
    from nsil.demos.pick_place import PickPlace

    stack3.rng = np.random.default_rng(0)
    aims = np.array([PickPlace(stack3, "cube1", "cube2", miss=0.02)._aim() for _ in range(500)])
    radius = np.linalg.norm(aims[:, :2], axis=1)
    assert np.all(aims[:, 2] == 0.0) and radius.max() <= 0.02 and radius.mean() > 0.01
    assert not PickPlace(stack3, "cube1", "cube2")._aim().any()
    with pytest.raises(ValueError, match="miss >= 0"):
        Noise(miss=-0.01)
    stack3.reset(stack3.initial_config())
    start = stack3.detect()
    skill = stack3.skills(start)[0]
    demo = demonstrate(stack3, skill, seed=3, noise=Noise(miss=0.02), snapshots=False)
    assert demo.success and demo.noise.to_dict()["miss"] == 0.02


def test_every_lift_ends_at_the_carry_height(stack3) -> None:  # type: ignore[no-untyped-def]
    from nsil.demos.pick_place import CLOSE, PickPlace, reach

    ends = []
    carry = stack3.carry_height()
    for start_z, config in (
        (None, stack3.initial_config()),  # from home, off the table
        (carry + 0.07, stack3.initial_config()),  # from 7 cm higher
        (None, Config.of([("on", "cube1", "cube2"), ("on", "cube2", "table"),
                          ("on", "cube3", "table")])),  # off another cube
    ):
        stack3.reset(config)
        if start_z is not None:
            here = stack3.observation()["eef_pos"].copy()
            goal = np.array([here[0], here[1], start_z])
            for cmd, _ in reach(stack3, lambda g=goal: g, CLOSE, 0.01, 60, "up"):
                stack3.step(cmd)
        for cmd, _ in PickPlace(stack3, "cube1", "cube3").pick(stack3.observation()):
            stack3.step(cmd)
        ends.append(float(stack3.observation()["eef_pos"][2]))
    # Over a pile of the two other cubes, and within the lift's tolerance wherever the
    # hand and the box started.
    assert carry - 0.04 > stack3.top("table")[2] + 0.08 + 0.06
    assert all(abs(z - carry) < 0.025 for z in ends), ends


def test_carry_and_start_height_are_the_same_for_every_scene_size(hanoi23) -> None:  # type: ignore[no-untyped-def]
    # Skills learned on small scenes carry as high as the largest scene needs: one height
    # for 2 disks and for 7, and every episode starts with the hand there (the arm's
    # reset pose, 1.01 m, is below a 4-disk tower's top). Each disk carried clears a
    # tower of the six others; and the arm follows its commands there over the far pegs
    # (measured: within 7 mm up to 1.3 m at x = 0.1, y = 0.3; not at 1.5 m).
    big = make("hanoi", disks=7, pegs=5, seed=0)
    try:
        big.reset(big.initial_config())
        halves = [float(big.half(d)[2]) for d in big.movable]
        carry = big.carry_height()
        assert carry == pytest.approx(hanoi23.carry_height())
        for h in halves:  # each disk carried over a tower of all the others
            assert carry - h > big.top("peg1")[2] + 2 * (sum(halves) - h) + 0.05
        assert carry < 1.3
        for env in (hanoi23, big):
            z = env.reset(env.initial_config())["eef_pos"][2]
            assert z >= env.carry_height() - 0.012 > big.top("disk1")[2] + 0.04
    finally:
        big.close()


def test_demonstrations_are_spread_over_the_objects(hanoi23) -> None:  # type: ignore[no-untyped-def]
    from collections import Counter

    from nsil.demos import least_shown, next_task

    # Drawn uniformly from the legal moves, the smallest disk (always free, more places
    # to go) would take most demonstrations; spread, every disk gets its share.
    shown: Counter[str] = Counter()
    rng = np.random.default_rng(0)
    for _ in range(4):
        config, skill = next_task(hanoi23, "MOVE", shown, rng)
        assert skill in hanoi23.skills(config)
        shown[skill.entities[0]] += 1
    assert shown == Counter({"disk1": 2, "disk2": 2})
    with pytest.raises(ValueError, match="no skill"):
        least_shown([], shown, rng)
    with pytest.raises(ValueError, match="offers a TURNON skill"):
        next_task(hanoi23, "TURNON", shown, rng, tries=5)


def test_recording_spreads_demonstrations_and_starts_a_share_mid_task(hanoi23) -> None:  # type: ignore[no-untyped-def]
    from collections import Counter

    from nsil.demos import NO_NOISE
    from nsil.demos.recording import record

    home = hanoi23.reset(hanoi23.initial_config())["eef_pos"]
    starts: dict[float, list[float]] = {}
    for prelude in (0.0, 1.0):
        kept: list[Any] = []
        shown: Counter[str] = Counter({"disk1": 1})
        done = record(
            hanoi23, "MOVE", 2, np.random.default_rng(3), kept.append, shown=shown,
            noise=NO_NOISE, prelude=prelude,
        )
        assert done.kept == len(kept) == 2 and all(d.success for d in kept)
        # The disk shown least goes first: disk2 (disk1 had a demonstration already).
        assert kept[0].skill.entities[0] == "disk2" and shown["disk2"] >= 1
        assert sum(shown.values()) == 3
        starts[prelude] = [float(np.linalg.norm(d.obs["eef_pos"][0] - home)) for d in kept]
    # From home without a prelude; after one, from above the disk just put down.
    assert max(starts[0.0]) < 0.01 < min(starts[1.0])
    with pytest.raises(ValueError, match="share between 0 and 1"):
        record(hanoi23, "MOVE", 1, np.random.default_rng(0), kept.append, prelude=1.5)


def test_noise_follows_the_paper_and_spares_zero_commands() -> None:
    rng = np.random.default_rng(0)
    cmd = np.array([0.4, -0.2, 0.0, 0.0, 0.0, 0.1, -1.0])
    out = np.array([Noise().apply(cmd, rng) for _ in range(4000)])
    assert np.all(out[:, 2:5] == 0.0)
    assert abs(out[:, 0].mean() - 0.6) < 0.01 and abs(out[:, 0].std() - 0.12) < 0.01
    # The gripper command stays open (noise pushes it past -1, where it is clipped).
    assert np.all(out[:, 6] < -0.5) and np.mean(out[:, 6] == -1.0) > 0.9


def test_dataset_round_trip_append_and_interrupted_write(  # type: ignore[no-untyped-def]
    stack3, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    stack3.reset(stack3.initial_config())
    demo = demonstrate(stack3, Skill("MOVE", ("cube1", "table", "cube2")), seed=5)
    path = tmp_path / "demos.zarr"
    data = Dataset(path, env="stack", mode="a")
    assert data.append(demo) == "ep_000000"
    # Appending later, from another handle, continues the numbering.
    assert Dataset(path, env="stack", mode="a").append(demo) == "ep_000001"
    read = Dataset(path)
    assert len(read) == 2
    ep = read.episode(1)
    assert ep["label"] == "MOVE" and ep["entities"] == ["cube1", "table", "cube2"]
    for k, v in demo.obs.items():
        assert np.array_equal(ep["obs"][k], v)
    assert np.array_equal(ep["actions"], demo.actions)
    assert ep["start_png"] == demo.start_png and ep["end_png"] == demo.end_png
    assert Config.of(ep["end"]) == demo.end and ep["success"] is True
    # A write that fails halfway (after the observations, at the actions) leaves no
    # episode behind and the others intact.
    import zarr

    real = zarr.Group.create_array

    def create_array(self: zarr.Group, name: str, **kw: object) -> object:
        if name == "actions":
            raise KeyboardInterrupt
        return real(self, name, **kw)  # type: ignore[arg-type]

    monkeypatch.setattr(zarr.Group, "create_array", create_array)
    with pytest.raises(KeyboardInterrupt):
        data.append(demo)
    monkeypatch.undo()
    assert Dataset(path).names() == ["ep_000000", "ep_000001"]
    assert not any((path / ".partial").iterdir())
    with pytest.raises(DatasetError, match="stack"):
        Dataset(path, env="hanoi", mode="a")
    with pytest.raises(DatasetError, match="no dataset"):
        Dataset(tmp_path / "nothing.zarr")


@pytest.mark.slow
def test_explored_hanoi_is_the_reference_state_graph_and_images_agree(
    hanoi23,
    tmp_path: Path,  # type: ignore[no-untyped-def]
) -> None:
    data = Dataset(tmp_path / "hanoi.zarr", env="hanoi", mode="a")
    ex = explore(hanoi23, DetectorMatcher(), seed=0, dataset=data)
    assert not ex.failures
    graph = finish(ex.graph)
    ref = reference.anonymous_graph(reference.hanoi(2, 3))
    assert (graph.num_nodes, graph.num_edges) == (9, 24)
    assert nsil.isomorphic(graph, ref)
    # The edges carry the manipulated entities, and the learner finds a domain from them.
    learned = nsil.learn_domain(graph, timeout=120)
    assert learned.stats.proven_optimal
    # The same graph from the recorded demonstrations, matched by their images alone.
    by_image = graph_from_dataset(Dataset(tmp_path / "hanoi.zarr"), ImageMatcher())
    assert nsil.isomorphic(finish(by_image.graph), graph)
    # Calibrated on a few pairs a person (here the detector) labelled, it agrees as well.
    snaps = [
        Snapshot(ep[f"{w}_png"], Config.of(ep[w]))
        for ep in Dataset(tmp_path / "hanoi.zarr")
        for w in ("start", "end")
    ]
    pairs = [(a, b, a.config == b.config) for a, b in zip(snaps[::2], snaps[1::2], strict=True)]
    pairs += [(snaps[0], s, snaps[0].config == s.config) for s in snaps[1:25]]
    calibrated = ImageMatcher.calibrated(pairs)
    rebuilt = graph_from_dataset(Dataset(tmp_path / "hanoi.zarr"), calibrated)
    assert nsil.isomorphic(finish(rebuilt.graph), graph)


@pytest.mark.slow
def test_explored_stack_is_the_reference_state_graph(stack3) -> None:  # type: ignore[no-untyped-def]
    ex = explore(stack3, DetectorMatcher(), seed=1)
    assert not ex.failures
    ref = reference.anonymous_graph(reference.stack(3))
    assert nsil.isomorphic(finish(ex.graph), ref)


def test_interactive_matcher_asks_with_both_pictures(hanoi23, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    hanoi23.reset(hanoi23.initial_config())
    a = Snapshot(hanoi23.snapshot(), hanoi23.detect())
    questions: list[str] = []
    answers = iter(["maybe", "y"])

    def ask(q: str) -> str:
        questions.append(q)
        return next(answers)

    m = InteractiveMatcher(tmp_path / "pairs", ask=ask)
    assert m.same(a, a)
    assert len(questions) == 2 and (tmp_path / "pairs" / "pair-0001.png").exists()


def test_a_scene_asked_for_twice_is_rendered_once(hanoi23, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    import nsil.envs.render as render

    calls: list[int] = []
    real = render.render_rgb
    monkeypatch.setattr(render, "render_rgb", lambda *a, **k: calls.append(1) or real(*a, **k))
    hanoi23.reset(hanoi23.initial_config())
    first = hanoi23.snapshot()
    assert hanoi23.snapshot() == first and len(calls) == 1
    assert len(hanoi23.snapshot(size=64)) != len(first) and len(calls) == 2
    # Anything that moves (a control step) or another layout is a new picture.
    hanoi23.step(np.zeros(hanoi23.actions.dim))
    hanoi23.snapshot()
    hanoi23.reset(hanoi23.initial_config())
    hanoi23.snapshot()
    assert len(calls) == 4


@pytest.mark.slow
def test_explored_nut_assembly_is_its_reference_state_graph() -> None:
    env = make("nut-assembly", seed=0)
    try:
        env.reset(env.initial_config())
        assert env.detect() == env.initial_config()
        ex = explore(env, DetectorMatcher(), seed=2)
        assert not ex.failures
        ref = reference.anonymous_graph(reference.nut_stacks(2, 2))
        assert nsil.isomorphic(finish(ex.graph), ref)
    finally:
        env.close()


def test_kitchen_skills_cook_the_bread_only_by_waiting() -> None:
    env = make("kitchen", seed=0)
    try:
        env.reset(env.initial_config())
        steps = [
            Skill("MOVE", ("bread", "table", "pot")),
            Skill("MOVE", ("pot", "table", "stove")),
            Skill("TURNON", ("stove",)),
            Skill("WAIT", ("bread",)),
            Skill("TURNOFF", ("stove",)),
        ]
        for i, skill in enumerate(steps):
            before = env.detect()
            assert skill in env.skills(before)
            demo = demonstrate(env, skill, seed=i, snapshots=False)
            assert demo.success, (skill, demo.end)
            assert env.detect().holds("cooked", "bread") == (i >= 3)
        # Cooking shows in the observation (the bread's colour, the burner's light).
        obs = env.observation()
        assert obs["bread_doneness"][0] == 1.0 and obs["stove_on"][0] == 0.0
        assert ("bread_doneness", 1) in env.obs_keys
        # The saved state carries the stove and the timer.
        state = env.state()
        env.reset(env.initial_config())
        assert not env.detect().holds("cooked", "bread")
        env.restore(state)
        assert env.detect().holds("cooked", "bread")
    finally:
        env.close()


def test_the_stove_switch_clicks_once_per_press() -> None:
    from nsil.envs.kitchen import PRESSED, RELEASED

    env = make("kitchen", seed=0)
    try:
        env.reset(env.initial_config())
        joint = env.scene.objects["button"].joints[0]

        def at(travel: float) -> bool:
            env.scene.sim.data.set_joint_qpos(joint, travel)
            env.after_step()
            return bool(env.stove_on)

        # Pressed past the switch point: on; a hand trembling there flips nothing more.
        assert [at(PRESSED - 0.001), at(PRESSED + 0.001), at(PRESSED - 0.002)] == [True] * 3
        # Let go (above the release point), then pressed again: off.
        assert [at(RELEASED + 0.001), at(PRESSED - 0.001)] == [True, False]
    finally:
        env.close()


def test_cli_records_demonstrations_and_builds_their_graph(tmp_path: Path) -> None:
    from nsil.cli import main

    data = tmp_path / "stack.zarr"
    assert main(["demos", "stack", "--skill", "MOVE", "-n", "2", "-o", str(data)]) == 0
    assert len(Dataset(data)) == 2 and Dataset(data).summary()["MOVE"]["successes"] == 2
    out = tmp_path / "graph.json"
    assert main(["explore", "--from-dataset", str(data), "-o", str(out)]) == 0
    g = nsil.Graph.load(out)
    assert g.num_edges == 2 and all(e.label == "MOVE" for e in g.edges)
    # Each state's picture is saved next to the graph, and the node says where.
    for n in g.nodes:
        picture = tmp_path / g.node_attrs(n)["snapshot"]
        assert picture.read_bytes().startswith(b"\x89PNG")
        assert "init" in g.node_attrs(n)
    assert main(["demos", "stack", "--skill", "TURNON", "-n", "1", "-o", str(data)]) == 2


@pytest.mark.slow
def test_training_after_rendering_does_not_crash() -> None:
    # Mesa's llvmpipe and triton (imported by torch's optimisers) each bring an LLVM;
    # triton imported after the first render used to kill the process. In a subprocess, so
    # a crash is a failure here rather than the end of the test run.
    import subprocess
    import sys

    code = (
        "from nsil.envs import make\n"
        "env = make('stack', seed=0); env.reset(); env.snapshot()\n"
        "import torch\n"
        "torch.optim.AdamW(torch.nn.Linear(2, 2).parameters())\n"
        "print('ok')\n"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0 and run.stdout.strip().endswith("ok"), run.stderr[-2000:]


def test_robosuite_start_up_notices_are_not_printed() -> None:
    """Making a scene prints nothing of robosuite's import-time warnings (private macro
    file, optional robot models and controllers), which every command used to show."""
    import subprocess
    import sys

    code = "from nsil.envs import make\nmake('stack', seed=0).close()\nprint('ok')\n"
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0 and run.stdout.strip() == "ok", run.stderr[-2000:]
    assert "robosuite" not in run.stderr and "macro" not in run.stderr, run.stderr
