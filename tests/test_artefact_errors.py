"""Saved artefacts from elsewhere or damaged: checkpoints are loaded without running code,
and a broken skills folder or ``learned.json`` is one typed error naming the file. Training
checks its inputs before it trains anything."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch

import nsil
from nsil.actions import PANDA
from nsil.asp.model import Instance, LearnedDomain, LearnStats, Predicate, Schema
from nsil.errors import (
    CheckpointError,
    DatasetError,
    InputTypeError,
    LearnedDomainError,
    OptionError,
)
from nsil.policy import DiffusionPolicy, Termination
from nsil.skills.library import SkillLibrary, train_skills

SHIPPED = Path(nsil.__file__).parent / "data" / "hanoi-3x3-robot" / "skills"


@pytest.fixture(autouse=True)
def one_thread() -> None:
    torch.set_num_threads(1)


class _Creates:
    """Unpickling this creates a file: what a hostile checkpoint could do."""

    def __init__(self, target: Path) -> None:
        self.target = str(target)

    def __reduce__(self) -> tuple[Any, ...]:
        return (open, (self.target, "w"))


def test_a_checkpoint_that_would_run_code_is_refused(tmp_path: Path) -> None:
    target = tmp_path / "pwned"
    (tmp_path / "p").mkdir()
    state = {"config": {}, "obs_dim": 4, "action_dim": 2, "ema": _Creates(target), "step": 0,
             "obs_norm": {}, "act_norm": {}}  # fmt: skip
    torch.save(state, tmp_path / "p" / "policy.pt")
    torch.save({**state, "dims": [0], "center": [0.0], "scale": [1.0], "net": _Creates(target),
                "limit": 1, "accuracy": 1.0}, tmp_path / "p" / "termination.pt")  # fmt: skip
    with pytest.raises(CheckpointError, match=r"policy\.pt: .*other than tensors") as e:
        DiffusionPolicy.load(tmp_path / "p")
    assert "\n" not in str(e.value)
    with pytest.raises(CheckpointError, match=r"termination\.pt: .*other than tensors"):
        Termination.load(tmp_path / "p")
    assert not target.exists()
    # The file is really hostile: an unrestricted load creates the file.
    torch.load(tmp_path / "p" / "policy.pt", weights_only=False)
    assert target.exists()


def test_shipped_checkpoints_load_as_plain_data() -> None:
    for path in sorted(SHIPPED.glob("*/*/*.pt")):
        state = torch.load(path, map_location="cpu", weights_only=True)
        assert isinstance(state, dict) and "config" in state
    lib = SkillLibrary.load(SHIPPED, device="cpu")
    assert [st.index for st in lib.skills["MOVE"].steps] == list(range(8))


@pytest.fixture
def skills(tmp_path: Path) -> Path:
    """A copy of the shipped skill library, to damage."""
    return Path(shutil.copytree(SHIPPED, tmp_path / "skills"))


def _edit(folder: Path, change: Any) -> None:
    meta = json.loads((folder / "skills.json").read_text())
    change(meta)
    (folder / "skills.json").write_text(json.dumps(meta))


def _step(meta: dict[str, Any], i: int = 0) -> dict[str, Any]:
    step: dict[str, Any] = meta["skills"]["MOVE"]["steps"][i]
    return step


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda m: m.pop("skills"), r"skills\.json: the file lacks 'skills'"),
        (lambda m: m.update(skills=[]), "skills must be a JSON object, not a list"),
        (lambda m: m["skills"]["MOVE"].update(steps={}), r"steps must be a list"),
        (lambda m: _step(m).pop("free"), r"steps\[0\] lacks 'free'"),
        (lambda m: _step(m).update(free=["x"]), r"free\[0\] must be an integer"),
        (lambda m: _step(m).update(free=[9]), "beyond the 7 there are"),
        (lambda m: _step(m).update(index=-1), r"index must be an integer of at least 0"),
        (lambda m: _step(m).update(held={"x": 1.0}), "held has the key 'x'"),
        (lambda m: _step(m).update(held={"3": "a"}), "must be a finite number"),
        (lambda m: _step(m).update(policy="yes"), "policy must be true or false"),
        (lambda m: _step(m).update(policy=False), "has a policy exactly when"),
        (lambda m: _step(m).update(axes=[2, 0]), "axes must be increasing"),
        (lambda m: _step(m, 3).update(faces="yes"), r"steps\[3\]\.faces must be true or false"),
        (lambda m: _step(m).update(faces=True), "faces needs an anchor"),
        (lambda m: _step(m).update(attitude={"target": [1, 0, 0], "gain": 1}), "quaternion"),
        (lambda m: _step(m, 1).update(index=0), "two steps with one index"),
        (lambda m: m["skills"].update({"../up": m["skills"]["MOVE"]}), "not a folder name"),
        (lambda m: m.update(action_dim=0), "action_dim must be an integer of at least 1"),
        (
            lambda m: (m.pop("actions", None), m.update(action_dim=5)),
            "action_dim is 5 but the file names no action layout",
        ),
        (lambda m: m.update(actions={"names": "dx"}), "actions: an action layout is an object"),
        (
            lambda m: m.update(actions={**PANDA.to_json(), "gripper": 9}),
            "names each of its 7 dimensions once",
        ),
        (
            lambda m: m.update(actions={"names": ["drive", "steer", "fork"]}),
            "action_dim is 7 but the action layout has 3",
        ),
        (lambda m: _step(m).update(free=[0, 1, 2]), r"step1/policy\.pt: outputs 2 action"),
    ],
)
def test_a_damaged_skills_json_is_a_checkpoint_error(
    skills: Path, change: Any, message: str
) -> None:
    _edit(skills, change)
    with pytest.raises(CheckpointError, match=message) as e:
        SkillLibrary.load(skills, device="cpu")
    assert "\n" not in str(e.value)


def test_a_step_measuring_between_faces_loads_as_such(skills: Path) -> None:
    # The shipped library (issue 17's training 1) measures its carrying steps between faces.
    steps = SkillLibrary.load(skills, device="cpu").skills["MOVE"].steps
    assert [st.faces for st in steps] == [st.anchor is not None for st in steps]
    assert sum(st.faces for st in steps) == 3  # the lift, the move across, the descent
    # A library from before faces were saved reads as between centres throughout.
    _edit(skills, lambda m: [st.pop("faces") for st in m["skills"]["MOVE"]["steps"]])
    assert not any(st.faces for st in SkillLibrary.load(skills, device="cpu").skills["MOVE"].steps)


def test_a_library_keeps_its_action_layout(skills: Path, tmp_path: Path) -> None:
    from nsil.actions import ActionLayout

    # A skills.json from before layouts were saved has 7 numbers: the Panda's.
    _edit(skills, lambda m: m.pop("actions", None))
    library = SkillLibrary.load(skills, device="cpu")
    assert library.actions == PANDA
    other = ActionLayout(names=tuple("abcdefgh"), translation=(7, 6, 5), rotation=(4, 3, 2))
    library.actions = other
    library.save(tmp_path / "again", for_acting=True)
    again = SkillLibrary.load(tmp_path / "again", device="cpu")
    assert again.actions == other and again.action_dim == 8


def test_missing_or_broken_files_of_a_skills_folder_are_named(skills: Path) -> None:
    (skills / "skills.json").write_bytes(b'{"skills": \xff}')
    with pytest.raises(CheckpointError, match=r"skills\.json: is not UTF-8 text \(byte 0xff"):
        SkillLibrary.load(skills, device="cpu")
    (skills / "skills.json").write_text('{"skills": {}, }')
    with pytest.raises(CheckpointError, match=r"skills\.json:1:16: is not valid JSON"):
        SkillLibrary.load(skills, device="cpu")
    shutil.copy(SHIPPED / "skills.json", skills / "skills.json")
    (skills / "MOVE" / "step4" / "policy.pt").unlink()
    with pytest.raises(CheckpointError, match=r"step4/policy\.pt: no such checkpoint"):
        SkillLibrary.load(skills, device="cpu")
    shutil.copy(SHIPPED / "MOVE" / "step4" / "policy.pt", skills / "MOVE" / "step4")
    (skills / "MOVE" / "step3" / "termination.pt").unlink()
    with pytest.raises(CheckpointError, match=r"step3/termination\.pt: no such checkpoint"):
        SkillLibrary.load(skills, device="cpu")
    shutil.copy(SHIPPED / "MOVE" / "step3" / "termination.pt", skills / "MOVE" / "step3")
    data = (skills / "MOVE" / "step2" / "policy.pt").read_bytes()
    (skills / "MOVE" / "step2" / "policy.pt").write_bytes(data[: len(data) // 2])
    with pytest.raises(CheckpointError, match=r"step2/policy\.pt: not a readable checkpoint"):
        SkillLibrary.load(skills, device="cpu")


def test_checkpoints_with_wrong_contents_are_named(skills: Path) -> None:
    step = skills / "MOVE" / "step1"
    state = torch.load(step / "termination.pt", weights_only=True)
    torch.save({**state, "dims": [0, 99]}, step / "termination.pt")
    with pytest.raises(CheckpointError, match=r"termination\.pt: its dims must be"):
        Termination.load(step)
    torch.save({**state, "center": [0.0]}, step / "termination.pt")
    with pytest.raises(CheckpointError, match="center and scale must be lists"):
        Termination.load(step)
    torch.save({**state, "config": {**state["config"], "patience": 0}}, step / "termination.pt")
    with pytest.raises(CheckpointError, match="its settings are invalid: termination option pat"):
        Termination.load(step)
    policy = torch.load(step / "policy.pt", weights_only=True)
    torch.save({**policy, "obs_dim": 3}, step / "policy.pt")
    with pytest.raises(CheckpointError, match=r"policy\.pt: its contents do not fit"):
        DiffusionPolicy.load(step, device="cpu")
    torch.save({**policy, "action_dim": "2"}, step / "policy.pt")
    with pytest.raises(CheckpointError, match="action_dim must be a positive integer"):
        DiffusionPolicy.load(step, device="cpu")
    torch.save({**policy, "config": {**policy["config"], "width": 3}}, step / "policy.pt")
    with pytest.raises(CheckpointError, match="its settings are invalid: policy option width"):
        DiffusionPolicy.load(step, device="cpu")


# --- learned.json ------------------------------------------------------------------------
def _domain() -> LearnedDomain:
    move = Schema(
        "MOVE", "move", 3,
        pre=(("p1", (1, 2)), ("p2", ("peg1",))), pre_not=(("p1", (3, 1)),),
        add=(("p1", (1, 3)),), delete=(("p1", (1, 2)),), distinct=((2, 3),),
    )  # fmt: skip
    inst = Instance(
        ["disk1", "peg1", "peg2"], ["(p2 peg1)"],
        {"s0": ["(p1 disk1 peg1)"], "s1": ["(p1 disk1 peg2)"]},
        [("disk1", "peg1", "peg2")], "s0",
    )  # fmt: skip
    preds = [Predicate("p1", 2, False), Predicate("p2", 1, True)]
    return LearnedDomain("hanoi", preds, [move], [inst], LearnStats(signatures_tried=3))


def _write_learned(folder: Path, data: Any) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "learned.json").write_text(json.dumps(data, indent=1))
    return folder


def test_learned_json_round_trips(tmp_path: Path) -> None:
    d = _domain()
    back = LearnedDomain.load(_write_learned(tmp_path / "l", d.to_json()))
    assert back.to_json() == d.to_json() and back.domain_pddl == d.domain_pddl
    # The file itself may be given.
    assert LearnedDomain.load(tmp_path / "l" / "learned.json").name == "hanoi"


def _act(d: dict[str, Any]) -> dict[str, Any]:
    act: dict[str, Any] = d["actions"][0]
    return act


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda d: d.pop("actions"), "the file lacks 'actions'"),
        (lambda d: d.update(name=3), "name must be a non-empty string, not the number 3"),
        (lambda d: d.update(predicates={}), "predicates must be a list"),
        (lambda d: d["predicates"][0].update(arity="2"), r"predicates\[0\].arity must be an int"),
        (lambda d: d["predicates"].append(d["predicates"][0]), "one predicate twice"),
        (lambda d: _act(d).update(arity=None), r"actions\[0\].arity must be an integer"),
        (lambda d: _act(d)["pre"].append(["p9", [1]]), "undeclared predicate 'p9'"),
        (lambda d: _act(d)["pre"].append(["p1", [1]]), "p1 takes 2 arguments, not 1"),
        (lambda d: _act(d)["pre"].append("p1"), r"pre\[2\] must be a list"),
        (lambda d: _act(d)["add"].append(["p2", ["peg1"]]), "a parameter number"),
        (lambda d: _act(d)["delete"].append(["p2", [4]]), "a parameter number"),
        (lambda d: _act(d).update(distinct=[[1]]), "two parameter numbers"),
        (lambda d: d["instances"][0].update(root="s9"), "root 's9' is not a node"),
        (lambda d: d["instances"][0].update(objects="abc"), "objects must be a list"),
        (lambda d: d["instances"][0]["valuations"].update(s2=[1]), r"valuations\['s2'\]\[0\]"),
        (lambda d: d["instances"][0].update(groundings=[[1, 2]]), r"groundings\[0\]\[0\]"),
        (lambda d: d.update(stats=[]), "stats must be a JSON object"),
        (lambda d: d["stats"].update(seconds="long"), "stats.seconds must be a finite number"),
        (lambda d: d.update(format="pddl"), "format 'pddl' is not 'nsil-learned-domain'"),
        (lambda d: d.update(version=2), "version 2; this nsil reads 1"),
    ],
)
def test_a_damaged_learned_json_is_named(tmp_path: Path, change: Any, message: str) -> None:
    data = _domain().to_json()
    change(data)
    folder = _write_learned(tmp_path / "l", data)
    with pytest.raises(LearnedDomainError, match=message) as e:
        LearnedDomain.load(folder)
    assert e.value.path == str(folder / "learned.json") and "\n" not in str(e.value)
    with pytest.raises(LearnedDomainError, match=message):
        LearnedDomain.from_json(data)


def test_learned_json_that_is_not_json_or_absent(tmp_path: Path) -> None:
    with pytest.raises(LearnedDomainError, match=r"nowhere: no such folder"):
        LearnedDomain.load(tmp_path / "nowhere")
    (tmp_path / "empty").mkdir()
    with pytest.raises(LearnedDomainError, match=r"empty: no learned\.json here"):
        LearnedDomain.load(tmp_path / "empty")
    folder = tmp_path / "l"
    folder.mkdir()
    (folder / "learned.json").write_text('{\n "name": "d",\n "predicates": [,]\n}')
    with pytest.raises(LearnedDomainError, match=r"learned\.json:3:17: is not valid JSON") as e:
        LearnedDomain.load(folder)
    assert (e.value.line, e.value.column) == (3, 17)
    (folder / "learned.json").write_bytes(b'{"name": "\xe9"}')
    with pytest.raises(LearnedDomainError, match="is not UTF-8 text"):
        LearnedDomain.load(folder)
    (folder / "learned.json").write_text("[1, 2]")
    with pytest.raises(LearnedDomainError, match="the file must be a JSON object, not a list"):
        LearnedDomain.load(folder)


# --- training inputs ---------------------------------------------------------------------
def _episode(label: str = "MOVE", success: bool = True, entities: int = 3) -> dict[str, Any]:
    t = 6
    return {
        "name": "ep_000000",
        "label": label,
        "entities": ["disk1", "peg1", "peg2"][:entities],
        "success": success,
        "obs": {"disk1_pos": np.zeros((t + 1, 3)), "eef_pos": np.zeros((t + 1, 3))},
        "actions": np.zeros((t, 7)),
    }


@pytest.mark.parametrize(
    ("episodes", "kw", "cls", "message"),
    [
        ([], {}, DatasetError, "data.zarr: holds no demonstrations"),
        ([_episode(success=False)] * 2, {}, DatasetError, "none of its 2 demonstrations succeeded"),
        ([_episode("PUSH")], {}, DatasetError, "no operator for the skill 'PUSH' (it has MOVE)"),
        ([_episode()], {"labels": ["WAIT"]}, DatasetError, "no operator for the skill 'WAIT'"),
        ([_episode("PUSH"), _episode("PUSH", success=False)], {"labels": ["MOVE"]},
         DatasetError, "holds no demonstrations of 'MOVE' (it has PUSH: 2)"),
        ([_episode(), _episode(success=False)] , {"labels": []}, DatasetError, "names no skill"),
        ([_episode(entities=2)], {}, DatasetError, "MOVE takes 3 objects in the learned domain"),
        ([{**_episode(), "actions": np.zeros((6, 3))}], {}, DatasetError, "actions of shape"),
        ([{"label": "MOVE"}], {}, DatasetError, "lacks entities, obs, actions"),
        ([_episode()], {"labels": "MOVE"}, InputTypeError, "not the string 'MOVE'"),
        ([_episode()], {"rotations": -1}, OptionError, "rotations: must be an integer"),
        ([_episode()], {"policy_config": {"width": 3}}, InputTypeError, "must be PolicyConfig"),
    ],
)  # fmt: skip
def test_training_inputs_are_checked_before_training(
    tmp_path: Path, episodes: list[dict[str, Any]], kw: dict[str, Any], cls: type, message: str
) -> None:
    folder = tmp_path / "skills"
    with pytest.raises(cls) as e:
        train_skills(episodes, _domain(), folder=folder, source="data.zarr", **kw)
    assert message in str(e.value)
    assert not folder.exists()  # nothing trained, nothing written


def test_observation_layouts_must_agree() -> None:
    other = _episode()
    other["obs"] = {**other["obs"], "disk1_quat": np.zeros((7, 4))}
    with pytest.raises(DatasetError, match="observes other keys or sizes"):
        train_skills([_episode(), other], _domain())
    with pytest.raises(DatasetError, match=r"^no demonstrations to train from$"):
        train_skills([], _domain())


def test_an_absent_gpu_fails_before_training(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from nsil.policy import PolicyConfig

    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    with pytest.raises(OptionError, match="no CUDA GPU"):
        train_skills([_episode()], _domain(), policy_config=PolicyConfig(device="cuda"),
                     folder=tmp_path / "s")  # fmt: skip
    assert not (tmp_path / "s").exists()


@pytest.mark.slow
def test_cli_train_errors_are_one_line_and_write_nothing(tmp_path: Path) -> None:
    from nsil.datasets import Dataset

    Dataset(tmp_path / "empty.zarr", env="hanoi", mode="a")
    _write_learned(tmp_path / "learned", _domain().to_json())
    base = ["train", "empty.zarr", "--domain", "learned", "-o", "skills"]
    cases = [
        ([], "no demonstrations"),
        (["--policy", "width=-3"], "--policy width: must be an integer from 2 to 4096, not -3"),
        (["--policy", "nonsense=1"], "policy has no option 'nonsense'"),
    ]
    if not torch.cuda.is_available():
        cases.append((["--device", "cuda"], "no CUDA GPU is available here"))
    for extra, message in cases:
        r = subprocess.run([sys.executable, "-m", "nsil", *base, *extra], capture_output=True,
                           text=True, cwd=tmp_path, timeout=300)  # fmt: skip
        lines = r.stderr.strip().splitlines()
        assert r.returncode == 2 and len(lines) == 1, (extra, r.stderr)
        assert lines[0].startswith("nsil: error: ") and message in lines[0], (extra, lines)
        assert "wrote" not in r.stdout and not (tmp_path / "skills").exists()
