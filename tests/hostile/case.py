"""What a hostile-input case is: a class, a name, a command (CLI arguments or a Python API
snippet) and what a safe nsil must do with it."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

CLASSES = (
    "data-loss",
    "traceback",
    "panic",
    "silent-wrong-answer",
    "range",
    "time-limit",
    "interrupt",
)
"""The issue's classes of failure, in report order."""

Setup = Callable[[Path, Path], None]
"""Prepares a case's working folder: ``setup(work, fixtures)``."""


@dataclass
class Outcome:
    """What one run of a case produced, for the extra checks."""

    work: Path
    rc: int | None
    stdout: str
    stderr: str
    seconds: float
    api: dict[str, Any] | None = None


Check = Callable[[Outcome], "str | None"]
"""An extra check: returns why the case failed, or ``None``."""


@dataclass
class Case:
    """One hostile input.

    ``argv`` are the arguments after ``nsil`` (``{F}`` stands for the fixtures folder,
    ``{W}`` for the working folder, which is also the current directory); ``code`` is a
    Python snippet run instead, with ``nsil``, ``F``, ``W`` and ``check(cond, why)`` in scope.

    ``expect`` lists the acceptable results separated by ``|``: exit statuses for the CLI
    (``"2"`` bad input, ``"1"`` no result, ``"0"`` success), and for the API ``ok`` or the
    names the exception's class must derive from, joined by ``+``
    (``"NsilError+ValueError"``). ``outputs`` are pre-existing paths the command may
    replace when it succeeds; every other pre-existing file must stay byte-identical, and a
    failing command may create nothing but what ``allow_new`` matches (glob patterns).
    ``limit`` is the time limit under test (seconds); ``interrupt`` sends SIGINT that many
    seconds after the start. ``heavy`` cases import robosuite or torch.
    """

    cls: str
    name: str
    argv: tuple[str, ...] | None = None
    code: str | None = None
    expect: str = "2"
    setup: Setup | None = None
    outputs: tuple[str, ...] = ()
    allow_new: tuple[str, ...] = ()
    limit: float | None = None
    interrupt: float | None = None
    heavy: bool = False
    kill: float = 60.0
    check: Check | None = None
    answer: bool = False
    """Exit 1 may be an answer printed on stdout (``graph iso``: not isomorphic) rather
    than an error on stderr."""
    note: str = ""
    needs: tuple[str, ...] = field(default=())
    """Fixtures beyond the light ones (``"heavy"``: dataset and robot domain)."""

    def __post_init__(self) -> None:
        if self.cls not in CLASSES:
            raise ValueError(f"unknown class {self.cls!r}")
        if (self.argv is None) == (self.code is None):
            raise ValueError(f"{self.name}: give argv or code")

    @property
    def kind(self) -> str:
        return "cli" if self.argv is not None else "api"

    def command(self) -> str:
        """The case's command as one readable line."""
        if self.argv is not None:
            return "nsil " + " ".join(_quote(a) for a in self.argv)
        return "python: " + " ".join((self.code or "").split())


def _quote(arg: str) -> str:
    import shlex

    return shlex.quote(arg)
