"""Datasets on hostile ground: a dataset is created only where nothing is (never over a
user's files), atomically, and a damaged or incomplete one is a DatasetError naming the file
and why, never a KeyError, an AssertionError or a zarr traceback."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from nsil.datasets import Dataset, DatasetError
from nsil.demos import Demo, Noise
from nsil.envs.base import Config, Skill
from nsil.errors import InputError

T = 5


def _demo(env: str = "stack", seed: int = 0) -> Demo:
    rng = np.random.default_rng(seed)
    start = Config.of([("on", "cube1", "table"), ("on", "cube2", "table")])
    end = Config.of([("on", "cube1", "cube2"), ("on", "cube2", "table")])
    return Demo(
        env=env,
        skill=Skill("MOVE", ("cube1", "table", "cube2")),
        obs={"cube1_pos": rng.normal(size=(T + 1, 3)), "lit": np.zeros((T + 1, 1))},
        actions=rng.normal(size=(T, 7)).astype(np.float32),
        phases=["reach"] * T,
        start=start,
        end=end,
        expected=end,
        seed=seed,
        noise=Noise(),
        start_png=b"\x89PNG start",
        end_png=b"\x89PNG end",
        start_state=rng.normal(size=12),
        end_state=rng.normal(size=12),
    )


def _tree(root: Path) -> dict[str, bytes | None]:
    """Every path under ``root`` with its bytes (None: a folder or link)."""
    out: dict[str, bytes | None] = {}
    for p in sorted(root.rglob("*")):
        plain = p.is_file() and not p.is_symlink()
        out[str(p.relative_to(root))] = p.read_bytes() if plain else None
    return out


@pytest.fixture
def data(tmp_path: Path) -> Path:
    """A dataset of two stack demonstrations."""
    path = tmp_path / "d.zarr"
    ds = Dataset(path, env="stack", mode="a")
    ds.append(_demo())
    ds.append(_demo(seed=1))
    return path


def test_round_trip_keeps_all_zero_observations(data: Path) -> None:
    eps = list(Dataset(data))
    assert [e["name"] for e in eps] == ["ep_000000", "ep_000001"]
    assert np.array_equal(eps[1]["obs"]["cube1_pos"], _demo(seed=1).obs["cube1_pos"])
    assert eps[0]["obs"]["lit"].shape == (T + 1, 1) and eps[0]["start_png"] == b"\x89PNG start"
    # An all-zero array is written too, so its chunk's absence can be told from zeros.
    assert (data / "episodes" / "ep_000000" / "obs" / "lit" / "c" / "0" / "0").is_file()
    assert Dataset(data).summary() == {"MOVE": {"episodes": 2, "successes": 2}}


# --- where a dataset may be created -------------------------------------------------------
def test_a_folder_of_other_files_is_refused_untouched(tmp_path: Path) -> None:
    (tmp_path / "notes.txt").write_text("my notes")
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "data.bin").write_bytes(b"\x00\x01")
    before = _tree(tmp_path)
    with pytest.raises(DatasetError, match="holds files and is not an nsil dataset") as e:
        Dataset(tmp_path, env="stack", mode="a")
    assert e.value.path == str(tmp_path)
    assert _tree(tmp_path) == before


def test_a_file_a_symlink_or_another_environments_dataset_is_refused(
    tmp_path: Path, data: Path
) -> None:
    f = tmp_path / "file.zarr"
    f.write_text("not a folder")
    empty = tmp_path / "empty"
    empty.mkdir()
    link = tmp_path / "link.zarr"
    link.symlink_to(empty)
    to_data = tmp_path / "to-data.zarr"
    to_data.symlink_to(data)
    before = _tree(tmp_path)
    with pytest.raises(DatasetError, match="it is a file"):
        Dataset(f, env="stack", mode="a")
    with pytest.raises(DatasetError, match="symbolic link"):
        Dataset(link, env="stack", mode="a")
    with pytest.raises(DatasetError, match="symbolic link"):
        Dataset(to_data, env="stack", mode="a")
    with pytest.raises(DatasetError, match="holds 'stack' demonstrations, not 'hanoi'"):
        Dataset(data, env="hanoi", mode="a")
    with pytest.raises(DatasetError, match="needs the environment's name"):
        Dataset(tmp_path / "new.zarr", mode="a")
    with pytest.raises(DatasetError, match="mode must be 'r' or 'a'"):
        Dataset(data, mode="w")
    assert _tree(tmp_path) == before
    assert len(Dataset(to_data)) == 2  # reading through a link is fine


def test_an_absent_path_or_an_empty_folder_becomes_a_dataset(tmp_path: Path) -> None:
    deep = tmp_path / "a" / "b" / "new.zarr"
    Dataset(deep, env="stack", mode="a").append(_demo())
    assert len(Dataset(deep)) == 1
    empty = tmp_path / "empty"
    empty.mkdir()
    Dataset(empty, env="stack", mode="a").append(_demo())
    assert Dataset(empty).names() == ["ep_000000"]
    # An existing dataset is appended to.
    Dataset(empty, env="stack", mode="a").append(_demo(seed=3))
    assert len(Dataset(empty)) == 2
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temporaries


def test_the_current_folder_when_empty(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    here = tmp_path / "here"
    here.mkdir()
    monkeypatch.chdir(here)
    Dataset(".", env="stack", mode="a").append(_demo())
    assert Path.cwd() == here and (here / "zarr.json").is_file()  # the folder itself stays
    assert len(Dataset(here)) == 1
    with pytest.raises(DatasetError, match="not 'hanoi'"):
        Dataset(".", env="hanoi", mode="a")


def test_a_failing_creation_leaves_nothing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import nsil.datasets

    def broken(path: Any, data: bytes) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(nsil.datasets, "write_bytes", broken)
    with pytest.raises(OSError, match="disk full"):
        Dataset(tmp_path / "new.zarr", env="stack", mode="a")
    with pytest.raises(OSError, match="disk full"):
        Dataset(tmp_path / "a" / "b" / "new.zarr", env="stack", mode="a")
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(OSError, match="disk full"):
        Dataset(empty, env="stack", mode="a")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["empty"]
    assert not any(empty.iterdir())


def test_cli_demos_refuses_a_folder_of_other_files(tmp_path: Path) -> None:
    (tmp_path / "keep.txt").write_text("mine")
    for argv in (["demos", "stack", "-n", "1", "-o", "."],
                 ["explore", "stack", "-o", "g.json", "--dataset", "."]):  # fmt: skip
        r = subprocess.run([sys.executable, "-m", "nsil", *argv], capture_output=True,
                           text=True, cwd=tmp_path, timeout=300)  # fmt: skip
        lines = r.stderr.strip().splitlines()
        assert r.returncode == 2 and len(lines) == 1, (argv, r.stderr)
        assert "not an nsil dataset" in lines[0] or "holds files" in lines[0], lines
        assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.txt"]
        assert (tmp_path / "keep.txt").read_text() == "mine"


# --- damaged datasets -----------------------------------------------------------------------
def _json_edit(path: Path, change: Callable[[dict[str, Any]], Any]) -> None:
    meta = json.loads(path.read_text())
    change(meta)
    path.write_text(json.dumps(meta))


def _attrs(meta: dict[str, Any]) -> dict[str, Any]:
    attrs: dict[str, Any] = meta["attributes"]
    return attrs


ROOT = "zarr.json"
EP = "episodes/ep_000000/zarr.json"


@pytest.mark.parametrize(
    ("file", "change", "message"),
    [
        (ROOT, lambda m: _attrs(m).pop("format"), "not an nsil demonstration dataset"),
        (ROOT, lambda m: _attrs(m).update(version=2), "dataset version 2"),
        (ROOT, lambda m: _attrs(m).pop("env"), "the attributes lacks 'env'"),
        (ROOT, lambda m: _attrs(m).update(env_config=[1]), "env_config must be a JSON object"),
        (ROOT, lambda m: m.update(attributes=[]), "its attributes must be a JSON object"),
        (ROOT, lambda m: m.update(node_type="array"), "must be a zarr group"),
        (EP, lambda m: _attrs(m).pop("label"), "lacks 'label'"),
        (EP, lambda m: _attrs(m).update(entities="cube1"), "entities must be a list"),
        (EP, lambda m: _attrs(m).update(entities=[1]), r"entities\[0\] must be a string"),
        (EP, lambda m: _attrs(m).update(success="yes"), "success must be true or false"),
        (EP, lambda m: _attrs(m).update(start=["on"]), r"start\[0\] must be a list"),
        (EP, lambda m: _attrs(m).update(steps=9), "steps says 9, but there are 5 actions"),
        (EP, lambda m: _attrs(m).update(steps=-1), "steps must be an integer of at least 0"),
        (EP, lambda m: _attrs(m).update(phases=[3]), r"phases\[0\] must be a string"),
    ],
)
def test_bad_attributes_are_named(
    data: Path, file: str, change: Callable[[dict[str, Any]], Any], message: str
) -> None:
    _json_edit(data / file, change)
    with pytest.raises(DatasetError, match=message) as e:
        list(Dataset(data))
    assert isinstance(e.value, InputError) and e.value.path is not None
    assert e.value.path.startswith(str(data)) and "\n" not in str(e.value)


def _truncate(path: Path) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


def _replace_array(path: Path, values: Any) -> None:
    import zarr

    shutil.rmtree(path)
    zarr.open_group(str(path.parent), mode="a").create_array(path.name, data=values)


E0 = "episodes/ep_000000"


@pytest.mark.parametrize(
    ("damage", "where", "message"),
    [
        (lambda d: (d / ROOT).write_text("{oops"), ROOT, r"zarr\.json:1:2: is not valid JSON"),
        (lambda d: (d / ROOT).write_bytes(b"\xfe\xff"), ROOT, "is not UTF-8 text"),
        (lambda d: (d / E0 / "zarr.json").write_text("[]"), f"{E0}/zarr.json",
         "zarr.json must be a JSON object, not a list"),
        (lambda d: (d / E0 / "zarr.json").unlink(), E0, "episode ep_000000 has no zarr.json"),
        (lambda d: shutil.rmtree(d / E0 / "actions"), E0, "has no actions array"),
        (lambda d: shutil.rmtree(d / E0 / "obs"), E0, "has no observations"),
        (lambda d: (d / E0 / "obs" / "lit" / "zarr.json").unlink(), f"{E0}/obs/lit",
         "array obs/lit has no zarr.json"),
        (lambda d: _truncate(d / E0 / "actions" / "c" / "0" / "0"), f"{E0}/actions",
         r"array actions cannot be read \(RuntimeError"),
        (lambda d: (d / E0 / "obs" / "lit" / "c" / "0" / "0").unlink(), f"{E0}/obs/lit",
         "array obs/lit lacks 1 of its 1 chunk files"),
        (lambda d: (d / E0 / "start_state" / "zarr.json").write_text("{}"), f"{E0}/start_state",
         "array start_state cannot be read"),
        (lambda d: _replace_array(d / E0 / "actions", np.ones((5, 6))), E0,
         r"actions must be \(T, 7\) numbers"),
        (lambda d: _replace_array(d / E0 / "obs" / "cube1_pos", np.ones((5, 3))), E0,
         r"observation cube1_pos must be \(6, width\)"),
        (lambda d: _replace_array(d / E0 / "end_png", np.ones(3)), E0, "end_png must be bytes"),
    ],
)  # fmt: skip
def test_damaged_files_are_named(
    data: Path, damage: Callable[[Path], Any], where: str, message: str
) -> None:
    damage(data)
    with pytest.raises(DatasetError, match=message) as e:
        list(Dataset(data))
    assert e.value.path == str(data / where), str(e.value)
    assert "\n" not in str(e.value) and "Traceback" not in str(e.value)


def test_an_older_episode_without_every_chunk_still_reads(data: Path) -> None:
    # Before all_chunks, zarr skipped chunks of zeros; such an episode reads them as zeros.
    _json_edit(data / E0 / "zarr.json", lambda m: _attrs(m).pop("all_chunks"))
    (data / E0 / "obs" / "lit" / "c" / "0" / "0").unlink()
    ep = Dataset(data).episode(0)
    assert np.array_equal(ep["obs"]["lit"], np.zeros((T + 1, 1))) and "all_chunks" not in ep


def test_reading_a_non_dataset_names_why(tmp_path: Path, data: Path) -> None:
    with pytest.raises(DatasetError, match="no dataset here"):
        Dataset(tmp_path / "nothing.zarr")
    (tmp_path / "plain").mkdir()
    with pytest.raises(DatasetError, match=r"not an nsil dataset \(no zarr\.json\)"):
        Dataset(tmp_path / "plain")
    ds = Dataset(data)
    with pytest.raises(DatasetError, match="is not an episode name"):
        ds.episode("../../etc")
    with pytest.raises(DatasetError, match="no episode ep_000009"):
        ds.episode("ep_000009")
    with pytest.raises(IndexError, match="has 2 episodes"):
        ds.episode(2)
    _json_edit(data / E0 / "zarr.json", lambda m: _attrs(m).update(label=[]))
    with pytest.raises(DatasetError, match="label must be a string"):
        ds.summary()


def test_appending_never_reuses_a_damaged_name(data: Path) -> None:
    os.rename(data / "episodes" / "ep_000001", data / "episodes" / "ep_000007")
    (data / "episodes" / "notes").mkdir()  # not an episode: ignored
    assert Dataset(data, env="stack", mode="a").append(_demo()) == "ep_000008"
    assert Dataset(data).names() == ["ep_000000", "ep_000007", "ep_000008"]
