"""Declared options: environments' ``--set KEY=VALUE``, the policy's and termination's
settings and the training device are checked before any work, each failure one typed error
naming the option and what it must be."""

from __future__ import annotations

import inspect
import subprocess
import sys
from typing import Any

import pytest
import torch

from nsil.envs import ENVIRONMENTS, make
from nsil.envs.options import OPTIONS, from_pairs
from nsil.errors import InputTypeError, NsilError, OptionError, OptionTypeError
from nsil.options import key_values
from nsil.policy import PolicyConfig, TerminationConfig


@pytest.fixture(autouse=True)
def one_thread() -> None:
    torch.set_num_threads(1)


def test_every_environment_declares_its_options_once() -> None:
    assert set(OPTIONS) == set(ENVIRONMENTS)
    from nsil.envs.forklift import ForkliftEnv, PalletStorageEnv
    from nsil.envs.hanoi import HanoiEnv
    from nsil.envs.kitchen import KitchenEnv
    from nsil.envs.nuts import NutAssemblyEnv
    from nsil.envs.stack import StackEnv

    classes: dict[str, Any] = {"hanoi": HanoiEnv, "stack": StackEnv, "nut-assembly": NutAssemblyEnv,
               "kitchen": KitchenEnv, "forklift": ForkliftEnv,
               "pallet-storage": PalletStorageEnv}  # fmt: skip
    for name, cls in classes.items():
        assert cls.name == name
        params = inspect.signature(cls.__init__).parameters
        own = {k: p.default for k, p in params.items() if k not in ("self", "kw", "seed")}
        declared = {k: o.default for k, o in OPTIONS[name].items() if k in own}
        assert own == declared, name  # the class's defaults are the declared ones
        arm = {"robot"} if name not in ("forklift", "pallet-storage") else set()
        assert set(OPTIONS[name]) == {*own, "seed", "control_freq", *arm}
        assert all(o.help for o in OPTIONS[name].values())
    # The arm is the base class's, as the control rate is: its default is the declared one.
    from nsil.envs.base import Env

    base = inspect.signature(Env.__init__).parameters
    assert base["robot"].default == OPTIONS["stack"]["robot"].default == "Panda"
    assert base["control_freq"].default == OPTIONS["stack"]["control_freq"].default


@pytest.mark.parametrize(
    ("env", "cfg", "cls", "message"),
    [
        ("hanoi", {"disks": 9}, OptionError,
         "hanoi option disks: must be an integer from 1 to 7, not 9"),
        ("hanoi", {"disks": 0}, OptionError, "from 1 to 7, not 0"),
        ("hanoi", {"disks": "four"}, OptionTypeError, "disks: must be an integer"),
        ("hanoi", {"disks": True}, OptionTypeError, "not true"),
        ("hanoi", {"disks": 3.0}, OptionTypeError, "not 3.0"),
        ("hanoi", {"pegs": None}, OptionTypeError,
         "pegs: must be an integer from 2 to 5, not null"),
        ("hanoi", {"peg_jitter": 0.2}, OptionError, "peg_jitter: must be a number from 0 to 0.1"),
        ("hanoi", {"peg_jitter": float("nan")}, OptionError, "not NaN"),
        ("hanoi", {"peg_jitter": "0.05"}, OptionTypeError, "peg_jitter"),
        ("hanoi", {"disk": 3}, OptionError, "hanoi has no option 'disk'; did you mean disks?"),
        ("stack", {"cubes": 6}, OptionError, "stack option cubes: must be an integer from 2"),
        ("stack", {"disks": 3}, OptionError, "(it has cubes, robot, seed, control_freq)"),
        ("nut-assembly", {"nuts": 4}, OptionError, "nuts: must be an integer from 1 to 3"),
        ("nut-assembly", {"pegs": 1}, OptionError, "pegs: must be an integer from 2 to 3"),
        ("kitchen", {"cook_seconds": 5.5}, OptionError,
         "cook_seconds: must be a number of at least 6"),
        ("kitchen", {"cook_seconds": float("inf")}, OptionError, "not Infinity"),
        ("kitchen", {"seed": -1}, OptionError,
         "seed: must be an integer of at least 0, or null"),
        ("kitchen", {"seed": "0"}, OptionTypeError, "seed"),
        ("stack", {"control_freq": 0}, OptionError,
         "control_freq: must be an integer from 1 to 500"),
        ("stack", {"control_freq": 501}, OptionError, "not 501"),
        ("kitchenette", {}, OptionError,
         "unknown environment 'kitchenette'; did you mean kitchen?"),
    ],
)  # fmt: skip
def test_make_refuses_bad_options(
    env: str, cfg: dict[str, object], cls: type, message: str
) -> None:
    with pytest.raises(cls) as e:
        make(env, **cfg)
    assert message in str(e.value)
    assert "\n" not in str(e.value)
    if cls is OptionTypeError:
        assert isinstance(e.value, TypeError) and isinstance(e.value, InputTypeError)
    else:
        assert isinstance(e.value, ValueError) and not isinstance(e.value, TypeError)


