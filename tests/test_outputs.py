"""Output paths: checked before the work, written all together or not at all, never through
a symlink, FIFO or device, and never into a folder nsil did not make."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import pytest

from nsil._atomic import write_text
from nsil.errors import OutputError
from nsil.outputs import Outputs, check_file, check_folder


def test_a_set_is_committed_together(tmp_path: Path) -> None:
    a, b = tmp_path / "a.txt", tmp_path / "sub" / "b.txt"
    a.write_text("old a")
    with Outputs() as out:
        out.file(a)
        out.file(b)
        out.put(a, "new a")
        out.put(b, b"new b")
        assert a.read_text() == "old a" and not b.exists()  # nothing visible before commit
        assert out.commit() == [a, b]
    assert a.read_text() == "new a" and b.read_bytes() == b"new b"
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["a.txt", "b.txt", "sub"]


def test_an_aborted_set_leaves_the_old_files_and_no_debris(tmp_path: Path) -> None:
    a = tmp_path / "a.txt"
    a.write_text("old a")
    with pytest.raises(RuntimeError), Outputs() as out:
        out.put(a, "new a")
        out.put(tmp_path / "new" / "deeper" / "c.txt", "c")
        raise RuntimeError("the work failed after staging")
    assert a.read_text() == "old a"
    assert [p.name for p in tmp_path.iterdir()] == ["a.txt"]  # staged files, made folders gone


def test_a_failing_rename_restores_the_files_already_replaced(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    a, b = tmp_path / "a.txt", tmp_path / "b.txt"
    a.write_text("old a")
    b.write_text("old b")
    real = os.replace
    calls = {"n": 0}

    def flaky(src: str | os.PathLike[str], dst: str | os.PathLike[str]) -> None:
        calls["n"] += 1
        if calls["n"] == 2:  # a replaced, then b fails
            raise OSError(28, "No space left on device")
        real(src, dst)

    out = Outputs()
    out.put(a, "new a")
    out.put(b, "new b")
    monkeypatch.setattr(os, "replace", flaky)
    with pytest.raises(OSError):
        out.commit()
    monkeypatch.setattr(os, "replace", real)
    out.abort()
    assert a.read_text() == "old a" and b.read_text() == "old b"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt", "b.txt"]


def test_stale_files_are_removed_only_at_commit(tmp_path: Path) -> None:
    stale = tmp_path / "problem-3.pddl"
    stale.write_text("x")
    out = Outputs()
    out.remove(stale)
    out.put(tmp_path / "domain.pddl", "d")
    assert stale.exists()
    out.commit()
    assert not stale.exists() and (tmp_path / "domain.pddl").exists()


@pytest.mark.parametrize("kind", ["symlink", "fifo", "folder", "dangling"])
def test_special_targets_are_refused(tmp_path: Path, kind: str) -> None:
    target = tmp_path / "out.json"
    real = tmp_path / "real.json"
    real.write_text("keep")
    if kind == "symlink":
        target.symlink_to(real)
    elif kind == "dangling":
        target.symlink_to(tmp_path / "nowhere")
    elif kind == "fifo":
        os.mkfifo(target)
    else:
        target.mkdir()
    with pytest.raises(OutputError, match="refusing"):
        check_file(target)
    with pytest.raises(OutputError, match="refusing"):
        write_text(target, "new")
    assert real.read_text() == "keep"
    assert not (tmp_path / "nowhere").exists()


def test_a_device_is_refused() -> None:
    with pytest.raises(OutputError, match="device"):
        check_file("/dev/null")


def test_output_needs_a_name_and_a_folder(tmp_path: Path) -> None:
    (tmp_path / "file").write_text("x")
    with pytest.raises(OutputError, match="file name"):
        check_file("")
    with pytest.raises(OutputError, match="it is a folder"):
        check_file(tmp_path / ".")
    with pytest.raises(OutputError, match="not a folder"):
        check_file(tmp_path / "file" / "out.json")
    with pytest.raises(OutputError, match="two outputs"):
        out = Outputs()
        out.file(tmp_path / "x.json")
        out.file(tmp_path / "." / "x.json")


def test_folders_nsil_did_not_make_are_refused(tmp_path: Path) -> None:
    def owned(p: Path) -> bool:
        return (p / "learned.json").is_file()

    assert check_folder(tmp_path / "new", owned, "learned-domain folder") == tmp_path / "new"
    (tmp_path / "empty").mkdir()
    check_folder(tmp_path / "empty", owned, "learned-domain folder")
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("a user's file")
    with pytest.raises(OutputError, match="not a learned-domain folder"):
        check_folder(mine, owned, "learned-domain folder")
    (mine / "learned.json").write_text("{}")
    check_folder(mine, owned, "learned-domain folder")
    (tmp_path / "link").symlink_to(mine)
    with pytest.raises(OutputError, match="symbolic link"):
        check_folder(tmp_path / "link", owned, "learned-domain folder")


def test_new_files_follow_the_umask(tmp_path: Path) -> None:
    old = os.umask(0o027)
    try:
        write_text(tmp_path / "a.txt", "x")
        out = Outputs()
        out.put(tmp_path / "b.txt", "y")
        out.commit()
    finally:
        os.umask(old)
    for name in ("a.txt", "b.txt"):
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == 0o640
