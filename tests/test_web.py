"""The page's server (issue 23): matching answered through its API builds the graph the
detector would, resumes from its journal, takes answers back; the outputs views; and what it
refuses (other hosts, no token, cross-site writes, paths from the browser)."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient

from nsil.datasets import Dataset
from nsil.envs.base import Config
from nsil.errors import OutputError
from nsil.explore import DetectorMatcher, graph_from_dataset
from nsil.web.app import create_app
from nsil.web.matching import Journal, MatchingSession, PageMatcher, build_with_page
from nsil.web.person import Person, detector_truth, transitions
from nsil.web.server import start

DATA = Path(__file__).parent / "data"
TINY = DATA / "hanoi-2x3-moves.zarr"
"""Three recorded Hanoi 2x3 moves (``nsil demos hanoi --set disks=2 -n 3 --prelude 0
--seed 4``): six snapshots."""
ROBOT = Path(__file__).parents[1] / "python" / "nsil" / "data" / "hanoi-3x3-robot"
POST = {"X-Nsil": "1"}


def truth() -> dict[str, Config]:
    """What the detector read in each of the tiny dataset's pictures (by picture key)."""
    return detector_truth(Dataset(TINY))


def run_build(session: MatchingSession) -> tuple[threading.Thread, dict[str, Any]]:
    got: dict[str, Any] = {}

    def work() -> None:
        try:
            got["ex"] = build_with_page(session, lambda: graph_from_dataset(
                Dataset(TINY), PageMatcher(session)))
            session.finish("built")
        except BaseException as e:  # reported by the test
            got["error"] = e

    t = threading.Thread(target=work, daemon=True)
    t.start()
    return t, got


@pytest.fixture
def client_for(tmp_path: Path) -> Iterator[Callable[..., TestClient]]:
    made: list[TestClient] = []

    def make(session: MatchingSession | None = None, **kw: Any) -> TestClient:
        c = TestClient(create_app(tmp_path, session=session, **kw))
        made.append(c)
        return c

    yield make
    for c in made:
        c.close()


def test_answers_through_the_api_build_the_detectors_graph_and_undo_rebuilds(
    tmp_path: Path, client_for: Callable[..., TestClient]
) -> None:
    expected = graph_from_dataset(Dataset(TINY), DetectorMatcher()).graph
    session = MatchingSession(Journal(tmp_path / "graph-matching.json"), total=6)
    running = start(tmp_path, session=session)
    person = Person(running.url, truth())
    thread, got = run_build(session)
    try:
        # Two answers, then take the second back: the build starts over, asks it again.
        person.answer_until(lambda s: s["answered"] >= 2)
        c = client_for(session)
        assert c.post("/api/matching/undo", headers=POST).status_code == 200
        person.answer_until(lambda s: s["done"] is not None)
        thread.join(10)
    finally:
        running.stop()
    assert "error" not in got, got.get("error")
    built = got["ex"].graph
    assert session.restarts == 1
    assert built.num_nodes == expected.num_nodes and transitions(built) == transitions(expected)
    saved = json.loads((tmp_path / "graph-matching.json").read_text())
    assert saved["format"] == "nsil-matching"
    assert len(saved["answers"]) == person.answered - 1  # all but the one taken back
    assert c.get("/api/matching").json()["seen"] == 6
    # Started again on the same journal, nothing is asked.
    again = MatchingSession(Journal(tmp_path / "graph-matching.json"))
    t2, got2 = run_build(again)
    t2.join(20)
    assert again.asked == 0 and transitions(got2["ex"].graph) == transitions(expected)


def first_question(
    tmp_path: Path, client_for: Callable[..., TestClient]
) -> tuple[MatchingSession, TestClient, threading.Thread, int]:
    """A build on the tiny dataset waiting on its first question, and that question's id."""
    session = MatchingSession(Journal(tmp_path / "m.json"))
    c = client_for(session)
    thread, _ = run_build(session)
    deadline = time.monotonic() + 30
    while c.get("/api/matching").json()["question"] is None and time.monotonic() < deadline:
        time.sleep(0.05)
    return session, c, thread, int(c.get("/api/matching").json()["question"]["id"])


def test_two_tabs_answering_one_question_save_one_answer(
    tmp_path: Path, client_for: Callable[..., TestClient]
) -> None:
    session, c, thread, qid = first_question(tmp_path, client_for)
    codes: list[int] = []
    tabs = [threading.Thread(target=lambda: codes.append(c.post(
        "/api/matching/answer", headers=POST, json={"question": qid, "state": None}).status_code))
        for _ in range(2)]
    for t in tabs:
        t.start()
    for t in tabs:
        t.join()
    assert sorted(codes) == [200, 409]
    assert len(session.journal.answers) == 1
    session.stop()
    thread.join(10)


