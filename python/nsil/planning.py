"""Classical planning with the Rust FF-style planner.

:func:`plan` parses a PDDL domain and problem (paths or PDDL text), grounds them and searches
as FF does: enforced hill-climbing over helpful actions (first along the goal agenda, the
goals in the order they must be achieved), then complete greedy best-first search if
hill-climbing gets stuck. :func:`validate` checks any plan independently of the search.

Paths or text: a ``str`` is PDDL (or plan) text when its first non-whitespace character is
``(`` or ``;`` (a comment) and no file of that name exists; any other ``str``, and every
:class:`os.PathLike`, is a path. Files must be UTF-8 (a leading byte-order mark is allowed).
Every call can be stopped with Ctrl-C (:class:`KeyboardInterrupt`) within a fraction of a
second, and ``timeout`` bounds the whole call, parsing and grounding included.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Literal, overload

from nsil import _core
from nsil.errors import InputError, InputTypeError, PddlError
from nsil.graph import Graph

__all__ = ["Action", "Plan", "plan", "shortest_plan", "state_graph", "validate"]

Search = Literal["portfolio", "ff", "ehc", "gbfs", "bfs", "optimal"]
Heuristic = Literal["ff", "add", "max", "lmcut"]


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
    """Which search found it: ``"agenda"`` (hill-climbing along FF's goal agenda, goal
    stage by goal stage), ``"ehc+agd"`` (hill-climbing with FF's added-goal deletion),
    ``"ehc"`` (plain hill-climbing), ``"gbfs"`` (best-first), ``"bfs"`` (breadth-first,
    shortest) or ``"astar"`` (optimal); for the portfolio, the winner."""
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


def _is_text(source: str | os.PathLike[str]) -> bool:
    """Whether ``source`` is text rather than a path (the rule in the module docstring): a
    path containing ``(`` must stay readable, and text never names a file by accident."""
    if not isinstance(source, str):
        return False
    start = source.lstrip()[:1]
    return start in ("(", ";") and not os.path.exists(source)


def _decode(data: bytes, path: str, error: type[InputError]) -> str:
    """UTF-8 text of a file, or ``error`` naming the file, line and column of the first
    byte that is not UTF-8 (columns count characters, as the parsers' do)."""
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        bad = e.start
        line_start = data.rfind(b"\n", 0, bad) + 1
        column = len(data[line_start:bad].decode("utf-8-sig", errors="replace")) + 1
        raise error(
            f"not UTF-8 text (byte 0x{data[bad]:02x})",
            path=path,
            line=data.count(b"\n", 0, bad) + 1,
            column=column,
        ) from None


def _encodable(text: str, error: type[InputError]) -> str:
    """``text`` unless it holds characters UTF-8 cannot encode (lone surrogates)."""
    try:
        text.encode("utf-8")
    except UnicodeEncodeError as e:
        before = text[: e.start]
        raise error(
            f"text holds a character UTF-8 cannot encode ({text[e.start]!r})",
            line=before.count("\n") + 1,
            column=e.start - (before.rfind("\n") + 1) + 1,
        ) from None
    return text


def _read(
    source: str | os.PathLike[str], error: type[InputError] = PddlError
) -> tuple[str, str | None]:
    """Text and its path (``None`` for text given directly). A missing file raises
    :class:`FileNotFoundError` naming it; bad bytes raise ``error`` with file, line and
    column."""
    if not isinstance(source, (str, os.PathLike)):
        raise InputTypeError(
            f"expected a path or PDDL text, not {type(source).__name__}"
        )
    if _is_text(source):
        assert isinstance(source, str)
        return _encodable(source, error), None
    path = Path(source)
    return _decode(path.read_bytes(), str(path), error), str(path)


def plan(
    domain: str | os.PathLike[str],
    problem: str | os.PathLike[str],
    *,
    search: Search = "portfolio",
    heuristic: Heuristic | None = None,
    timeout: float | None = None,
) -> Plan:
    """Finds a plan for ``problem`` in ``domain`` (each a path or PDDL text: text when it
    starts with ``(`` or ``;`` and names no file).

    ``search`` is ``"portfolio"`` (the default: ``"ff"`` and ``"bfs"`` raced on two
    threads, the one needing less work wins; the same plan every run), ``"ff"``
    (hill-climbing along the goal agenda, then on the whole goal, then best-first if it gets
    stuck: complete), ``"ehc"`` (hill-climbing on the whole goal only), ``"gbfs"``
    (best-first only), ``"bfs"`` (blind breadth-first: a shortest plan,
    fast where few states are reachable, up to 4 GiB of them) or ``"optimal"`` (A*: a
    shortest plan, affordable on small tasks only). ``heuristic`` is ``"ff"`` (relaxed plans,
    with helpful actions; the default) or ``"add"``, and for optimal search one that never
    overestimates: ``"lmcut"`` (its default) or ``"max"``. ``timeout`` is in seconds for the
    whole call (``None`` or infinity: no limit; negative or NaN: :class:`InputError`).

    Raises :class:`nsil.errors.PddlError` (file, line, column, reason) for bad PDDL,
    :class:`nsil.errors.Unsolvable` (with the reason) when there is no plan,
    :class:`nsil.errors.PlanningTimeout` when the limit passes, and
    :class:`nsil.errors.SearchFailed` when ``search="ehc"`` gives up.
    """
    for name, value in (("search", search), ("heuristic", heuristic)):
        if not isinstance(value, str) and not (name == "heuristic" and value is None):
            raise InputTypeError(f"{name} must be a str, not {type(value).__name__}")
    d_text, d_path = _read(domain)
    p_text, p_path = _read(problem)
    r = _core.plan(d_text, p_text, d_path, p_path, search, heuristic, timeout)
    return Plan(
        actions=tuple(Action(name, tuple(args)) for name, args in r.steps),
        search=r.search,
        expanded=r.expanded,
        evaluated=r.evaluated,
        generated=r.generated,
        facts=r.facts,
        operators=r.operators,
        ground_seconds=r.ground_seconds,
        search_seconds=r.search_seconds,
    )


def shortest_plan(domain: str, problem: str, optimal_seconds: float) -> Plan:
    """A shortest plan if optimal search finds one within ``optimal_seconds`` (0: do not
    try), else the default search's: what an executor acts, since every extra step of a plan is
    another chance for a skill to miss. Raises :class:`nsil.errors.Unsolvable` like
    :func:`plan`."""
    from nsil.errors import PlanningTimeout

    if optimal_seconds > 0:
        try:
            return plan(domain, problem, search="optimal", timeout=optimal_seconds)
        except PlanningTimeout:
            pass
    return plan(domain, problem)


def validate(
    domain: str | os.PathLike[str],
    problem: str | os.PathLike[str],
    plan: Plan | Iterable[Action | str] | str | os.PathLike[str],
) -> int:
    """Checks that ``plan`` solves ``problem``: every step applicable in turn and the goal
    reached. ``plan`` is a :class:`Plan`, a sequence of steps (:class:`Action` or
    ``"(move a b)"`` strings), IPC plan text (text by the rule for PDDL, or an empty
    string), or a plan file; ``domain`` and ``problem`` are paths or PDDL text. Every step
    of the text is read. Returns the plan length; raises :class:`nsil.errors.InvalidPlan`
    naming the failing step and why, and :class:`nsil.errors.InputError` (file, line,
    column) for plan text that is not a sequence of ``(action obj ...)`` steps."""
    d_text, d_path = _read(domain)
    p_text, p_path = _read(problem)
    plan_path: str | None = None
    if isinstance(plan, str) and not plan.strip():
        text = plan
    elif isinstance(plan, (str, os.PathLike)):
        text, plan_path = _read(plan, InputError)
    else:
        text = "\n".join(_step_text(a) for a in _steps(plan))
    return _core.validate(d_text, p_text, text, d_path, p_path, plan_path)


def _steps(plan: object) -> Iterable[object]:
    """The steps of a plan given as a sequence (not bytes: those are neither text nor steps)."""
    if isinstance(plan, (bytes, bytearray)) or not isinstance(plan, Iterable):
        raise InputTypeError(
            "plan must be a Plan, a sequence of steps, plan text or a path, "
            f"not {type(plan).__name__}"
        )
    return plan


def _step_text(step: object) -> str:
    """One step as plan text: an :class:`Action`, or a ``"(move a b)"`` string."""
    if isinstance(step, (Action, str)):
        return str(step)
    raise InputTypeError(f"a plan step must be an Action or a str, not {type(step).__name__}")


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
    ``timeout`` (seconds, for the whole call) passes. ``domain`` and ``problem`` are read as
    :func:`plan` reads them.
    """
    if isinstance(max_states, bool) or not isinstance(max_states, int):
        raise InputTypeError(f"max_states must be an int, not {type(max_states).__name__}")
    if not 1 <= max_states <= 2**63 - 1:
        raise InputError(f"max_states must be between 1 and 2**63 - 1, not {max_states}")
    d_text, d_path = _read(domain)
    p_text, p_path = _read(problem)
    return Graph._wrap(_core.state_graph(d_text, p_text, max_states, d_path, p_path, timeout))
