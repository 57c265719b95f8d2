"""The comparison grid's cells as Ray tasks (``nsil evaluate --method ... --ray``).

A cell (one method, demonstration count and training) is an independent job: its seeds are
its own and it goes on from whatever an earlier try of it left in its folder (recorded
demonstrations, training checkpoints, the evaluation's journal). So a cell whose worker dies
is simply run again (Ray's ``max_retries``), keeping what the dead try finished, and a cell
run on Ray gives the results it gives locally. Each task asks Ray for one CPU (and
``gpus`` of a GPU) and returns its evaluation's ``results.json`` with its seconds; the
driver writes that file under the grid's folder when it is not there, so results come back
even from a node that does not share the folder's storage (its checkpoints stay there).

Ray is an optional extra (``pip install nsil[ray]``), imported only here.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from nsil.errors import InputError

Cell = tuple[str, int, int]
"""(method, demonstrations, training)."""

RETRIES = 3
"""Times a cell is run again after its worker died (a failure inside the cell is no retry:
it would fail again)."""


def _cell_task(grid: Mapping[str, Any], out: str, method: str, demos: int,
               training: int) -> tuple[float, str]:
    """What a Ray worker runs: the cell, then its results file's text."""
    from nsil.comparison import cell_folder, run_cell

    seconds = run_cell(grid, out, method, demos, training)
    path = cell_folder(Path(out), method, demos, training) / "evaluation" / "results.json"
    return seconds, path.read_text()


def run_on_ray(
    address: str,
    grid: Mapping[str, Any],
    out: Path,
    cells: Sequence[Cell],
    tell: Callable[..., None],
    gpus: float = 0.0,
) -> None:
    """Runs ``cells`` of ``grid`` (:class:`~nsil.comparison.Grid`'s fields) under ``out`` as
    Ray tasks on the cluster at ``address`` (``"local"``: one started on this machine for
    the run, with as many CPUs as it has; else an address ``ray.init`` takes, e.g.
    ``"auto"`` or ``"ray://head:10001"``); ``tell(cell, state, **more)`` hears
    ``"queued"`` as each is submitted and ``"done"`` as each result comes back."""
    try:
        import ray
    except ImportError:
        raise InputError("--ray needs Ray: pip install 'nsil[ray]'") from None
    from nsil._atomic import write_text
    from nsil.comparison import cell_folder

    if gpus < 0:
        raise InputError(f"gpus per cell must be 0 or more, not {gpus}")
    started = not ray.is_initialized()
    if started:
        # "local" starts a new cluster even where one runs (Ray's own meaning of it).
        ray.init(address=address, include_dashboard=False, log_to_driver=False,
                 configure_logging=False)
    try:
        task = ray.remote(num_cpus=1, num_gpus=gpus, max_retries=RETRIES)(_cell_task)
        pending = {}
        for cell in cells:
            tell(cell, "queued")
            pending[task.remote(dict(grid), str(out), *cell)] = cell
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            for ref in ready:
                cell = pending.pop(ref)
                seconds, text = ray.get(ref)
                json.loads(text)  # a whole file, not a torn one
                path = cell_folder(out, *cell) / "evaluation" / "results.json"
                if not path.exists():
                    write_text(path, text)
                tell(cell, "done", seconds=seconds)
    finally:
        if started:
            ray.shutdown()
