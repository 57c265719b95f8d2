"""The one progress bar of the ``nsil`` commands (rich, imported when a bar is made): what
runs, a bar with done/total when the total is known, the rate, the elapsed and remaining
time, and a short detail. Each task's ``rate`` and ``info`` fields fill the last columns."""

from __future__ import annotations

from typing import Any

__all__ = ["progress_bar"]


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
