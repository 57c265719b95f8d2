"""The held-out evaluation protocol (nsil.evaluate, ``nsil evaluate``) on tiny real data:
Hanoi with 2 disks, its state graph, and a MOVE that holds still until its step limit (so
every operator it runs misses, at step 1), or the scripted demonstrator for known outcomes."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch

import nsil
import nsil.execution.graph_executor
from nsil.asp.model import LearnedDomain
from nsil.cli import main
from nsil.envs import make
from nsil.envs.base import Config
from nsil.errors import CheckpointError, InputError, OutputError
from nsil.evaluate import (
    JOURNAL,
    Evaluation,
    Seeds,
    check_output,
    combine,
    evaluate,
    recorded_seeds,
    wilson,
)
from nsil.explore.symbolic import model_graph
from nsil.graph import Graph
from nsil.skills.library import SkillLibrary
from test_executor_replan import HOLD, Scripted, still_library

OPTIONS = {"disks": 2, "pegs": 3}
SEED = 11
"""The evaluation seed of these tests (the still MOVE's termination was made with seed 0)."""


def limited_library(learned: LearnedDomain, env: Any) -> SkillLibrary:
    """A MOVE of one still step that its step limit ends after ``HOLD`` control steps."""
    lib = still_library(learned, env)
    stop = lib.skills["MOVE"].steps[0].stop
    stop.duration, stop.limit = HOLD + 50, HOLD + 1
    return lib


Parts = tuple[Graph, LearnedDomain, SkillLibrary, dict[Config, str]]


@pytest.fixture(scope="module")
def parts() -> Parts:
    """The state graph, its learned domain, the limited still MOVE and each state's node
    (the scene made for them is closed: every evaluation makes its own)."""
    torch.set_num_threads(1)
    env = make("hanoi", seed=0, **OPTIONS)
    try:
        graph, names = model_graph(env)
        learned = nsil.learn_domain(graph, timeout=120)
        return graph, learned, limited_library(learned, env), names
    finally:
        env.close()


@pytest.fixture(scope="module")
def run(parts: Parts) -> Evaluation:
    """Two episodes of each task kind."""
    graph, learned, lib, _ = parts
    return evaluate(
        "hanoi", learned, lib, graph, episodes=2, seed=SEED, tasks="both", env_options=OPTIONS
    )


# --- Wilson intervals ----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("k", "n", "low", "high"),
    [
        (29, 30, 0.833, 0.994),
        (15, 30, 0.332, 0.668),
        (162, 163, 0.966, 0.999),
        (0, 10, 0.0, 0.278),
        (10, 10, 0.722, 1.0),
        (1, 1, 0.207, 1.0),
    ],
)
def test_wilson_known_values(k: int, n: int, low: float, high: float) -> None:
    lo, hi = wilson(k, n)
    assert (round(lo, 3), round(hi, 3)) == (low, high)
    # Mirrored: k failures bound as n - k successes do, from the other side.
    mlo, mhi = wilson(n - k, n)
    assert math.isclose(lo, 1 - mhi, abs_tol=1e-12) and math.isclose(hi, 1 - mlo, abs_tol=1e-12)


def test_wilson_edges_are_exact_and_bad_counts_refused() -> None:
    assert wilson(0, 30)[0] == 0.0 and wilson(30, 30)[1] == 1.0
    assert wilson(29, 30, z=2.576)[0] < wilson(29, 30)[0]  # 99 % is wider
    for k, n in ((0, 0), (3, 2), (-1, 5)):
        with pytest.raises(InputError):
            wilson(k, n)
    with pytest.raises(TypeError):
        wilson(1.0, 2)  # type: ignore[arg-type]


# --- seeds ---------------------------------------------------------------------------------


def test_seed_streams_are_spawned_distinct_and_repeatable() -> None:
    s = Seeds.derive(SEED)
    assert s == Seeds.derive(SEED) and s.evaluation == SEED
    children = np.random.SeedSequence(SEED).spawn(3)
    assert [s.layout, s.task, s.noise] == [
        int(c.generate_state(1, np.uint32)[0]) for c in children
    ]
    streams = {s.layout, s.task, s.noise}
    assert len(streams) == 3 and not streams & {SEED, 0}  # 0: the trainings' default seed
    other = Seeds.derive(SEED + 1)
    assert not streams & {other.layout, other.task, other.noise}
    # Per episode: one seed per stream and episode, all different.
    per = [s.episode(k, i) for k in ("layout", "noise") for i in range(5)]
    assert len(set(per)) == 10 and per[0] == Seeds.derive(SEED).episode("layout", 0)
    with pytest.raises(InputError):
        s.episode("weather", 0)


