"""Argument types and the parser class of the ``nsil`` command line.

Numbers are checked where they are read, so ``-n -3``, ``--threads 0`` or ``--timeout nan``
fail at once with one line naming the option, never minutes later inside the work.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from typing import NoReturn

__all__ = [
    "Parser",
    "add_env_options",
    "add_threads",
    "count",
    "seconds",
    "seed",
    "set_threads",
    "share",
]


def add_env_options(parser: argparse.ArgumentParser, example: str = "disks=4 --set pegs=3") -> None:
    """The repeatable ``--set KEY=VALUE`` of every command that builds a scene (checked
    against the environment's declared options by :func:`nsil.options.key_values`)."""
    parser.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help=f"environment option, e.g. --set {example}",
    )


def add_threads(parser: argparse.ArgumentParser) -> None:
    """``--threads N`` of every command that runs torch (0: torch's default, all cores)."""
    parser.add_argument(
        "--threads", type=count(0, 1024), default=0, help="torch CPU threads (0: torch's default)"
    )


def set_threads(threads: int) -> None:
    """Applies ``--threads`` (imports torch only when it is set)."""
    if threads:
        import torch

        torch.set_num_threads(threads)


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line, ``nsil: error: ...``, exit status 2
    (argparse's default prints the whole usage first)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"nsil: error: {message} (see `{self.prog} --help`)\n")


def count(low: int, high: int | None = None) -> Callable[[str], int]:
    """An integer option from ``low`` to ``high`` (inclusive; ``None``: no upper bound)."""

    def read(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, not {text!r}") from None
        if value < low or (high is not None and value > high):
            span = f"from {low} to {high}" if high is not None else f"at least {low}"
            raise argparse.ArgumentTypeError(f"must be {span}, not {value}")
        return value

    return read


def seed(text: str) -> int:
    """A random seed: a whole number from 0 to 2^63 - 1 (what numpy's generators take)."""
    return count(0, 2**63 - 1)(text)


def seconds(text: str) -> float:
    """A time limit in seconds: a non-negative number; ``inf`` means none."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, not {text!r}") from None
    if math.isnan(value) or value < 0:
        raise argparse.ArgumentTypeError(f"must be a non-negative number of seconds, not {text}")
    return value


def fraction(text: str) -> float:
    """A share from 0 to 1."""
    value = share(text)
    if value > 1:
        raise argparse.ArgumentTypeError(f"must be a share from 0 to 1, not {text}")
    return value


def share(text: str) -> float:
    """A finite non-negative number (a noise fraction, a distance in metres)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, not {text!r}") from None
    if not math.isfinite(value) or value < 0:
        raise argparse.ArgumentTypeError(f"must be a finite non-negative number, not {text}")
    return value