def test_bad_answers_and_requests_are_refused(
    tmp_path: Path, client_for: Callable[..., TestClient]
) -> None:
    session, c, thread, qid = first_question(tmp_path, client_for)
    bad = [{"question": qid, "state": 99}, {"question": qid, "state": -1},
           {"question": qid, "state": "s0"}, {"question": qid, "extra": 1}, {"state": 0}]
    for body in bad:
        assert c.post("/api/matching/answer", headers=POST, json=body).status_code == 422, body
    assert c.post("/api/matching/answer", headers=POST,
                  json={"question": qid + 7, "state": None}).status_code == 409
    # A write without the X-Nsil header (what a form on another site would send).
    r = c.post("/api/matching/answer", json={"question": qid, "state": None})
    assert r.status_code == 403
    assert c.get("/api/matching/picture", params={"which": "../x"}).status_code == 422
    stale = {"which": "question", "question": qid + 1}  # a picture of another question
    assert c.get("/api/matching/picture", params=stale).status_code == 409
    assert c.get("/api/matching/picture", params={"which": "question",
                                                  "question": qid}).status_code == 200
    assert session.journal.answers == []
    session.stop()
    thread.join(10)
    # Other hosts and a missing token.
    guarded = client_for(None, token="s3cret", hosts=["testserver"])
    assert guarded.get("/api/outputs").status_code == 401
    assert guarded.get("/api/outputs", params={"token": "wrong"}).status_code == 401
    assert guarded.get("/", params={"token": "s3cret"}).status_code == 200
    assert guarded.get("/api/outputs").status_code == 200  # the cookie the first load set
    other = client_for(None, hosts=["127.0.0.1:8765"])
    assert other.get("/api/outputs").status_code == 421
    # A foreign file where the journal goes is not overwritten.
    (tmp_path / "notes.json").write_text("{}")
    with pytest.raises(OutputError):
        Journal(tmp_path / "notes.json")


def test_outputs_are_shown_and_paths_from_the_browser_are_not_followed(
    tmp_path: Path, client_for: Callable[..., TestClient]
) -> None:
    project = tmp_path / "project"
    shutil.copytree(ROBOT, project / "robot", ignore=shutil.ignore_patterns("skills", "*.pt"))
    (project / "learned").mkdir()
    shutil.copy(DATA / "hanoi-3x3-arbitrary-learned.json", project / "learned" / "learned.json")
    (project / "learned" / "domain.pddl").write_text("(define (domain learned))\n")
    secret = tmp_path / "secret.png"
    secret.write_bytes(b"\x89PNG not yours")
    g = json.loads((project / "robot" / "graph.json").read_text())
    g["nodes"][0]["attrs"]["snapshot"] = "../../secret.png"
    (project / "robot" / "graph.json").write_text(json.dumps(g))
    (project / "link.json").symlink_to(secret)
    c = TestClient(create_app(project))
    listed = {o["id"]: o["kind"] for o in c.get("/api/outputs").json()["outputs"]}
    assert listed == {"robot/graph.json": "graph", "robot/measured.json": "evaluation",
                      "learned/learned.json": "domain"}
    body = c.get("/api/graph", params={"id": "robot/graph.json"}).json()
    assert len(body["nodes"]) == 27 and len(body["edges"]) == 78
    assert c.get("/api/graph/picture", params={"id": "robot/graph.json",
                                               "node": "s0"}).status_code == 403
    for bad in ("../secret.png", "/etc/passwd", "robot/../../secret.png", "link.json"):
        assert c.get("/api/graph", params={"id": bad}).status_code == 404, bad
    dom = c.get("/api/domain", params={"id": "learned/learned.json"}).json()
    assert dom["pddl"].startswith("(define") and dom["instances"][0]["valuations"]
    ep = c.get("/api/episodes", params={"id": "robot/measured.json"}).json()
    assert len(ep["tasks"]) == 60 and all(t["operators"] for t in ep["tasks"])
    assert {r["what"] for r in ep["summary"]} >= {"tower", "random"}
    # Files beside an output that link out of the project are neither read nor served.
    (project / "learned" / "domain.pddl").unlink()
    (project / "learned" / "domain.pddl").symlink_to(secret)
    assert c.get("/api/domain", params={"id": "learned/learned.json"}).json()["pddl"] is None
    (project / "robot" / "results.png").symlink_to(secret)
    assert c.get("/api/episodes", params={"id": "robot/measured.json"}).json()["plot"] is False
    assert c.get("/api/episodes/plot", params={"id": "robot/measured.json"}).status_code == 403
    assert c.get("/").headers["content-type"].startswith("text/html")
    assert "page.js" in c.get("/").text
    assert c.get("/static/page.js").status_code == 200
    c.close()


