"""Every robot arm a robosuite scene takes (``robot=``): reset, control, the detector, a
scripted move and snapshots without the arm, on small scenes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from nsil.datasets import Dataset
from nsil.demos import demonstrate
from nsil.envs import make
from nsil.envs.arms import ARMS, Arm, hand, transfer
from nsil.errors import OptionError


@pytest.mark.parametrize("robot", list(ARMS))
def test_each_arm_acts_is_read_the_same_way_and_moves_a_cube(robot: str) -> None:
    env = make("stack", cubes=2, robot=robot, seed=0)
    try:
        first = env.reset(env.initial_config())
        start = env.detect()
        # The arm's own gripper (the IIWA's is not robosuite's default for it).
        assert type(env.scene.robots[0].gripper["right"]).__name__ == ARMS[robot].gripper
        # The same observation layout on every arm: two finger numbers, the hand pointing
        # down on the Panda's side of the quaternion, open at the start.
        assert [(k, len(first[k])) for k, _ in env.obs_keys] == env.obs_keys
        assert first["eef_quat"][0] > 0.9
        assert first["gripper_qpos"][0] > 0.03 and first["gripper_qpos"][1] < -0.03
        # An action keeps its meaning: a downward command lowers the hand, a close closes.
        down = env.actions.still(grip=1.0)
        down[env.actions.translation[2]] = -0.5
        for _ in range(10):
            obs = env.step(down)
        assert obs["eef_pos"][2] < first["eef_pos"][2] - 0.05
        assert obs["gripper_qpos"][0] < first["gripper_qpos"][0] - 0.02
        # Snapshots leave the arm out: the picture does not change when only the arm moves.
        env.reset(start)
        assert env.detect() == start
        picture = env.snapshot()
        for _ in range(5):
            env.step(down)
        assert env.snapshot() == picture
        # A scripted move (no noise) reaches its configuration.
        env.reset(start)
        skill = env.skills(start)[0]
        demo = demonstrate(env, skill, seed=1)
        assert demo.success, (robot, skill, demo.end)
        assert demo.end == env.expected(start, skill)
    finally:
        env.close()


def test_bad_robot_names_list_the_arms() -> None:
    with pytest.raises(OptionError, match="robot: must be one of Panda, UR5e, Kinova3, IIWA"):
        make("hanoi", robot="UR5")
    # The warehouse has a forklift, no arm.
    with pytest.raises(OptionError, match="robot"):
        make("forklift", robot="Panda")


def test_the_panda_reads_as_recorded_and_other_arms_between_their_pads() -> None:
    pos, quat, joints = np.array([0.1, 0.0, 1.0]), np.array([-1.0, 0.0, 0.0, 0.0]), np.ones(6)
    pads = (np.array([0.1, 0.03, 0.97]), np.array([0.1, -0.05, 0.97]))
    p, q, f = hand(ARMS["Panda"], pos, quat, joints[:2], pads)
    assert np.array_equal(p, pos) and np.array_equal(q, quat) and np.array_equal(f, joints[:2])
    p, q, f = hand(Arm("X", "G", 0.05), pos, quat, joints, pads)
    assert np.allclose(p, [0.1, -0.01, 0.97]) and np.array_equal(q, -quat)
    assert np.allclose(f, [0.04, -0.04])


def test_cli_records_demonstrations_on_another_arm(tmp_path: Path) -> None:
    from nsil.cli import main

    data = tmp_path / "stack.zarr"
    args = ["demos", "stack", "--set", "robot=Kinova3", "--set", "cubes=2", "-n", "1"]
    assert main([*args, "-o", str(data)]) == 0
    assert Dataset(data).env_config["robot"] == "Kinova3"
    # One dataset, one setup: the Panda's demonstrations do not join the Kinova3's.
    assert main(["demos", "stack", "--set", "cubes=2", "-n", "1", "-o", str(data)]) == 2
    assert len(Dataset(data)) == 1


def test_skills_record_the_arms_they_were_trained_on(tmp_path: Path) -> None:
    from nsil.evaluate import Evaluation, Seeds
    from nsil.skills.library import SkillLibrary, trained_on

    eps = [{"env": "stack", "env_config": {"robot": "UR5e"}}, {"env": "stack", "env_config": {}}]
    assert trained_on(eps) == {"env": "stack", "robots": ["Panda", "UR5e"]}
    assert trained_on(eps[:1], {"env": "stack", "robots": ["Kinova3"]}) == {
        "env": "stack", "robots": ["Kinova3", "UR5e"]}
    assert trained_on([{"env": "forklift", "env_config": {}}]) == {"env": "forklift"}
    assert trained_on([{"env": "stack"}, {"env": "hanoi"}]) is None
    on_panda = {"env": "stack", "robots": ["Panda"]}
    SkillLibrary({}, trained_on=on_panda).save(tmp_path / "skills")
    assert SkillLibrary.load(tmp_path / "skills").trained_on == on_panda
    assert transfer(on_panda, "UR5e") == "skills trained on Panda, acting on UR5e"
    assert transfer(on_panda, "Panda") == transfer(None, "UR5e") == transfer(on_panda, None) == ""
    # An evaluation keeps it and its table says when the skills act on another arm.
    ev = Evaluation("stack", {"robot": "UR5e"}, Seeds.derive(5), {}, trained_on=on_panda)
    ev.save(tmp_path / "eval")
    back = Evaluation.load(tmp_path / "eval")
    assert back.trained_on == on_panda
    assert "skills trained on Panda, acting on UR5e" in back.table().splitlines()[0]
    assert "trained on" not in Evaluation("stack", {"robot": "Panda"}, Seeds.derive(5), {},
                                          trained_on=on_panda).table()