def test_options_are_checked_before_robosuite_loads() -> None:
    code = (
        "import sys\n"
        "from nsil.envs import make\n"
        "from nsil.errors import OptionError\n"
        "try:\n"
        "    make('hanoi', disks=9)\n"
        "except OptionError:\n"
        "    pass\n"
        "print('robosuite' in sys.modules, 'mujoco' in sys.modules)\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["False", "False"]


def test_a_float_option_takes_an_integer() -> None:
    from nsil.envs.options import check

    out = check("hanoi", {"peg_jitter": 0, "disks": 4})
    assert out == {"peg_jitter": 0.0, "disks": 4} and isinstance(out["peg_jitter"], float)


def test_key_values_reads_values_as_their_declared_type() -> None:
    got = from_pairs("hanoi", ["disks=4", "peg-jitter=0.02", "control_freq=25"])
    assert got == {"disks": 4, "peg_jitter": 0.02, "control_freq": 25}
    with pytest.raises(OptionTypeError, match="--set disks: must be an integer from 1 to 7, not '"):
        from_pairs("hanoi", ["disks=four"])
    with pytest.raises(OptionError, match="--set disks: must be an integer from 1 to 7, not 9"):
        from_pairs("hanoi", ["disks=9"])
    with pytest.raises(OptionError, match="hanoi has no option 'disc'; did you mean disks"):
        from_pairs("hanoi", ["disc=4"])
    with pytest.raises(OptionError, match="set it with --seed"):
        from_pairs("hanoi", ["seed=3"])
    with pytest.raises(OptionError, match="needs KEY=VALUE"):
        from_pairs("hanoi", ["disks"])
    with pytest.raises(OptionError, match="needs KEY=VALUE"):
        from_pairs("hanoi", ["=4"])


def test_key_values_never_keeps_an_unparsable_value_as_a_string() -> None:
    assert key_values(["a=1", "b=[1, 2]", 'c="text"', "d=null"]) == {
        "a": 1, "b": [1, 2], "c": "text", "d": None
    }  # fmt: skip
    with pytest.raises(OptionTypeError, match="'abc' is not a JSON value"):
        key_values(["a=abc"])
    # A string setting takes the text as it is, or in JSON quotes.
    policy: dict[str, Any] = {"options": PolicyConfig.options, "owner": "policy"}
    assert key_values(["device=cpu"], "--policy", **policy) == {"device": "cpu"}
    assert key_values(['device="cpu"'], "--policy", **policy) == {"device": "cpu"}
    with pytest.raises(OptionError, match="--policy device: must be auto, cpu, cuda"):
        key_values(["device=gpu"], "--policy", **policy)
    with pytest.raises(OptionTypeError, match="--policy lr: must be a number above 0, not 'abc'"):
        key_values(["lr=abc"], "--policy", **policy)


@pytest.mark.parametrize(
    ("cfg", "cls", "message"),
    [
        ({"width": -3}, OptionError, "policy option width: must be an integer from 2 to 4096"),
        ({"nonsense": 1}, OptionError, "policy has no option 'nonsense'"),
        ({"lr": "abc"}, OptionTypeError, "policy option lr: must be a number above 0"),
        ({"lr": 0.0}, OptionError, "lr: must be a number above 0, not 0"),
        ({"lr": float("nan")}, OptionError, "not NaN"),
        ({"iterations": 0}, OptionError, "iterations: must be an integer of at least 1"),
        ({"iterations": True}, OptionTypeError, "not true"),
        ({"iterations": 2.5}, OptionTypeError, "iterations"),
        ({"dropout": 1.5}, OptionError, "dropout: must be a number from 0 to 1"),
        ({"diffusion_steps": 1}, OptionError, "diffusion_steps"),
        ({"width": 30}, OptionError, "width: must be even and a multiple of heads (4)"),
        ({"width": 6, "heads": 4}, OptionError, "multiple of heads"),
        ({"n_action": 17}, OptionError, "n_action: must be at most horizon (16)"),
        ({"seed": -1}, OptionError, "seed"),
        ({"device": "gpu"}, OptionError, "device: must be auto, cpu, cuda, cuda:N or mps"),
        ({"device": 0}, OptionTypeError, "device"),
    ],
)
def test_policy_settings_are_checked(cfg: dict[str, object], cls: type, message: str) -> None:
    with pytest.raises(cls) as e:
        PolicyConfig(**cfg)  # type: ignore[arg-type]
    assert message in str(e.value)


def test_termination_settings_are_checked() -> None:
    assert TerminationConfig(lr=1).lr == 1.0  # an integer is a number
    with pytest.raises(OptionError, match="termination has no option 'tails'; did you mean tail"):
        TerminationConfig(tails=2)  # type: ignore[call-arg]
    with pytest.raises(OptionError, match="termination option patience: must be an integer of"):
        TerminationConfig(patience=0)
    with pytest.raises(OptionError, match="termination option slack: must be a number above 0"):
        TerminationConfig(slack=-1.0)
    with pytest.raises(OptionTypeError, match="termination option hidden"):
        TerminationConfig(hidden="64")  # type: ignore[arg-type]
    with pytest.raises(OptionTypeError, match="given twice"):
        TerminationConfig(2, tail=3)  # type: ignore[misc]
    # The defaults are valid, and a config survives dataclasses.replace (it is checked again).
    import dataclasses

    with pytest.raises(OptionError, match="iterations"):
        dataclasses.replace(TerminationConfig(), iterations=-5)


def test_an_absent_gpu_is_refused_before_training(monkeypatch: pytest.MonkeyPatch) -> None:
    from nsil.policy import DiffusionPolicy
    from nsil.policy.config import resolve_device

    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    assert resolve_device("auto") == torch.device("cpu")
    with pytest.raises(OptionError, match=r"device cuda: no CUDA GPU is available here"):
        resolve_device("cuda")
    with pytest.raises(OptionError, match="device cuda:1"):
        DiffusionPolicy(4, 2, PolicyConfig(device="cuda:1"))
    with pytest.raises(OptionError, match="must be auto, cpu"):
        resolve_device("tpu")


def test_cli_option_errors_are_one_line(tmp_path: object) -> None:
    from pathlib import Path

    work = Path(str(tmp_path))
    (work / "keep.txt").write_text("mine")
    cases = [
        (["demos", "hanoi", "-o", "d.zarr", "--set", "disks=four"], "disks: must be an integer"),
        (["demos", "stack", "-o", "d.zarr", "--set", "nonsense=1"], "stack has no option 'nons"),
        (["explore", "hanoi", "-o", "g.json", "--set", "pegs=9"], "pegs: must be an integer from"),
    ]  # fmt: skip
    for argv, message in cases:
        r = subprocess.run(
            [sys.executable, "-m", "nsil", *argv], capture_output=True, text=True, cwd=work,
            timeout=120,
        )  # fmt: skip
        assert r.returncode == 2, (argv, r.stderr)
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("nsil: error: ") and message in lines[0]
        assert sorted(p.name for p in work.iterdir()) == ["keep.txt"]  # nothing written


def test_errors_are_nsil_errors() -> None:
    for cls in (OptionError, OptionTypeError):
        assert issubclass(cls, NsilError) and issubclass(cls, ValueError)
