"""A stand-in for the person at the matching page: answers its questions over HTTP from
what the detector read in each picture. The tests and ``benches/page_matching.py`` use it
to build graphs through the page exactly as a person's clicks would (the same requests),
and to measure how often the page's ranking shows the right state first.

Standard library only (urllib): it needs nothing the page does not.
"""

from __future__ import annotations

import json
import time
import urllib.error
import urllib.parse
import urllib.request
from collections.abc import Callable, Hashable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from nsil.web.matching import picture_key

if TYPE_CHECKING:
    from nsil.envs.base import Config
    from nsil.graph import Graph


def detector_truth(episodes: Iterable[Mapping[str, Any]]) -> dict[str, Config]:
    """What the detector read in each picture recorded episodes start and end with, by
    picture key: what the stand-in knows."""
    from nsil.envs.base import Config

    return {picture_key(ep[f"{end}_png"]): Config.of(ep[end])
            for ep in episodes for end in ("start", "end")}


def transitions(graph: Graph) -> set[tuple[Config, Config, str]]:
    """A graph's transitions by the detected configurations of their ends: two graphs
    with the same set have the same states and moves, whatever their nodes are named."""
    from nsil.evaluate import detected_states

    states = detected_states(graph)
    return {(states[e.source], states[e.target], e.label) for e in graph.edges}


@dataclass
class Person:
    """Answers the page at ``url`` (the address the server printed) with ``truth``: picture
    key -> what the picture shows (anything comparable, e.g. a detector reading)."""

    url: str
    truth: Mapping[str, Hashable]
    answered: int = 0
    ranks: list[int | None] = field(default_factory=list)
    """Per answer, the position of the right state in the page's ranking (0: shown first;
    None: a new state)."""

    def _request(self, path: str, body: Any = None, **params: Any) -> bytes:
        base = self.url.split("?")[0].rstrip("/")
        query = urllib.parse.urlencode(params)
        req = urllib.request.Request(
            f"{base}{path}" + (f"?{query}" if query else ""),
            data=None if body is None else json.dumps(body).encode(),
            headers={"Content-Type": "application/json", "X-Nsil": "1"},
            method="GET" if body is None else "POST",
        )
        with urllib.request.urlopen(req, timeout=30) as r:
            data: bytes = r.read()
            return data

    def status(self) -> dict[str, Any]:
        out: dict[str, Any] = json.loads(self._request("/api/matching"))
        return out

    def right_answer(self, question: dict[str, Any]) -> tuple[int | None, int | None]:
        """The state to answer and its rank, from the pictures the page serves."""
        qid = question["id"]
        pic = self._request("/api/matching/picture", which="question", question=qid)
        want = self.truth[picture_key(pic)]
        for rank, c in enumerate(question["ranked"]):
            known = self._request("/api/matching/picture", which="state", index=c["state"],
                                  question=qid)
            if self.truth[picture_key(known)] == want:
                return int(c["state"]), rank
        return None, None

    def answer_until(
        self, done: Callable[[dict[str, Any]], bool] | None = None, timeout: float = 600
    ) -> None:
        """Answers every question until ``done(status)`` (default: the build finished) or
        the server stops."""
        done = done or (lambda s: s["done"] is not None)
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            try:
                s = self.status()
                if done(s):
                    return
                q = s["question"]
                if q is None:
                    time.sleep(0.05)
                    continue
                state, rank = self.right_answer(q)
                self._request("/api/matching/answer", {"question": q["id"], "state": state})
            except urllib.error.HTTPError as e:
                if e.code == 409:  # the question closed meanwhile (undo, another tab)
                    continue
                raise
            except urllib.error.URLError as e:
                if isinstance(e.reason, ConnectionRefusedError):
                    return  # the command finished and stopped serving
                if isinstance(e.reason, TimeoutError):
                    continue  # a busy machine: ask again
                raise
            except ConnectionError:  # closed while answering: it finished and stopped
                return
            except TimeoutError:  # a busy machine: ask again
                continue
            self.answered += 1
            self.ranks.append(rank)
        raise TimeoutError(f"the page still asked after {timeout:.0f} s")