@pytest.mark.slow
def test_cli_explores_a_dataset_through_the_page(tmp_path: Path) -> None:
    """``nsil explore --from-dataset X --matcher page``: answered over HTTP, it writes the
    detector's graph; run again, it asks nothing and writes it again."""
    expected = transitions(graph_from_dataset(Dataset(TINY), DetectorMatcher()).graph)
    out = tmp_path / "graph.json"
    for run in range(2):
        cmd = [sys.executable, "-m", "nsil", "explore", "--from-dataset", str(TINY),
               "--matcher", "page", "--port", "0", "-o", str(out)]
        p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        assert p.stdout is not None
        line = p.stdout.readline()
        url = re.search(r"http://\S+/", line)
        assert url, line
        person = Person(url.group(0), truth())
        person.answer_until()  # until it is done or has stopped serving
        rest = p.communicate(timeout=60)[0]
        assert p.returncode == 0, line + rest
        assert (person.answered > 0) == (run == 0)
    from nsil.graph import Graph

    assert transitions(Graph.load(out)) == expected
    assert json.loads(out.with_name("graph-matching.json").read_text())["answers"]


def test_nsil_serve_prints_its_address_and_a_token_where_not_local(tmp_path: Path) -> None:
    """``nsil serve``: local by default with no token; bound to every address, it prints a
    token and refuses requests without it; Ctrl-C stops it cleanly."""
    import signal
    import urllib.error
    import urllib.request

    (tmp_path / "g.json").write_text((ROBOT / "graph.json").read_text())
    for host in ("127.0.0.1", "0.0.0.0"):
        p = subprocess.Popen([sys.executable, "-m", "nsil", "serve", str(tmp_path), "--port", "0",
                              "--host", host], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True)
        try:
            assert p.stdout is not None
            line = p.stdout.readline()
            url = re.search(r"(http://\S+?:\d+/)(\?token=\S+)?", line)
            assert url, line
            base = url.group(1).replace("0.0.0.0", "127.0.0.1")
            assert (url.group(2) is None) == (host == "127.0.0.1"), line
            if url.group(2):
                with pytest.raises(urllib.error.HTTPError) as refused:
                    urllib.request.urlopen(base + "api/outputs", timeout=10)
                assert refused.value.code == 401
                query = url.group(2).replace("?", "&")
            else:
                query = ""
            with urllib.request.urlopen(base + "api/outputs?x=1" + query, timeout=10) as r:
                listed = json.loads(r.read())
            assert listed["outputs"] == [{"id": "g.json", "kind": "graph"}]
        finally:
            p.send_signal(signal.SIGINT)
            _, err = p.communicate(timeout=20)
        assert p.returncode == 130, err  # interrupted, as every command reports it
        assert "Traceback" not in err


def test_a_port_in_use_is_one_line(tmp_path: Path) -> None:
    """A taken port or an address of no machine: one line naming it, exit status 2."""
    import socket

    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        for host, why in (("127.0.0.1", "in use"), ("no-such-host.invalid", "cannot serve")):
            p = subprocess.run([sys.executable, "-m", "nsil", "serve", str(tmp_path), "--port",
                                str(port), "--host", host], capture_output=True, text=True,
                               timeout=60)
            lines = p.stderr.strip().splitlines()
            assert p.returncode == 2 and len(lines) == 1 and why in lines[0], p.stderr
            assert "cannot serve on" in lines[0] and p.stdout == ""


def test_identical_pictures_are_one_state_and_a_damaged_journal_is_named(tmp_path: Path) -> None:
    from nsil.errors import InputError
    from nsil.explore import Snapshot

    ep = Dataset(TINY).episode(0)
    session = MatchingSession(Journal(tmp_path / "m.json"))
    matcher = PageMatcher(session)
    same = Snapshot(ep["start_png"])
    assert matcher.find(Snapshot(ep["start_png"]), [Snapshot(ep["end_png"]), same]) == 1
    assert session.asked == 0 and not (tmp_path / "m.json").exists()
    (tmp_path / "bad.json").write_text('{"format": "nsil-matching", "version": 1, '
                                       '"answers": [{"snapshot": 3}]}')
    with pytest.raises(InputError, match="answer 1 of the matching journal is damaged") as e:
        Journal(tmp_path / "bad.json")
    assert "bad.json" in str(e.value)
    (tmp_path / "half.json").write_text('{"format": "nsil-match')
    with pytest.raises(OutputError, match="not a matching journal"):
        Journal(tmp_path / "half.json")
