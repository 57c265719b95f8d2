"""The one progress bar of the ``nsil`` commands (rich, imported when a bar is made): what
runs, a bar with done/total when the total is known, the rate, the elapsed and remaining
time, and a short detail. Each task's ``rate`` and ``info`` fields fill the last columns."""

from __future__ import annotations

from typing import Any

__all__ = ["progress_bar", "training_line"]

EVERY = 1000
"""Iterations between two of :func:`training_line`'s lines."""


def progress_bar(total: int | None) -> Any:
    """A ``rich.progress.Progress`` (not started): add tasks with ``rate=""`` and
    ``info=""``, then ``start()`` it once the inputs have been checked, so that a refusal's
    one line is not printed under a bar."""
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    columns: list[Any] = [TextColumn("[bold]{task.description}")]
    if total is not None:
        columns += [BarColumn(), MofNCompleteColumn()]
    columns += [TextColumn("{task.fields[rate]}"), TimeElapsedColumn()]
    if total is not None:
        columns.append(TimeRemainingColumn())
    columns.append(TextColumn("{task.fields[info]}"))
    return Progress(*columns, transient=False)


def training_line(ev: dict[str, Any]) -> str | None:
    """One line for a training event of a long run written to a log (the comparison grid):
    what trains, its iteration, rate and time left, every :data:`EVERY` iterations and at
    the last; ``None`` for the events in between."""
    it, of = ev.get("iteration", 0), ev.get("of")
    if it % EVERY and it != of:
        return None
    line = f"{ev.get('what', 'training')}: iteration {it}" + (f"/{of}" if of else "")
    seconds = ev.get("seconds")
    if seconds and it:
        rate = it / seconds
        line += f", {rate:.1f} it/s"
        if of:
            line += f", ETA {(of - it) / rate / 60:.1f} min"
    return line