def test_an_evaluation_seed_the_training_used_is_refused(
    parts: Parts, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    graph, learned, lib, _ = parts
    recorded = SkillLibrary(lib.skills, lib.actions, {"policy": 3, "termination": 4,
                                                         "demonstrations": [99, 7]})
    recorded.save(tmp_path / "skills")
    back = SkillLibrary.load(tmp_path / "skills")
    assert back.training_seeds == recorded.training_seeds
    # The still step's termination was fitted with seed 0: its checkpoint says so.
    assert recorded_seeds(back) == {"policy": [3], "termination": [0, 4],
                                    "demonstrations": [7, 99]}

    def no_scene(*args: Any, **kwargs: Any) -> None:
        raise AssertionError("the scene was loaded before the seed was checked")

    monkeypatch.setattr(nsil.envs, "make", no_scene)
    for seed, what in ((3, "policy training"), (4, "termination training"),
                       (0, "termination training"), (7, "demonstration")):
        with pytest.raises(InputError, match=f"evaluation seed {seed} is a {what} seed"):
            evaluate("hanoi", learned, back, graph, episodes=1, seed=seed, env_options=OPTIONS)
    # A library saved before training_seeds existed loads with None.
    index = tmp_path / "skills" / "skills.json"
    meta = json.loads(index.read_text())
    meta["training_seeds"] = {"policy": "3"}
    index.write_text(json.dumps(meta))
    with pytest.raises(CheckpointError, match=r"training_seeds\.policy must be an integer"):
        SkillLibrary.load(tmp_path / "skills")
    del meta["training_seeds"]
    index.write_text(json.dumps(meta))
    assert SkillLibrary.load(tmp_path / "skills").training_seeds is None


def test_bad_arguments_are_refused_before_the_scene_loads(
    parts: Parts, monkeypatch: pytest.MonkeyPatch
) -> None:
    graph, learned, lib, _ = parts
    monkeypatch.setattr(nsil.envs, "make", lambda *a, **k: pytest.fail("scene loaded"))
    cases: list[tuple[dict[str, Any], str]] = [
        ({"episodes": 0}, "episodes must be"),
        ({"tasks": "long"}, "tasks must be one of"),
        ({"env_options": {"seed": 3}}, "the evaluation seed sets"),
        ({"env_options": {"peg_jitter": 0.5}}, "peg_jitter"),
        ({"max_plans": 0}, "max_plans"),
    ]
    for change, needle in cases:
        kw: dict[str, Any] = {"episodes": 1, "seed": SEED, "env_options": OPTIONS} | change
        with pytest.raises(InputError, match=needle):
            evaluate("hanoi", learned, lib, graph, **kw)
    with pytest.raises(InputError, match="tower tasks exist for hanoi and stack"):
        evaluate("kitchen", learned, lib, graph, episodes=1, seed=SEED, tasks="tower")


def test_random_tasks_lead_somewhere_the_graph_goes() -> None:
    """A start is a state with a way out, its goal one the edges reach from it (stacking
    cannot be undone, so not every pair is a task)."""
    from nsil.evaluate import _tasks, detected_states

    g = Graph()
    for n in "abcd":
        g.add_node(n, detected=[["on", f"cube-{n}", "table"]])
    g.add_edge("a", "b", "MOVE")
    g.add_edge("b", "c", "MOVE")
    rng = np.random.default_rng(0)
    drawn = _tasks(["random"], 60, g, detected_states(g), None, rng)
    assert {(s, t) for _, s, t in drawn} == {("a", "b"), ("a", "c"), ("b", "c")}
    again = _tasks(["random"], 60, g, detected_states(g), None, np.random.default_rng(0))
    assert again == drawn
    g.add_node("e")
    with pytest.raises(InputError, match="node e has no 'detected'"):
        detected_states(g)


# --- evaluating ----------------------------------------------------------------------------


def test_counts_causes_and_tasks_are_consistent(run: Evaluation, parts: Parts) -> None:
    graph, _, _, names = parts
    eps = run.episodes
    assert [e.kind for e in eps] == ["tower", "random", "tower", "random"]
    tower = (names[Config.of([("on", "disk1", "disk2"), ("on", "disk2", "peg1")])],
             names[Config.of([("on", "disk1", "disk2"), ("on", "disk2", "peg3")])])
    assert all((e.start, e.goal) == tower for e in eps if e.kind == "tower")
    for e in eps:
        assert e.start != e.goal and e.start in graph and e.goal in graph
    # The still MOVE misses every operator: each of the 4 plans ran one operator, limited.
    assert run.solved() == (0, 4) and run.solved("tower") == (0, 2)
    assert [e.plans for e in eps] == [4] * 4 and [len(e.operators) for e in eps] == [4] * 4
    assert run.moves() == (0, 16)
    for e in eps:
        assert not e.success and e.reason == "no success within 4 plans"
        assert e.cause is not None and (e.cause.operator, e.cause.step) == ("MOVE", 1)
        for op in e.operators:
            assert (op["steps"], op["limited"], op["success"]) == ([HOLD], [True], False)
            assert op["reached"] == e.start and op["detected"] == [
                str(Config.of(graph.node_attrs(e.start)["detected"]))
            ]
    assert run.causes() == {"MOVE step 1": 4}
    # The recorded seeds are the derivation's; each episode had its own layout.
    s = Seeds.derive(SEED)
    assert run.seeds == s
    assert [e.layout_seed for e in eps] == [s.episode("layout", i) for i in range(4)]
    assert [e.noise_seed for e in eps] == [s.episode("noise", i) for i in range(4)]
    assert eps[0].positions["peg2"] != eps[2].positions["peg2"]
    # The summary rows say the same, with Wilson intervals.
    rows = {r["what"]: r for r in run.rows()}
    assert list(rows) == ["tower", "random", "tasks", "moves"]
    assert (rows["tasks"]["solved"], rows["tasks"]["of"]) == (0, 4)
    assert rows["moves"]["interval"] == list(wilson(0, 16))
    doc = json.loads(json.dumps(run.to_json()))
    assert doc["format"] == "nsil-evaluation" and doc["env_options"]["peg_jitter"] == 0.05
    assert doc["seeds"] == {"evaluation": SEED, "layout": s.layout, "task": s.task,
                            "noise": s.noise}
    assert doc["failure_causes"] == {"MOVE step 1": 4} and len(doc["episodes"]) == 4


def test_known_outcomes_are_counted(parts: Parts, monkeypatch: pytest.MonkeyPatch) -> None:
    """The second operator run misses (the still step), every other one is the scripted
    demonstrator's: with one plan per task, the first tower fails there, the second is built."""
    graph, learned, lib, _ = parts

    def scripted(*args: Any, **kwargs: Any) -> Scripted:
        return Scripted(*args, misses=["scripted", "still"], **kwargs)

    monkeypatch.setattr(nsil.execution.graph_executor, "Executor", scripted)
    heard: list[dict[str, Any]] = []
    ev = evaluate("hanoi", learned, lib, graph, episodes=2, seed=SEED + 1, tasks="tower",
                  env_options=OPTIONS, max_plans=1, progress=heard.append)
    first, second = ev.episodes
    assert [op["success"] for op in first.operators] == [True, False]
    assert first.cause is not None and (first.cause.operator, first.cause.step) == ("MOVE", 1)
    assert [op["success"] for op in second.operators] == [True, True, True]
    assert second.success and second.cause is None
    assert second.operators[-1]["reached"] == second.goal
    assert ev.solved() == (1, 2) and ev.moves() == (4, 5) and ev.causes() == {"MOVE step 1": 1}
    assert heard[0] == {"event": "start", "of": 2, "resumed": 0}
    assert [(h["done"], h["of"], h["successes"]) for h in heard[1:]] == [(1, 2, 0), (2, 2, 1)]
    # Two trainings' evaluations in one table: per training and over all episodes.
    rows = {(r["training"], r["what"]): r for r in combine([ev, ev], ["a", "b"]).rows()}
    assert (rows[("all", "tower")]["solved"], rows[("all", "tower")]["of"]) == (2, 4)
    assert rows[("all", "tower")]["interval"] == list(wilson(2, 4))
    assert rows[("all", "moves")]["mean"] == 0.8 and rows[("a", "moves")]["solved"] == 4
    with pytest.raises(InputError):
        combine([ev, ev], ["a", "a"])


def test_a_stopped_evaluation_goes_on_from_its_journal(
    parts: Parts, files: dict[str, str], run: Evaluation, tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    """The journal holds every finished episode; a run started again on a journal of its
    first episodes keeps them and runs the rest as the uninterrupted run did them (each
    episode's layout and noise from its index alone, in a fresh scene)."""
    graph, learned, lib, _ = parts
    journal = tmp_path / "j" / JOURNAL

    def go(seed: int = SEED, episodes: int = 2) -> Evaluation:
        return evaluate("hanoi", learned, lib, graph, episodes=episodes, seed=seed,
                        tasks="both", env_options=OPTIONS, journal=journal, progress=heard.append)

    heard: list[dict[str, Any]] = []
    whole = json.loads(json.dumps(run.to_json()))
    # A run stopped after two of its four episodes (the first marked to show it is kept).
    doc = dict(whole, episodes=[dict(whole["episodes"][0], seconds=-1.0), whole["episodes"][1]])
    journal.parent.mkdir()
    journal.write_text(json.dumps(doc))
    ev = go()
    assert heard[0] == {"event": "start", "of": 4, "resumed": 2}
    assert [h["done"] for h in heard[1:]] == [3, 4] and heard[1]["resumed"] == 2
    assert ev.episodes[0].seconds == -1.0
    same = ("kind", "start", "goal", "layout_seed", "noise_seed", "positions", "success",
            "plans", "reason", "operators", "cause")
    back = json.loads(json.dumps(ev.to_json()))["episodes"]
    assert [{k: e[k] for k in same} for e in back[2:]] == [
        {k: e[k] for k in same} for e in whole["episodes"][2:]
    ]
    assert json.loads(journal.read_text()) == json.loads(json.dumps(ev.to_json()))
    # A journal of another evaluation, of a longer one, or a damaged one is refused.
    for seed, episodes, needle in ((SEED + 3, 2, "its evaluation seeds differ"),
                                   (SEED, 1, "holds 4 episodes, more than this run's 2")):
        with pytest.raises(InputError, match=needle) as err:
            go(seed, episodes)
        assert err.value.path == str(journal)
    other = dict(whole, episodes=[dict(whole["episodes"][0], goal="nowhere")])
    journal.write_text(json.dumps(other))
    with pytest.raises(InputError, match="episode 1 is not this run's episode 1"):
        go()
    journal.write_text('{"format": "nsil-evaluation", "version": 1')
    with pytest.raises(InputError) as err:
        go()
    assert err.value.path == str(journal)
    # The command line: a folder with a journal goes on from it, and drops it when done.
    out = tmp_path / "out"
    out.mkdir()
    (out / JOURNAL).write_text(json.dumps(doc))
    capsys.readouterr()
    assert cli(files, out, "--seed", str(SEED), "--episodes", "2", "--tasks", "both") == 0
    assert "resuming: 2 of 4 episodes done" in capsys.readouterr().out
    assert sorted(p.name for p in out.iterdir()) == ["results.json", "results.png"]
    assert json.loads((out / "results.json").read_text())["episodes"][0]["seconds"] == -1.0
    # Saving into the journal's folder drops it (its episodes are in results.json).
    ev.save(journal.parent)
    assert sorted(p.name for p in journal.parent.iterdir()) == ["results.json", "results.png"]
    # --pictures: each operator's snapshots before and after, named in its episode.
    shown = tmp_path / "shown"
    assert cli(files, shown, "--seed", str(SEED), "--episodes", "1", "--pictures") == 0
    ops = json.loads((shown / "results.json").read_text())["episodes"][0]["operators"]
    assert ops and ops[0]["pictures"] == ["pictures/episode001-op001-start.png",
                                          "pictures/episode001-op001-end.png"]
    assert len(list((shown / "pictures").iterdir())) == 2 * len(ops)
    assert (shown / ops[0]["pictures"][1]).read_bytes().startswith(b"\x89PNG")
    # Saving again drops the pictures no episode names (a longer earlier run's), not others.
    stale = shown / "pictures" / "episode009-op001-start.png"
    stale.write_bytes(b"old")
    Evaluation.load(shown).save(shown)
    assert not stale.exists() and len(list((shown / "pictures").iterdir())) == 2 * len(ops)
    (shown / "pictures" / "notes.txt").write_text("mine")  # not an evaluation's any more
    with pytest.raises(OutputError):
        check_output(shown)


# --- the command line -----------------------------------------------------------------------


@pytest.fixture(scope="module")
def files(parts: Parts, tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    graph, learned, lib, _ = parts
    d = tmp_path_factory.mktemp("eval")
    graph.save(d / "graph.json")
    learned.save(d / "learned")
    lib.save(d / "skills")
    return {"graph": str(d / "graph.json"), "domain": str(d / "learned"),
            "skills": str(d / "skills"), "root": str(d)}


def cli(files: dict[str, str], out: Path, *extra: str) -> int:
    """``nsil evaluate`` on the tiny files; its exit status (argparse's exit included)."""
    try:
        return main(["evaluate", "hanoi", "--domain", files["domain"], "--graph",
                     files["graph"], "--skills", files["skills"], "--set", "disks=2",
                     "-o", str(out), *extra])
    except SystemExit as e:
        return int(e.code or 0)


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        (["--seed", "0", "--episodes", "1"], "evaluation seed 0 is a termination training seed"),
        (["--seed", "5", "--episodes", "0"], "argument --episodes: must be at least 1"),
        (["--episodes", "1"], "--seed"),
        (["--seed", "5", "--set", "peg_jitter=0.5"], "peg_jitter"),
        (["--seed", "5", "--tasks", "long"], "--tasks"),
    ],
)
def test_cli_bad_input_is_one_line_and_writes_nothing(
    files: dict[str, str], tmp_path: Path, capsys: pytest.CaptureFixture[str],
    extra: list[str], needle: str,
) -> None:
    out = tmp_path / "out"
    capsys.readouterr()
    assert cli(files, out, *extra) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("nsil: error: ") and needle in err[0], err
    assert not out.exists()


def test_cli_refuses_a_folder_it_did_not_write(
    files: dict[str, str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "notes.txt").write_text("mine")
    assert cli(files, tmp_path, "--seed", "5") == 2
    assert "is not a results folder of `nsil evaluate`" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]
    assert (tmp_path / "notes.txt").read_text() == "mine"
    with pytest.raises(OutputError):
        Evaluation("hanoi", {}, Seeds.derive(5), {}).save(tmp_path)


def test_cli_writes_results_and_repeats_the_api_run(
    files: dict[str, str], run: Evaluation, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    extra = ["--seed", str(SEED), "--episodes", "1", "--tasks", "both"]
    assert cli(files, out, *extra) == 0  # it ran: exit 0 though nothing was solved
    printed = capsys.readouterr().out
    assert "hanoi: evaluation seed 11" in printed and "MOVE step 1: 2" in printed
    assert sorted(p.name for p in out.iterdir()) == ["results.json", "results.png"]
    assert (out / "results.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    doc = json.loads((out / "results.json").read_text())
    assert [r["what"] for r in doc["summary"]] == ["tower", "random", "tasks", "moves"]
    # The same evaluation seed: the same tasks, layouts and noise seeds as the API's run.
    keys = ("kind", "start", "goal", "layout_seed", "noise_seed", "positions")
    api = json.loads(json.dumps(run.to_json()))["episodes"][:2]
    assert [{k: e[k] for k in keys} for e in doc["episodes"]] == [
        {k: e[k] for k in keys} for e in api
    ]
    # A second run into the folder it wrote replaces it.
    assert cli(files, out, "--seed", "12", "--episodes", "1") == 0
    assert json.loads((out / "results.json").read_text())["seeds"]["evaluation"] == 12


def test_saved_results_load_back_whole_and_damaged_ones_are_refused(
    run: Evaluation, tmp_path: Path
) -> None:
    """What the bench's ``--combine`` reads: trainings evaluated in separate processes."""
    run.save(tmp_path / "a")
    back = Evaluation.load(tmp_path / "a")
    assert back.to_json() == json.loads(json.dumps(run.to_json()))
    assert back.causes() == run.causes() and back.rows() == run.rows()
    assert combine([back, run], ["one", "two"]).rows()[-1]["of"] == 2 * run.moves()[1]
    bad = tmp_path / "bad"
    bad.mkdir()
    with pytest.raises(InputError, match=r"no results\.json"):
        Evaluation.load(bad)
    for text, why in [
        ("{", "JSON|line|column|expect"),
        ('{"format": "other"}', "format"),
        ('{"format": "nsil-evaluation", "version": 9}', "version 9"),
        (json.dumps(run.to_json() | {"seeds": {"evaluation": 1}}), "layout"),
        (json.dumps(run.to_json() | {"episodes": [{"kind": "tower"}]}), "episode|missing"),
    ]:
        (bad / "results.json").write_text(text)
        with pytest.raises(InputError, match=why) as err:
            Evaluation.load(bad)
        assert "results.json" in str(err.value)


def test_advancement_counts_the_first_plans_operators_before_the_first_miss() -> None:
    from nsil.evaluate import advanced

    assert advanced(True, 7, [True, False, True]) == 1.0
    assert advanced(False, 4, [True, True, False, True, True]) == 0.5
    assert advanced(False, 4, [False, True]) == 0.0
    assert advanced(False, 0, []) == 0.0
    assert advanced(False, 2, [True, True, True, False]) == 1.0
