"""The comparison grid (nsil.comparison, ``nsil evaluate --method``): N-S and a baseline
trained and evaluated on the same held-out tasks, on tiny real data (2 cubes, 1
demonstration, a few iterations); finished cells are kept, another grid's folder refused;
two local workers and a local Ray cluster (a worker killed on the way) give the same
results."""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest
import torch

from nsil.cli import main
from nsil.comparison import Grid, cell_folder, plot, rows, run_grid
from nsil.errors import InputError
from nsil.evaluate import Evaluation

GRID = Grid("stack", 4242, ("ns", "il"), (1,), 1, 1, "tower", {"cubes": 2}, 5, iterations=5,
            rotations=0)


@pytest.mark.slow
def test_a_grid_trains_and_evaluates_each_method_on_the_same_tasks(tmp_path: Path) -> None:
    torch.set_num_threads(1)
    heard: list[dict[str, object]] = []
    table = run_grid(GRID, tmp_path, heard.append)
    assert [(r["method"], r["demos"], r["of"]) for r in table] == [("ns", 1, 1), ("il", 1, 1)]
    ns, il = (Evaluation.load(cell_folder(tmp_path, m, 1, 1) / "evaluation")
              for m in ("ns", "il"))
    # One task, one layout, one noise seed for both: a like-for-like comparison.
    assert [(e.kind, e.start, e.goal, e.layout_seed, e.noise_seed) for e in ns.episodes] == [
        (e.kind, e.start, e.goal, e.layout_seed, e.noise_seed) for e in il.episodes]
    assert il.episodes[0].advancement is not None
    # N-S's advancement: how much of its first plan it did before anything missed.
    first = ns.episodes[0]
    assert first.advancement is not None and 0.0 <= first.advancement <= 1.0
    assert (first.advancement == 1.0) >= first.success
    assert all(r["advancement"] is not None for r in table)
    cells = [h for h in heard if h["event"] == "cell"]
    assert [(c["method"], c["state"]) for c in cells] == [
        ("ns", "start"), ("ns", "done"), ("il", "start"), ("il", "done")]
    # Each training reports on its policies as it goes (the CLI prints a line per 1000
    # iterations), named for what trains.
    trains = [h for h in heard if h["event"] == "train"]
    assert {h["method"] for h in trains} == {"ns", "il"}
    assert {h["what"] for h in trains if h["method"] == "il"} == {"whole-task policy"}
    assert all(str(h["what"]).startswith("MOVE step") for h in trains if h["method"] == "ns")
    cell = json.loads((cell_folder(tmp_path, "il", 1, 1) / "cell.json").read_text())
    assert cell["training_s"] > 0 and len(cell["seeds"]) == 3
    assert plot(table, "stack").startswith(b"\x89PNG")
    # Started again, the finished cells are kept (nothing retrained or re-evaluated).
    before = (cell_folder(tmp_path, "ns", 1, 1) / "evaluation" / "results.json").stat().st_mtime
    heard.clear()
    t0 = time.monotonic()
    assert run_grid(GRID, tmp_path, heard.append) == table == rows(tmp_path, GRID)
    assert not heard and time.monotonic() - t0 < 120
    assert (cell_folder(tmp_path, "ns", 1, 1) / "evaluation" / "results.json").stat(
        ).st_mtime == before
    # Two cells at once, each in its own process: the same results as one after another.
    par = tmp_path / "two-workers"
    def timeless(t: list[dict[str, object]]) -> list[dict[str, object]]:
        return [{k: v for k, v in r.items() if k != "hours"} for r in t]

    assert timeless(run_grid(GRID, par, workers=2)) == timeless(table)
    for m in ("ns", "il"):
        one, two = (Evaluation.load(cell_folder(root, m, 1, 1) / "evaluation").episodes
                    for root in (tmp_path, par))
        assert [(e.success, e.positions, e.operators, e.advancement) for e in one] == [
            (e.success, e.positions, e.operators, e.advancement) for e in two]
    with pytest.raises(InputError, match="another comparison"):
        run_grid(Grid("stack", 4243, ("il",), (1,), 1, 1, "tower", {"cubes": 2}), tmp_path)
    _on_ray(tmp_path, table)


