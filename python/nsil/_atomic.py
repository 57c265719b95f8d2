"""Atomic file writes: a reader sees the old file or the new one, never half of either.

A write never goes through a symlink, a FIFO or a device (:func:`refuse_special`): renaming
a new file over such a path would silently turn it into a regular file. New files get the
permissions the umask allows, as ``open()`` would give them (``mkstemp`` alone gives 0600).
"""

from __future__ import annotations

import os
import stat
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import BinaryIO

__all__ = ["file_mode", "refuse_special", "temporary_beside", "write_bytes", "write_text",
           "write_with"]


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def file_mode() -> int:
    """The permissions a new file gets from ``open()`` under the current umask."""
    return 0o666 & ~_umask()


def _kind(mode: int) -> str | None:
    if stat.S_ISREG(mode):
        return None
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISLNK(mode):
        return "a symbolic link"
    if stat.S_ISFIFO(mode):
        return "a FIFO"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def refuse_special(path: str | os.PathLike[str]) -> None:
    """Raises :class:`nsil.errors.OutputError` when ``path`` exists and is not a regular
    file (a folder, symlink, FIFO, device or socket): nsil writes files, and replaces only
    files."""
    try:
        mode = os.lstat(path).st_mode
    except (FileNotFoundError, NotADirectoryError):  # nothing there to replace
        return
    except OSError as e:
        from nsil.errors import OutputError

        raise OutputError(f"cannot check the output: {e.strerror}", path=os.fspath(path)) from None
    kind = _kind(mode)
    if kind is not None:
        from nsil.errors import OutputError

        raise OutputError(f"refusing to replace it: it is {kind}", path=os.fspath(path))


def temporary_beside(target: Path) -> Path:
    """A new empty file in ``target``'s folder, named after it and hidden, with the
    umask's permissions; the caller renames it over ``target`` or removes it."""
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        os.fchmod(fd, file_mode())
    finally:
        os.close(fd)
    return Path(tmp)


def write_with(path: str | os.PathLike[str], write: Callable[[BinaryIO], object]) -> None:
    """Lets ``write`` fill a synced temporary file in ``path``'s folder, then renames it
    over ``path`` (a checkpoint's ``torch.save``, a picture, a text)."""
    target = Path(path)
    refuse_special(target)
    tmp = temporary_beside(target)
    try:
        with open(tmp, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Writes ``data`` to ``path`` atomically."""
    write_with(path, lambda f: f.write(data))


def write_text(path: str | os.PathLike[str], text: str) -> None:
    """Writes ``text`` (UTF-8) to ``path`` atomically."""
    write_bytes(path, text.encode("utf-8"))
