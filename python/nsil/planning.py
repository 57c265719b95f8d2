"""Classical planning with the Rust FF-style planner.

:func:`plan` parses a PDDL domain and problem (paths or PDDL text), grounds them and searches
as FF does: enforced hill-climbing over helpful actions, then complete greedy best-first search
if hill-climbing gets stuck. :func:`validate` checks any plan independently of the search.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Literal, overload

from nsil import _core
from nsil.graph import Graph

__all__ = ["Action", "Plan", "plan", "state_graph", "validate"]

Search = Literal["ff", "ehc", "gbfs"]
Heuristic = Literal["ff", "add"]


@dataclass(frozen=True)
class Action:
    """One plan step: an action name and the objects bound to its parameters."""

    name: str
    args: tuple[str, ...]

    def __str__(self) -> str:
        return f"({' '.join((self.name, *self.args))})"


@dataclass(frozen=True)
class Plan:
    """A plan and how it was found. Iterating yields its :class:`Action` steps."""

    actions: tuple[Action, ...]
    search: str
    """Which search found it: ``"ehc+agd"`` (hill-climbing with FF's added-goal deletion),
    ``"ehc"`` (plain hill-climbing) or ``"gbfs"`` (best-first)."""
    expanded: int
    """States expanded, by all searches run (a failed hill-climbing included)."""
    evaluated: int
    """Heuristic evaluations."""
    generated: int
    """Successor states generated."""
    facts: int
    """Ground facts of the task."""
    operators: int
    """Ground operators of the task."""
    ground_seconds: float
    """Time parsing and grounding."""
    search_seconds: float
    """Time searching."""

    @property
    def length(self) -> int:
        """Number of steps."""
        return len(self.actions)

    @property
    def seconds(self) -> float:
        """Total planning time."""
        return self.ground_seconds + self.search_seconds

    def __len__(self) -> int:
        return len(self.actions)

    def __iter__(self) -> Iterator[Action]:
        return iter(self.actions)

    @overload
    def __getitem__(self, i: int) -> Action: ...
    @overload
    def __getitem__(self, i: slice) -> tuple[Action, ...]: ...
    def __getitem__(self, i: int | slice) -> Action | tuple[Action, ...]:
        return self.actions[i]

    def to_ipc(self) -> str:
        """The plan in the IPC format: one step per line and a unit-cost comment."""
        lines = [str(a) for a in self.actions]
        lines.append(f"; cost = {len(self.actions)} (unit cost)")
        return "\n".join(lines) + "\n"

    def save(self, path: str | os.PathLike[str]) -> None:
        """Writes :meth:`to_ipc` to ``path`` atomically."""
        from nsil._atomic import write_text

        write_text(path, self.to_ipc())

    def summary(self) -> str:
        """One line of statistics."""
        return (
            f"{len(self.actions)} steps by {self.search}; {self.expanded} expanded, "
            f"{self.evaluated} evaluated; {self.facts} facts, {self.operators} operators; "
            f"{self.seconds:.3f} s (grounding {self.ground_seconds:.3f} s)"
        )


def _read(source: str | os.PathLike[str]) -> tuple[str, str | None]:
    """PDDL text and its path: a ``str`` containing ``(`` is PDDL text, anything else a path."""
    if isinstance(source, str) and "(" in source:
        return source, None
    path = Path(source)
    return path.read_text(encoding="utf-8"), str(path)


def plan(
    domain: str | os.PathLike[str],
    problem: str | os.PathLike[str],
    *,
    search: Search = "ff",
    heuristic: Heuristic = "ff",
    timeout: float | None = None,
) -> Plan:
    """Finds a plan for ``problem`` in ``domain`` (each a path or PDDL text).

    ``search`` is ``"ff"`` (hill-climbing, then best-first if it gets stuck: complete),
    ``"ehc"`` (hill-climbing only) or ``"gbfs"`` (best-first only); ``heuristic`` is ``"ff"``
    (relaxed plans, with helpful actions) or ``"add"``; ``timeout`` is in seconds.

    Raises :class:`nsil.errors.PddlError` (file, line, column, reason) for bad PDDL,
    :class:`nsil.errors.Unsolvable` (with the reason) when there is no plan,
    :class:`nsil.errors.PlanningTimeout` when the limit passes, and
    :class:`nsil.errors.SearchFailed` when ``search="ehc"`` gives up.
    """
    d_text, d_path = _read(domain)
    p_text, p_path = _read(problem)
    steps, which, expanded, evaluated, generated, facts, ops, t_ground, t_search = _core.plan(
        d_text, p_text, d_path, p_path, search, heuristic, timeout
    )
    return Plan(
        actions=tuple(Action(name, tuple(args)) for name, args in steps),
        search=which,
        expanded=expanded,
        evaluated=evaluated,
        generated=generated,
        facts=facts,
        operators=ops,
        ground_seconds=t_ground,
        search_seconds=t_search,
    )


def validate(
    domain: str | os.PathLike[str],
    problem: str | os.PathLike[str],
    plan: Plan | Iterable[Action | str] | str | os.PathLike[str],
) -> int:
    """Checks that ``plan`` solves ``problem``: every step applicable in turn and the goal
    reached. ``plan`` is a :class:`Plan`, a sequence of steps (:class:`Action` or
    ``"(move a b)"`` strings), IPC plan text, or a plan file. Returns the plan length; raises
    :class:`nsil.errors.InvalidPlan` naming the failing step and why."""
    d_text, d_path = _read(domain)
    p_text, p_path = _read(problem)
    if isinstance(plan, (str, os.PathLike)):
        text = plan if isinstance(plan, str) and ("(" in plan or not plan.strip()) else (
            Path(plan).read_text(encoding="utf-8")
        )
    else:
        text = "\n".join(str(a) for a in plan)
    return _core.validate(d_text, p_text, text, d_path, p_path)


def state_graph(
    domain: str | os.PathLike[str],
    problem: str | os.PathLike[str],
    *,
    max_states: int = 100_000,
    timeout: float | None = None,
) -> Graph:
    """The graph of states reachable from ``problem``'s initial state (domain and problem
    each a path or PDDL text): what a domain induces, and how tests make ground-truth graphs.

    Nodes are ``s0`` (the initial state), ``s1``, ... in breadth-first order, with attributes
    ``atoms`` (the true fluent atoms, e.g. ``"(on d1 d2)"``), ``init`` and ``goal`` (whether
    the problem's goal holds; the goal does not limit the exploration). Each applicable ground
    action is an edge labelled with the action's name, with attribute ``args`` (the objects);
    one that changes nothing is a self-loop. The graph attribute ``statics`` lists the atoms
    no action changes.

    Raises :class:`nsil.errors.PddlError` for bad PDDL, :class:`nsil.errors.GraphError` when
    more than ``max_states`` states are reachable, :class:`nsil.errors.PlanningTimeout` when
    ``timeout`` (seconds) passes.
    """
    if max_states < 1:
        raise ValueError(f"max_states must be at least 1, not {max_states}")
    d_text, d_path = _read(domain)
    p_text, p_path = _read(problem)
    return Graph._wrap(_core.state_graph(d_text, p_text, max_states, d_path, p_path, timeout))
