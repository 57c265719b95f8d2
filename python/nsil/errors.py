"""Exceptions raised by nsil.

Every error nsil raises on purpose derives from :class:`NsilError`. Errors about bad input
also derive from :class:`ValueError` and, where the input came from a file, say where:
``path``, 1-based ``line`` and ``column``, and a plain ``reason``.
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "CheckpointError",
    "DatasetError",
    "DomainNotFound",
    "EdgeIndexError",
    "GraphError",
    "GraphFormatError",
    "InputError",
    "InputTypeError",
    "InternalError",
    "InvalidPlan",
    "LearnedDomainError",
    "NoResult",
    "NsilError",
    "OptionError",
    "OptionTypeError",
    "OutputError",
    "PddlError",
    "PlanningError",
    "PlanningTimeout",
    "SearchFailed",
    "TimeLimitExceeded",
    "Unsolvable",
]


class NsilError(Exception):
    """Base class of every error nsil raises on purpose."""


class InputError(NsilError, ValueError):
    """Bad input, with where (``path``, ``line``, ``column``, when known) and why (``reason``)."""

    def __init__(
        self,
        reason: str,
        *,
        path: str | None = None,
        line: int | None = None,
        column: int | None = None,
    ) -> None:
        self.reason = reason
        self.path = path
        self.line = line
        self.column = column
        super().__init__(self._message())

    def _message(self) -> str:
        if self.path is None and self.line is None:
            return self.reason
        where = self.path if self.path is not None else "<string>"
        if self.line is not None:
            where += f":{self.line}"
            if self.column is not None:
                where += f":{self.column}"
        return f"{where}: {self.reason}"

    def __reduce__(self) -> tuple[Any, ...]:  # keep the keyword fields through pickling
        return (_rebuild, (type(self), self.reason, self.path, self.line, self.column))


def _rebuild(
    cls: type[InputError], reason: str, path: str | None, line: int | None, column: int | None
) -> InputError:
    return cls(reason, path=path, line=line, column=column)


class CheckpointError(InputError):
    """A saved policy, termination or skill library cannot be read: the file is missing or
    damaged, or it was written by a version with settings this one does not know."""


class DatasetError(InputError):
    """A demonstration dataset that cannot be read, created, appended to or trained from:
    a damaged or incomplete file (``path`` names it), a folder that is not a dataset, a
    dataset of another environment, no usable demonstrations."""

    def _message(self) -> str:  # a dataset given as episodes in memory has no path
        return super()._message() if self.path is not None else self.reason


class LearnedDomainError(InputError):
    """A ``learned.json`` (what ``nsil learn`` saves) that cannot be read: missing, not
    JSON, or with missing keys, wrong types or an unknown format or version."""


class GraphFormatError(InputError):
    """A graph file (or JSON text) is malformed: syntax, schema, unknown or duplicate nodes."""


class GraphError(NsilError, ValueError):
    """An operation on a graph is invalid: unknown node, duplicate id, wrong-sized partition."""


class InputTypeError(InputError, TypeError):
    """An argument or value of the wrong type (a string where a list of names is needed,
    text where a number is): a :class:`TypeError`, as Python has it, and bad input."""


class OptionError(InputError):
    """A setting (an environment's ``--set KEY=VALUE``, a policy's ``--policy``) that is
    unknown or out of range; the message names the setting and what it must be."""

    def _message(self) -> str:  # options come from arguments, not files
        return super()._message() if self.path is not None else self.reason


class OptionTypeError(OptionError, InputTypeError):
    """A setting of the wrong type (text or ``true`` where an integer is needed)."""


class NoResult(NsilError):
    """The work ran but gave nothing to keep: every demonstration failed, say. The CLI
    exits with status 1, as for "no plan"."""


class OutputError(InputError):
    """An output path nsil must not or cannot write: a folder that is not nsil's own, a
    symlink, FIFO or device, a file where a folder is needed (or the reverse), a parent that
    cannot be created. Raised before any work starts; nothing is written."""


class EdgeIndexError(GraphError, IndexError):
    """An edge index outside the graph's edges: an :class:`IndexError`, as Python has it."""


class PddlError(InputError):
    """A PDDL domain or problem is malformed or uses an unsupported feature."""


class PlanningError(NsilError):
    """No plan was returned (base of :class:`Unsolvable`, :class:`PlanningTimeout`,
    :class:`SearchFailed`)."""


class Unsolvable(PlanningError):
    """The task has no plan; the message says how that is known (an unreachable goal found
    by grounding, or a complete search that exhausted the state space)."""


class TimeLimitExceeded(NsilError, TimeoutError):
    """A time limit passed before the work was done: ``seconds`` (the limit) and ``stage``
    (what was running) say which."""

    def __init__(
        self, message: str, *, seconds: float | None = None, stage: str | None = None
    ) -> None:
        self.seconds = seconds
        self.stage = stage
        super().__init__(message)


class PlanningTimeout(PlanningError, TimeLimitExceeded):
    """The time limit passed before a plan was found."""

    def __init__(
        self,
        message: str,
        *,
        seconds: float | None = None,
        stage: str | None = None,
        expanded: int = 0,
        evaluated: int = 0,
    ) -> None:
        self.expanded = expanded
        self.evaluated = evaluated
        super().__init__(message, seconds=seconds, stage=stage)


class SearchFailed(PlanningError):
    """An incomplete search gave up (enforced hill-climbing alone, or breadth-first search
    at its memory bound); the task may still be solvable with the default search, whose FF
    half falls back to complete best-first search."""


class InvalidPlan(NsilError, ValueError):
    """A plan does not solve its task: ``step`` (0-based, ``None`` for the final goal check)
    and ``reason`` say where and why."""

    def __init__(self, message: str, *, step: int | None = None, reason: str = "") -> None:
        self.step = step
        self.reason = reason or message
        super().__init__(message)


class DomainNotFound(NsilError):
    """No domain within the learner's bounds fits the graphs. ``bounds`` names the bounds
    searched (e.g. ``{"max_predicates": 4, "max_action_arity": 3}``); ``proven`` says
    whether every candidate was refuted (``False``: the time ran out first)."""

    def __init__(
        self, message: str, *, bounds: dict[str, int] | None = None, proven: bool = False
    ) -> None:
        self.bounds = dict(bounds or {})
        self.proven = proven
        super().__init__(message)

    def __reduce__(self) -> tuple[Any, ...]:
        return (_rebuild_not_found, (str(self), self.bounds, self.proven))


def _rebuild_not_found(message: str, bounds: dict[str, int], proven: bool) -> DomainNotFound:
    return DomainNotFound(message, bounds=bounds, proven=proven)


class InternalError(NsilError):
    """A bug inside nsil (a Rust panic caught at the boundary). Please report it."""
