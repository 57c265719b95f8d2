"""What a command writes, checked before it works and written all together at the end.

A command declares its outputs first (:meth:`Outputs.file`, :func:`check_folder`), so a
path it must not write fails before minutes of exploring, learning or training. Its
results are then staged as hidden temporary files beside their targets and renamed into
place together by :meth:`Outputs.commit`; if anything fails before or during the commit,
every target keeps its old content (replaced files are restored from hard links made just
before the renames). Folders follow one rule: nsil writes into a folder only when it is
absent, empty, or one nsil made for the same purpose (``owned`` recognises it), so a
mistyped ``-o .`` can never clobber a user's files.
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import BinaryIO

from nsil._atomic import refuse_special, temporary_beside
from nsil.errors import OutputError

__all__ = ["Outputs", "check_file", "check_folder", "check_parents", "staging"]


def check_parents(path: Path) -> None:
    """Raises unless ``path``'s missing parents can be made: the nearest existing ancestor
    must be a writable folder."""
    parent = path.parent
    while not parent.exists():
        if parent.is_symlink():  # a dangling link
            raise OutputError(f"its folder {parent} is a broken symbolic link", path=str(path))
        if parent == parent.parent:
            break
        parent = parent.parent
    if not parent.is_dir():
        raise OutputError(f"{parent} is not a folder", path=str(path))
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(f"the folder {parent} is not writable", path=str(path))


def check_file(path: str | os.PathLike[str]) -> Path:
    """``path`` as an output file: absent or a regular file, in a folder that exists or can
    be made. Raises :class:`~nsil.errors.OutputError` otherwise."""
    p = Path(path)
    if str(path) == "" or p.name in ("", ".", ".."):
        raise OutputError("an output file needs a file name", path=str(path))
    refuse_special(p)
    if p.exists() and not os.access(p, os.W_OK):
        raise OutputError("the file is not writable", path=str(p))
    check_parents(p)
    return p


def check_folder(path: str | os.PathLike[str], owned: Callable[[Path], bool], what: str) -> Path:
    """``path`` as an output folder: absent, empty, or one that ``owned`` says nsil made
    for this purpose (``what`` names it in the error). Raises
    :class:`~nsil.errors.OutputError` otherwise, before anything is written."""
    p = Path(path)
    if p.is_symlink():
        raise OutputError("refusing to write into it: it is a symbolic link", path=str(p))
    if p.exists():
        if not p.is_dir():
            raise OutputError(f"it is not a folder (a {what} is a folder)", path=str(p))
        if any(p.iterdir()) and not owned(p):
            raise OutputError(
                f"the folder holds files and is not a {what}; nsil writes only into a new or "
                f"empty folder or a {what} it wrote before",
                path=str(p),
            )
        if not os.access(p, os.W_OK | os.X_OK):
            raise OutputError("the folder is not writable", path=str(p))
    else:
        check_parents(p / "x")
    return p


def _keep(target: Path) -> Path:
    """A hidden copy of ``target``'s current content beside it (a hard link where the file
    system has them), to put back if the commit fails."""
    keep = temporary_beside(target)
    keep.unlink()
    try:
        os.link(target, keep)
    except OSError:
        shutil.copy2(target, keep)
    return keep


@contextlib.contextmanager
def staging(outputs: Outputs | None) -> Iterator[Outputs]:
    """``outputs`` to stage into (the caller commits it with its other files), or, with
    None, a set of the block's own, committed when the block ends and dropped if it fails."""
    if outputs is not None:
        yield outputs
        return
    with Outputs() as own:
        yield own
        own.commit()