def test_a_training_line_every_thousand_iterations_with_its_rate() -> None:
    from nsil.cli.progress import training_line

    ev = {"what": "MOVE step 2", "iteration": 2000, "of": 5000, "seconds": 100.0}
    assert training_line(ev) == "MOVE step 2: iteration 2000/5000, 20.0 it/s, ETA 2.5 min"
    assert training_line({**ev, "iteration": 1990}) is None
    assert training_line({**ev, "iteration": 5000, "seconds": 250.0}) == (
        "MOVE step 2: iteration 5000/5000, 20.0 it/s, ETA 0.0 min")
    # H-IL's high level reports no total and no clock.
    assert training_line({"what": "high level", "iteration": 1000}) == (
        "high level: iteration 1000")


def test_a_grid_that_cannot_run_is_refused_first(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(InputError, match="methods are ns, il, hil, hil-dense"):
        Grid("stack", 1, ("rl",)).check()
    with pytest.raises(InputError, match="one of the training seeds"):
        Grid("stack", 0).check()  # the train seed itself
    base = ["evaluate", "stack", "--seed", "99", "-o", str(tmp_path / "out")]
    assert main([*base, "--method", "il", "--skills", "s"]) == 2
    assert "leave out --skills" in capsys.readouterr().err
    assert main([*base]) == 2
    assert "--domain, --graph, --skills needed" in capsys.readouterr().err
    assert main([*base, "--method", "il", "--demos", "5,x"]) == 2
    assert "counts separated by commas" in capsys.readouterr().err
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("keep")
    assert main(["evaluate", "stack", "--seed", "99", "-o", str(tmp_path / "mine"),
                 "--method", "il"]) == 2
    assert "not a comparison folder" in capsys.readouterr().err
    assert (tmp_path / "mine" / "notes.txt").read_text() == "keep"


def _on_ray(tmp_path: Path, local: list[dict[str, object]]) -> None:
    """A local Ray cluster (the one a plain ``--ray`` starts) runs the tiny grid's two
    cells; the first cell's worker process is killed once while it works. Ray runs the cell
    again, it goes on from its folder, and every result equals the local run's (under
    ``tmp_path``)."""
    import threading

    import psutil
    import ray

    killed: list[int] = []
    stop = threading.Event()

    def kill_one_worker() -> None:
        while not stop.is_set() and not killed:
            begun = (tmp_path / "ray" / "ns" / "demos-1" / "training-1").exists()
            for p in psutil.process_iter(["cmdline"]):
                if begun and any("ray::_cell_task" in c for c in p.info["cmdline"] or []):
                    p.kill()
                    killed.append(p.pid)
                    break
            time.sleep(0.2)

    killer = threading.Thread(target=kill_one_worker)
    killer.start()
    heard: list[dict[str, object]] = []
    try:
        table = run_grid(GRID, tmp_path / "ray", heard.append, ray="local")
    finally:
        stop.set()
        killer.join()
    assert killed, "no Ray worker was seen running a cell"
    assert not ray.is_initialized()  # the run's own cluster is shut down
    assert [{k: v for k, v in r.items() if k != "hours"} for r in table] == [
        {k: v for k, v in r.items() if k != "hours"} for r in local]
    for m in ("ns", "il"):
        one, two = (Evaluation.load(cell_folder(root, m, 1, 1) / "evaluation").episodes
                    for root in (tmp_path, tmp_path / "ray"))
        assert [(e.success, e.positions, e.operators, e.advancement) for e in one] == [
            (e.success, e.positions, e.operators, e.advancement) for e in two]
    states = sorted((str(h["method"]), str(h["state"])) for h in heard if h["event"] == "cell")
    assert states == [("il", "done"), ("il", "queued"), ("ns", "done"), ("ns", "queued")]
    with pytest.raises(InputError, match="do not go together"):
        run_grid(GRID, tmp_path / "ray", ray="local", workers=2)