class Outputs:
    """One command's outputs: declared and checked up front, staged, then committed as a set.

    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> with Outputs() as out:
    ...     a = out.file(d / "a.txt")
    ...     out.put(a, "hello\\n")
    ...     _ = out.commit()
    >>> (d / "a.txt").read_text()
    'hello\\n'
    """

    def __init__(self) -> None:
        self._declared: set[Path] = set()
        self._staged: dict[Path, Path] = {}
        self._removals: set[Path] = set()
        self._made: list[Path] = []

    def __enter__(self) -> Outputs:
        return self

    def __exit__(self, *exc: object) -> None:
        self.abort()

    # --- declaring -------------------------------------------------------------------
    def file(self, path: str | os.PathLike[str]) -> Path:
        """Declares an output file (see :func:`check_file`); a path given twice is an error."""
        p = check_file(path)
        key = p.resolve()
        if key in self._declared:
            raise OutputError("the same path is given for two outputs", path=str(p))
        self._declared.add(key)
        return p

    # --- staging ---------------------------------------------------------------------
    def _mkdirs(self, folder: Path) -> None:
        missing = []
        while not folder.exists():
            missing.append(folder)
            folder = folder.parent
        for d in reversed(missing):
            d.mkdir()
            self._made.append(d)

    def put_with(self, path: str | os.PathLike[str], write: Callable[[BinaryIO], object]) -> None:
        """Stages ``path``'s new content, written by ``write`` into a hidden temporary file
        beside it; nothing is visible until :meth:`commit`."""
        target = Path(path)
        refuse_special(target)
        old = self._staged.pop(target, None)
        if old is not None:
            old.unlink(missing_ok=True)
        try:
            self._mkdirs(target.parent)
            tmp = temporary_beside(target)
            self._staged[target] = tmp
            with open(tmp, "wb") as f:
                write(f)
                f.flush()
                os.fsync(f.fileno())
        except OSError as e:
            raise OutputError(f"cannot write it: {e.strerror or e}", path=str(target)) from None

    def put(self, path: str | os.PathLike[str], data: str | bytes) -> None:
        """Stages ``data`` (text is written as UTF-8) as ``path``'s new content."""
        raw = data.encode("utf-8") if isinstance(data, str) else data
        self.put_with(path, lambda f: f.write(raw))

    def remove(self, path: str | os.PathLike[str]) -> None:
        """Deletes ``path`` at commit: a stale file an earlier run of nsil wrote."""
        self._removals.add(Path(path))

    def remove_stale(self, folder: Path, pattern: str) -> None:
        """Deletes at commit the files in ``folder`` named as ``pattern`` (a regular
        expression for the whole name) that this set does not write: what an earlier,
        bigger run left in a folder of nsil's own."""
        if folder.is_dir():
            for f in folder.iterdir():
                if f not in self._staged and re.fullmatch(pattern, f.name):
                    self.remove(f)

    # --- committing ------------------------------------------------------------------
    def commit(self) -> list[Path]:
        """Renames every staged file into place and deletes the stale ones, all or none:
        if one rename fails, the files already replaced get their old content back."""
        backups: dict[Path, Path | None] = {}
        done: list[Path] = []
        try:
            for target in [*self._staged, *sorted(self._removals - set(self._staged))]:
                backups[target] = None
                if target.exists():
                    backups[target] = _keep(target)
            for target, tmp in self._staged.items():
                os.replace(tmp, target)
                done.append(target)
            for target in self._removals - set(self._staged):
                target.unlink(missing_ok=True)
                done.append(target)
        except BaseException:
            for target in reversed(done):
                keep = backups.get(target)
                if keep is not None:
                    os.replace(keep, target)
                else:
                    target.unlink(missing_ok=True)
            raise
        finally:
            for keep in backups.values():
                if keep is not None:
                    keep.unlink(missing_ok=True)
        written = list(self._staged)
        self._staged.clear()
        self._removals.clear()
        self._made.clear()
        return written

    def abort(self) -> None:
        """Drops everything staged and the folders made for it: the targets are untouched."""
        for tmp in self._staged.values():
            tmp.unlink(missing_ok=True)
        self._staged.clear()
        for d in reversed(self._made):
            with contextlib.suppress(OSError):  # something else was put there
                d.rmdir()
        self._made.clear()
